#pragma once
// One impact simulation: the system (particles, bars, rigid projectile), the material laws, and
// the explicit time-step loop. Simulation::step() is the whole time step (ARCHITECTURE.md).
#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "core/thread_split.hpp"
#include "geometry/fixture.hpp"
#include "geometry/weave.hpp"
#include "geometry/woven_geometry.hpp"
#include "state/bond_table.hpp"
#include "interactions/forces.hpp"
#include "materials/clamp_grip.hpp"
#include "materials/strength_scatter.hpp"
#include "interactions/neighbor_list.hpp"
#include "spec/scenario.hpp"
#include "materials/failure.hpp"
#include "materials/clamp_grip.hpp"
#include "materials/strength_scatter.hpp"
#include "materials/material.hpp"
#include "materials/rotational_penalty.hpp"
#include "solver/energy_ledger.hpp"
#include "state/particle_state.hpp"
#include "state/rigid_body.hpp"

namespace weft {

// A run that went wrong: exit code 1 with this diagnosis.
class RunFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SimulationParams {
  ContactLaw contact;
  RotationalPenalty penalty;
  DamageEvolution damage;
  RateDependentFailureStrain failure;
  bool melt_failure = true;
  double initial_temperature = 293;
  double time_step_safety = 0.5;
  double skin = 0.004;
  double skin_speed_steps = 16;  // NeighborList::horizon = this many steps of dt
  double max_dt_growth = 1.05;
  WeibullStrength strength;  // strength scatter; gauge_length_cm > 0 where it is on, 0 where off
  ClampGrip grip;            // friction clamp (target.clamp = "friction"); capacity 0 where fixed
};

// Everything besides the particle, bar and body arrays that a step depends on (checkpoints save it).
struct SimulationCounters {
  double time = 0, dt = 0, fixed_dt = 0;
  long steps = 0;
  int projectile_contacts = 0;
  double dissipated_damage = 0, dissipated_viscous = 0, dissipated_friction = 0;
};

// Wall time spent in each part of the time step (seconds, summed over steps): the profile that
// `weft bench` prints. Costs two clock reads per part per step.
struct PhaseTimes {
  enum Phase { kick_drift_shape, damage, neighbor_check, neighbor_build, overlaps_pressures, bars, contacts,
               bodies, friction_heat, heat, kick_time_step, count };
  static constexpr const char* names[count] = {"kick_drift_shape", "damage", "neighbor_check", "neighbor_build",
                                               "overlaps_pressures", "bars", "contacts", "bodies",
                                               "friction_heat", "heat", "kick_time_step"};
  double seconds[count] = {};
};

// Adds the wall time since the last lap to one phase.
class PhaseClock {
 public:
  explicit PhaseClock(PhaseTimes& t) : t_(t), last_(std::chrono::steady_clock::now()) {}
  void lap(PhaseTimes::Phase ph) {
    const auto now = std::chrono::steady_clock::now();
    t_.seconds[ph] += std::chrono::duration<double>(now - last_).count();
    last_ = now;
  }

 private:
  PhaseTimes& t_;
  std::chrono::steady_clock::time_point last_;
};

class Simulation {
 public:
  // Build an empty simulation; add particles and bars, then call initialize().
  Simulation() = default;
  // Build the scenario's system (fabric, fixture, projectile) and initialize.
  explicit Simulation(const Scenario& s);

  // Physics state (public so tests and outputs can inspect it).
  ParticleState particles;
  BondTable bonds;
  std::vector<RigidBody> bodies;
  std::vector<Material> materials;
  SimulationParams params;
  NeighborList neighbors;
  ForceScratch scratch;
  WovenGeometry geometry;
  WeaveStats weave;

  // The friction clamp's particles (0 with a fixed clamp).
  std::size_t gripped_particles() const { return gripped_.size(); }
  const std::vector<std::int32_t>& gripped() const { return gripped_; }

