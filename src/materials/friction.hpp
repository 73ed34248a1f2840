#pragma once
// Velocity-dependent contact friction, reference section 5.3 (eqs 5.30-5.40), with the Bingham
// yield stress of section 5.4 (eqs 5.41-5.42, eta = 0) as its STF special case. Two laws share
// the form below and differ in tau, A and where the slip is measured (FrictionLaw):
//
// Between two particles in contact, the tangential velocity v_t of i relative to j is resisted by
// a force on i
//   f = -min(tau A, m_stick |v_t| / dt) v_t / |v_t|          (eqs 5.34, 5.35; f = 0 at v_t = 0)
// and j receives -f. Above the critical slip v_c = tau A dt / m_stick (eqs 5.30, 5.32) the force
// is the constant tau A (eq 5.30); below it, it is linear in the slip (eq 5.33), so the law is
// continuous at zero slip. (Eqs 5.34-5.35 print f = +... v_t / |v_t|; the text says the force
// "resists the relative motion", so it acts against v_t.)
//
// FrictionLaw::reference, eqs 5.30-5.40 as printed:
//   tau = (tau_i + tau_j) / 2 (eq 5.36), tau_k the shear stress of particle k's material: STF's
//         Bingham tau0 (eq 5.41, eta = 0), neat Kevlar's physics.friction_stress_mpa;
//   A   = (A_i + A_j) / 2 (eq 5.37), A_k = pi h_k^2 / (N_k / 2) (eq 5.31): h_k the particle's
//         largest semi-axis, N_k its number of touching contacts, at least 2 (nominal_area);
//   v_t = the relative velocity of the two centres less its part along the line of centres
//         (eqs 5.38-5.40; no rotation), and the force acts at the centres (no torque);
//   m_stick = min(m_i, m_j) (eq 5.35).
// FrictionLaw::coulomb, weft's:
//   tau = mu_f p_c + (tau_i + tau_j) / 2: a Coulomb stress (mu_f times the contact pressure p_c)
//         plus the same per-material stresses;
//   A   = the pair's lens area, the area the contact pressure acts on;
//   v_t = the slip at the contact point, rotation included, and the force exerts torques there;
//   m_stick = the pair's effective mass for tangential relative motion,
//         1 / (1/m_i + 1/m_j [+ rotational compliances]): against a partner of equal mass,
//         min(m_i, m_j) reverses the slip exactly in one step (the impulse changes the relative
//         velocity by 2 v_t); the effective mass brings an isolated pair exactly to rest
//         (docs/physics.md "Friction", `physics.friction_stick_mass`).
// Heat (eq 5.44): the pair's friction power f . (v_i - v_j) summed over both particles, -f . v_t
// >= 0 (the normal part does no work against a tangential force), half to each (dissipation).
// Masses: 0 means immovable (a fixed particle), as in ForceScratch::inertial_mass.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/units.hpp"
#include "core/vec3.hpp"

namespace weft {

enum class FrictionLaw : std::uint8_t {
  coulomb,    // mu_f p_c + tau on the lens area, at the contact point (weft's)
  reference,  // tau on the nominal area of eq 5.31, at the centres (eqs 5.30-5.40 as printed)
};

enum class StickMass : std::uint8_t {
  effective,  // 1 / (sum of inverse masses [and rotational compliances]): never reverses the slip
  minimum,    // min(m_i, m_j), eq 5.35 as printed
};

struct FrictionResult {
  Vec3 force;         // on particle i
  double power = 0;   // dissipated power |f| |v_t| >= 0 at this slip
  bool sliding = false;  // true when the force is at its cap tau A (|v_t| > v_c)
};

struct ContactFriction {
  FrictionLaw law = FrictionLaw::coulomb;
  double coulomb_coefficient = 0.0;  // mu_f of the Coulomb law; 0 = no Coulomb part
  StickMass stick = StickMass::effective;

