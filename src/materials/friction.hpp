#pragma once
// Velocity-dependent contact friction, reference section 5.3 (eqs 5.30-5.40), with the Bingham
// yield stress of section 5.4 (eqs 5.41-5.42, eta = 0) as its STF special case.
//
// Between two particles in contact, the tangential velocity v_t of i relative to j at the contact
// point is resisted by a force on i
//   f = -min(tau A, m_stick |v_t| / dt) v_t / |v_t|          (eqs 5.34, 5.35; f = 0 at v_t = 0)
// and j receives -f. Above the critical slip v_c = tau A dt / m_stick the force is the constant
// tau A (eq 5.30); below it, it is linear in the slip (eq 5.33), so the law is continuous at zero
// slip and, with the stick mass below, one step's impulse never reverses the pair's slip.
//   tau = mu_f p_c + tau0: a Coulomb stress (mu_f times the contact pressure p_c) for neat fabric,
//         plus the Bingham yield stress tau0 (eq 5.41 with eta = 0) for STF fabric; the caller
//         supplies the pair's tau0 as the mean of the two particles' (eq 5.36).
//   m_stick: the reference's eq 5.35 uses min(m_i, m_j); against a partner of equal mass that
//         impulse reverses the slip exactly (it changes the relative velocity by 2 v_t), so the
//         default is the pair's effective mass for tangential relative motion,
//         1 / (1/m_i + 1/m_j [+ rotational compliances]), which brings an isolated pair exactly
//         to rest (docs/physics.md "STF", `physics.friction_stick_mass`).
// Masses: 0 means immovable (a fixed particle), as in ForceScratch::inertial_mass.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/vec3.hpp"

namespace weft {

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
  double coulomb_coefficient = 0.0;  // mu_f; 0 = no Coulomb part
  StickMass stick = StickMass::effective;

  // tau of eq 5.36 for one pair: Coulomb on the (non-negative) contact pressure plus the pair's
  // Bingham yield stress.
  double shear_stress(double contact_pressure, double yield_stress) const {
    return coulomb_coefficient * std::max(0.0, contact_pressure) + yield_stress;
  }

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

  // Convenience with the inputs of one contact: area A, contact pressure, the pair's yield
  // stress, the slip of i relative to j, the two masses and the time step.
  FrictionResult evaluate(double area, double contact_pressure, double yield_stress, const Vec3& v_t, double m_i,
                          double m_j, double dt) const {
    return force(shear_stress(contact_pressure, yield_stress), area, v_t, stick_mass(stick, m_i, m_j), dt);
  }
};

}  // namespace weft
