#pragma once
// A scenario: every input of a run, with every default filled in. Units are in the key names
// (velocity_m_s, width_cm); the solver converts them once. Plain data, so the solver is built
// from it without depending on the input format: reading it from TOML, validating it and
// writing it back resolved are io/scenario.hpp's.
#include <string>

#include "geometry/woven_geometry.hpp"

namespace weft {

// The most OpenMP threads a run takes (run.threads, and every --threads of the command line).
inline constexpr int kMaxThreads = 1024;

struct Scenario {
  std::string name = "scenario";
  std::string source;  // file it came from ("" = built in)

  struct Fabric {
    std::string preset = "style706";
    int layers = 1;
    std::string treatment = "neat";  // "neat" | "stf": STF Kevlar (mixture EOS, +25 % mass, Bingham friction)
    int multilayer_as_one = 1;       // physical layers per modelled layer (section 5.7.3)
    int yarn_scale = 1;              // coarser discretisation: weave lengths x k, same areal density (1 = reference)
    bool pair_bars = true;           // tension-only bars between the two chains of a yarn
    FabricSpec spec;                 // filled from the preset, keys override
  } fabric;

  struct Target {
    std::string fixture = "strip_two_fixed_two_free";  // geometry/fixture.hpp lists them
    double width_cm = 5.08;        // strip width (free long edges); 0 for clamped_circle
    double span_cm = 10.16;        // free span between the fixed edges (straight strips)
    double diameter_cm = 10.16;    // circular aperture (clamped_circle, strip_across_circle)
    double clamp_width_cm = 0.1;   // width of the modelled clamped band beyond the free span
    // How the clamp holds its band (docs/physics.md "Clamp"): "fixed" (the particles do not move,
    // the reference's choice) or "friction" (pressed between plates at clamp_pressure_mpa and held
    // in the plane by friction with clamp_friction_coefficient, so the fabric can slip).
    std::string clamp = "fixed";
    double clamp_pressure_mpa = 0;            // p_c, required (> 0) with clamp = "friction"
    double clamp_friction_coefficient = 0.23; // mu_c, Kevlar on the plates
  } target;

  struct Projectile {
    std::string preset = "fsp_22";
    std::string shape = "chisel_cylinder";  // "flat_cylinder" | "chisel_cylinder"
    std::string material = "steel_4340";
    double mass_g = 1.1;
    double diameter_cm = 0.56;
    double length_cm = 0;            // 0 = the length whose solid at the material's density has mass_g
    std::string strike = "end";      // "end": nose first; "edge": rim first, axis in the fabric plane
    double chisel_angle_deg = 35;    // chisel bevels vs the end plane (chisel_cylinder)
    double chisel_flat_cm = 0.03048; // width of the flat at the chisel's tip (0.012 in)
    double velocity_m_s = 300;
    double obliquity_deg = 0;        // velocity from the fabric normal
    double yaw_deg = 0;              // body axis from the velocity
    double roll_deg = 0;             // body about its own axis (chisel edge from the fill direction y)
    bool spin = false;               // rifling spin
    double spin_turns_per_cm = 0;    // twist; spin = true defaults it to 1 turn per 16 in
    double surface_spacing_cm = 0;   // 0 = the fabric particles' in-plane semi-axis
    double standoff_cm = 0.002;      // initial gap between projectile and fabric
  } projectile;