  // tau of one pair: the pair's mean material stress (eq 5.36), plus, in the Coulomb law, mu_f on
  // the (non-negative) contact pressure.
  double shear_stress(double contact_pressure, double pair_stress) const {
    return law == FrictionLaw::reference ? pair_stress : coulomb_stress(coulomb_coefficient, contact_pressure, pair_stress);
  }
  static double coulomb_stress(double mu_f, double contact_pressure, double pair_stress) {
    return mu_f * std::max(0.0, contact_pressure) + pair_stress;
  }
  // The mean of the two particles' values, eqs 5.36 (tau) and 5.37 (A).
  static double pair_mean(double of_i, double of_j) { return 0.5 * (of_i + of_j); }
  // Eq 5.31: the nominal contact area of a particle of radius h with `contacts` particles in
  // contact, pi h^2 / (N / 2). N is at least 2: the particle's contacts share its two faces
  // (together 2 pi h^2, whatever their number), and a lone contact gets one face, pi h^2.
  static double nominal_area(double h, double contacts) {
    return units::pi * h * h / (0.5 * std::max(contacts, 2.0));
  }
  // Eqs 5.38-5.40: the tangential part of the relative velocity of the centres, v_ij = c'_i - c'_j
  // less its component along the line of centres d = c_i - c_j.
  static Vec3 centre_slip(const Vec3& v_ij, const Vec3& d) {
    return v_ij - d * (dot(v_ij, d) / dot(d, d));
  }
  // The critical slip of eqs 5.30 and 5.32 (tau A = m v_c / dt): above it the force is tau A.
  static double critical_slip(double tau, double area, double m_stick, double dt) { return tau * area * dt / m_stick; }
  // Eq 5.44 for one pair over a step: the work of the friction force f on i (-f on j) against
  // the slip v_t of i relative to j, -f . v_t dt (the sum over both particles of f^(i) . c'^(i) dt).
  static double dissipation(const Vec3& f, const Vec3& v_t, double dt) { return -dot(f, v_t) * dt; }

  // The stick mass for two translational masses (0 = immovable).
  static double stick_mass(StickMass rule, double m_i, double m_j) {
    if (m_i <= 0) return m_j > 0 ? m_j : 0.0;
    if (m_j <= 0) return m_i;
    return rule == StickMass::minimum ? std::min(m_i, m_j) : m_i * m_j / (m_i + m_j);
  }

  // The law itself, eqs 5.30-5.35: force on i against its slip v_t, capped at tau A. Without
  // branches (a contact loop vectorises over it): with no slip, stress, area, step or mass the
  // force and power are zero.
  static FrictionResult force(double tau, double area, const Vec3& v_t, double m_stick, double dt) {
    const double vt = norm(v_t);
    const bool active = (vt > 0) & (tau > 0) & (area > 0) & (dt > 0) & (m_stick > 0);
    const double cap = tau * area;             // eq 5.30
    const double linear = m_stick * vt / dt;   // eq 5.33 / 5.35
    const double mag = std::min(cap, linear);
    FrictionResult r;
    r.sliding = active & (linear > cap);
    const double scale = -mag / vt;
    r.force = v_t * (active ? scale : 0.0);
    r.power = active ? mag * vt : 0.0;
    return r;
  }

  // Convenience with the inputs of one contact: area A, contact pressure, the pair's mean
  // material stress, the slip of i relative to j, the two masses and the time step.
  FrictionResult evaluate(double area, double contact_pressure, double pair_stress, const Vec3& v_t, double m_i,
                          double m_j, double dt) const {
    return force(shear_stress(contact_pressure, pair_stress), area, v_t, stick_mass(stick, m_i, m_j), dt);
  }
  // The reference law for one pair from the particles' own values (eqs 5.30-5.40): their
  // material stresses, radii h and numbers of contacts, velocities, centres and masses.
  struct Particle {
    double tau, h, contacts, mass;
    Vec3 velocity, centre;
  };
  FrictionResult reference(const Particle& i, const Particle& j, double dt) const {
    const double tau = pair_mean(i.tau, j.tau);                                                    // eq 5.36
    const double area = pair_mean(nominal_area(i.h, i.contacts), nominal_area(j.h, j.contacts));  // eqs 5.31, 5.37
    const Vec3 v_t = centre_slip(i.velocity - j.velocity, i.centre - j.centre);                     // eqs 5.38-5.40
    return force(tau, area, v_t, stick_mass(stick, i.mass, j.mass), dt);                          // eqs 5.30-5.35
  }
};

}  // namespace weft