  // Measure reference lengths/volumes on the current configuration, compute the initial forces
  // and the first stable time step.
  void initialize();
  // Recompute volumes, pressures and forces at the current configuration without advancing
  // (neighbour list rebuilt). Used by tests and after external changes to the state.
  void recompute();
  // Advance one time step of size dt(). With StepEnd::continues the caller promises that the next
  // call is step() again, with nothing read or changed in between but time(), dt(), steps(), the
  // bodies and the per-step signals (state_finite, translational_kinetic, the projectile's
  // velocity and depth): the step then ends with the next step's first half kick and drift done in
  // the same pass over the particles as its own second half kick (one pass in place of two), and
  // the particles hold x(n+2), v(n+3/2), q(n+2), L(n+3/2) until that next step. The numbers are
  // the same to the bit as without it (Integrator.StepsThatContinueGiveTheSameNumbersAsStepsThatEnd).
  enum class StepEnd { observed, continues };
  void step(StepEnd end = StepEnd::observed);
  // True between a step that ended with StepEnd::continues and the next step: the particles are
  // then not at time().
  bool drift_pending() const { return drift_pending_; }
  double time() const { return c_.time; }
  double dt() const { return c_.dt; }
  long steps() const { return c_.steps; }
  // Override the adaptive step (tests).
  void set_fixed_dt(double dt) { c_.fixed_dt = dt; c_.dt = dt; }
  // Checkpoints: restoring every ParticleState array (forces and torques included), the bodies
  // and these counters, then calling
  // after_restore(), continues the run bit for bit (the neighbour list's content does not change
  // results: rows are sorted and pairs out of reach contribute nothing).
  const SimulationCounters& counters() const { return c_; }
  const PhaseTimes& phase_times() const { return times_; }
  void reset_phase_times() { times_ = PhaseTimes{}; }
  void restore_counters(const SimulationCounters& c) { c_ = c; }
  // For tests: every loop balanced by measurement (ThreadSplit) cut by these shares from now on,
  // and no longer rebalanced (empty: back to equal shares, rebalanced again).
  void hold_thread_shares(const std::vector<double>& shares);
  // Each balanced loop's name and its threads' shares now (summary.json, `weft bench --json`).
  std::vector<std::pair<const char*, std::vector<double>>> thread_shares() const;
  void after_restore();

  EnergyLedger energy() const;
  // Projectile velocity component along its initial direction of travel (cm/us).
  double projectile_axial_velocity() const;
  double projectile_nose_depth() const;  // how far the nose is past its initial position, cm
  bool projectile_in_contact() const { return c_.projectile_contacts > 0; }
  // Cheap per-step health signals: positions finite after the last drift, and the translational
  // kinetic energy (particles and bodies) after the last kick.
  bool state_finite() const { return state_finite_; }
  double translational_kinetic() const { return translational_kinetic_; }
  // Throws RunFailure if any particle state is not finite or has left the domain.
  void check_state() const;
  int failed_particles() const;
  Vec3 initial_direction() const { return direction_; }