  struct Physics {
    // The model preset (docs/physics.md "Model presets"): "weft" (weft's own choices) or
    // "reference" (every choice as the reference printed it: fabric.mass_model = "ellipsoid",
    // friction_law = "reference"). It sets the defaults of those keys; keys given explicitly win.
    std::string model = "weft";
    double rotational_kappa = 0.1;       // kappa of eq 4.33 (docs/physics.md)
    double contact_damping_ratio = 0.2;  // pairwise artificial viscosity
    double overlap_share = 0.5;          // fraction of a pair overlap charged to each particle
    int damage_steps = 10;               // n_hat of eq 4.43
    bool rate_dependent_failure = true;  // eq 4.55
    double failure_strain = 0;           // 0 = yield stress / E (model.md: 0.045)
    double failure_strain_max = 0;       // 0 = KM-2 fibre strength 3.41 GPa / E
    double strain_rate_gamma_us = 1.0;   // gamma of eq 4.55 (Table 4.1)
    double threshold_strain_rate_per_s = 0.0;  // eps_dot_0 of eq 4.55
    bool melt_failure = true;            // damage once the melt/char temperature is reached
    // Strength scatter (docs/physics.md "Strength scatter"): "none", or "weibull": each fabric
    // particle's failure strain scaled by a Weibull factor of mean 1 at the gauge length.
    std::string strength_scatter = "none";
    double strength_weibull_modulus = 12.0;  // m (single aramid yarns: 8-14)
    double strength_gauge_length_cm = 0.0;   // 0 = the fabric's full-resolution chain bar length
    int strength_seed = 1;                   // the draws' stream; same seed, same fabric
    double initial_temperature_k = 293;
    // Contact friction on every contact (yarn, layer, projectile; eqs 5.30-5.42, docs/physics.md
    // "Friction"): "coulomb" (weft's: mu_f p_c + tau at the contact point) or "reference" (eqs
    // 5.30-5.40 as printed: tau on eq 5.31's nominal area, at the centres).
    std::string friction_law = "coulomb";
    // The Coulomb law's coefficient of Kevlar yarn on yarn; the reference law has none (its
    // resolved value is 0, and a positive one is an error).
    double friction_coefficient = 0.23;
    // Neat fabric's contact shear stress tau (eq 5.36), MPa, in either law; ignored for STF fabric
    // (its tau is bingham_yield_stress_mpa). The reference prints no value; its chapter-4 model
    // has no friction.
    double friction_stress_mpa = 0.0;
    // Bingham yield stress tau0 (eq 5.41, eta = 0) of STF fabric's contacts, MPa; ignored for neat
    // fabric. Provisional: section 5.4's "ten times the neat pull-out load" at the model's typical
    // loaded crossing pressure, 9 x 0.23 x 190 MPa (docs/physics.md "STF").
    double bingham_yield_stress_mpa = 400.0;
    // Stick-regime mass of the friction law: "effective" (the pair's effective mass: never
    // reverses the slip) or "minimum" (min(m_i, m_j), eq 5.35 as printed). Default: the law's own,
    // "effective" for "coulomb", "minimum" for "reference".
    std::string friction_stick_mass = "effective";
    double thermal_conductivity_w_mk = 0.04;  // pairwise conduction (Kevlar 49, DuPont data sheet)
  } physics;

  struct Run {
    double end_time_us = 100;
    int threads = 0;                 // 0 = all cores
    double time_step_safety = 0.5;   // fraction of the estimated stable step
    double skin_cm = 0.004;          // Verlet skin (the smallest: twice what a particle may stray from its predicted path)
    double skin_speed_steps = 16;    // the neighbour list's horizon in steps: it predicts each particle's path over it (0: fixed skin)
    bool stop_when_decided = true;   // stop once perforated and clear, or stopped
    double energy_tolerance = 0.05;  // relative growth of total energy that stops the run
  } run;

  struct Output {
    double snapshot_interval_us = 0;   // 0 = none
    double history_interval_us = 0.5;
    double checkpoint_interval_us = 0; // 0 = none
  } output;

  // Fill the values whose default is derived (failure strains, projectile length, spacing);
  // throws InputError (core/input_error.hpp).
  void resolve_derived();
};

// The projectile of a resolved scenario, in the solver's units (geometry/projectile.hpp).
struct ProjectileSpec;
ProjectileSpec projectile_spec_of(const Scenario& s);

}  // namespace weft