 private:
  void compute_forces(PhaseClock* clock = nullptr);
  void deposit_heat(PhaseClock* clock = nullptr);
  void rebuild_neighbors();  // build the list (paths from the current velocities, half-skins from the accelerations, the horizon from dt) and size the slot scratch
  void sort_particles_spatially();
  void scatter_strength(std::uint64_t seed, int yarn_scale);
  void apply_clamp_grip();
  void add_heat(std::size_t i, double q);
  void update_damage();
  // The second half kick, v(n+1) and L(n+1) (with rigid bodies and their particles, and the
  // matching angular velocities in scratch.w* for the friction heat); returns the largest
  // omega^2 (stable_dt) over the particles it kicks.
  double kick(double h);
  double step_from_omega2(double wmax2) const;
  // The largest omega^2 of the particles kick() kicks, as kick() finds it (for the next dt before
  // the fused pass): the translational part from this step's stiffness, the rotational part from
  // the particles' constants (rotational_omega2_max_).
  double largest_omega2() const;
  double largest_rotational_omega2() const;
  // The second half kick (h) fused with the next step's first half kick (hk) and drift (hd):
  // v(n+1) and omega(n+1) into scratch.v*_end, w*_end, then as kick_drift(hk, hd) on the free
  // particles; the bodies get their second half kick only (the next step's kick_drift_bodies).
  void kick_into_next(double h, double hk, double hd);
  // The rigid bodies' half kick (h), their particles' velocities and angular velocities into the
  // given arrays; returns twice the bodies' translational kinetic energy.
  double kick_bodies(double h, double* vx, double* vy, double* vz, double* wx, double* wy, double* wz);
  void kick_drift(double hk, double hd);
  // The rigid bodies' half kick and drift, their particles placed (sync_bodies); state_finite_ from
  // the particles' checksum plus the bodies'.
  void kick_drift_bodies(double hk, double hd, double checksum);
  void sync_bodies();
  double stable_dt() const;
  template <class Self>
  static auto named_splits(Self& self) -> std::vector<std::pair<const char*, decltype(&self.splits_.kick)>>;

  SimulationCounters c_;
  PhaseTimes times_;
  std::vector<std::uint8_t> mobile_;
  std::vector<std::int32_t> gripped_;  // the friction clamp's particles (target.clamp = "friction")
  // One past the last particle that moves on its own, and past the last fabric particle: the
  // integrator's loops stop at the first, the damage loop at the second (the rigid bodies'
  // particles come last, and a body carries its particles: a third of the benchmark patch's).
  std::size_t mobile_end_ = 0, fabric_end_ = 0;
  std::vector<double> melt_temperature_;  // per material, set by update_damage (+inf: melt failure off)
  // The cuts of the integrator's, the damage and the heat loops among the threads, by their
  // measured speeds (ThreadSplit: they change no result), and the per-grain partial sums of
  // those loops' sums.
  struct LoopSplits {
    ThreadSplit kick_drift, damage, kick, heat;
  } splits_;
  std::vector<double> grain_partial_;  // 3 per grain (ThreadSplit::kGrain particles)
  // The integrator's constants of each grain of the free particles, where every particle of the
  // grain moves on its own and has the same mass and moments (523 of the full case's 582 grains:
  // a fabric's particles are alike); the kick loops then take them as scalars instead of
  // streaming five arrays and two flags, and a grain's rotation needs no per-particle selects. The
  // values are the arrays' to the bit, but the compiled scalar path may round differently from the
  // arrays' path (docs/performance.md, "Threads and determinism"). Constants of the particles, set where
  // rotational_omega2_max_ is (set_grain_constants).
  struct GrainConstants {
    double inv_mass = 0, mass = 0, inv_ix = 0, inv_iy = 0, inv_iz = 0;
    bool uniform = false;
  };
  std::vector<GrainConstants> grain_constants_;
  void set_grain_constants();
  bool state_finite_ = true;
  bool drift_pending_ = false;   // step(StepEnd::continues) did the next step's drift
  double pending_checksum_ = 0;  // the free particles' checksum of that drift
  // The largest rotational omega^2 of the free particles: from their bars' undamaged rotational
  // stiffness and inverse moments, constants of the particles (set at initialize, recompute and
  // after_restore, as the contact types are).
  double rotational_omega2_max_ = 0;
  double translational_kinetic_ = 0;  // integrated by the particle loops (not fixed, not in a body)
  Vec3 direction_{0, 0, -1};
  double domain_limit_ = 1e3;
  Vec3 domain_center_;
  bool initialized_ = false;
};

// Free-rotor update of one body: symplectic splitting about body axes x, y, z, y, x. Each
// sub-rotation is an exact rotation (Cayley form), so |q| = 1 and |L| are preserved.
void rotate_free(Quat& q, Vec3& L_body, const Vec3& inv_inertia, double h);

}  // namespace weft
