#pragma once
// Mie-Grueneisen equation of state, reference eqs 4.50-4.53, with the Hugoniot polynomial
// expanded from the linear shock relation Us = c0 + s up (model.md "Equations of state"):
//   K1 = rho0 c0^2, K2 = K1 (2s - 1), K3 = K1 (s - 1)(3s - 1).
#include <algorithm>

#include "materials/affine_in_energy.hpp"

namespace weft {

struct MieGruneisen {
  double rho0 = 0;   // reference density, g/cm^3
  double K1 = 0;     // Mbar
  double K2 = 0;     // Mbar
  double K3 = 0;     // Mbar
  double gamma = 0;  // Grueneisen parameter Gamma (eq 4.54)
  double u0 = 0;     // reference specific internal energy, (cm/us)^2

  static MieGruneisen from_shock_relation(double rho0, double c0, double s, double gamma) {
    MieGruneisen m;
    m.rho0 = rho0;
    m.K1 = rho0 * c0 * c0;
    m.K2 = m.K1 * (2.0 * s - 1.0);
    m.K3 = m.K1 * (s - 1.0) * (3.0 * s - 1.0);
    m.gamma = gamma;
    return m;
  }

  // Hugoniot pressure P_H(mu), eqs 4.51-4.52.
  constexpr double hugoniot(double mu) const {
    return mu >= 0 ? mu * (K1 + mu * (K2 + mu * K3)) : K1 * mu;
  }
  // dP_H/dmu.
  constexpr double hugoniot_slope(double mu) const {
    return mu >= 0 ? K1 + mu * (2.0 * K2 + 3.0 * mu * K3) : K1;
  }
  // Pressure P(mu, u) of eq 4.50, mu = rho/rho0 - 1 (eq 4.53), u specific internal energy.
  constexpr double pressure(double mu, double u) const {
    const double rho = rho0 * (1.0 + mu);
    return hugoniot(mu) * (1.0 - 0.5 * gamma * mu) + gamma * rho * (u - u0);
  }
  // The contact pressure: particles only push (model.md "Contact and compression").
  constexpr double clipped_pressure(double mu, double u) const {
    return std::max(0.0, pressure(mu, u));
  }
  // Isentropic-ish stiffness dP/dmu at fixed u (an upper bound estimate used for the stable time
  // step; the u-dependence through rho adds gamma rho0 u, included).
  constexpr double stiffness(double mu, double u) const {
    return hugoniot_slope(mu) * (1.0 - 0.5 * gamma * mu) - 0.5 * gamma * hugoniot(mu) +
           gamma * rho0 * (u - u0);
  }
  // At fixed mu the law is affine in u (the same numbers as pressure() and stiffness()).
  constexpr AffineInEnergy affine(double mu) const {
    const double h = hugoniot(mu), f = 1.0 - 0.5 * gamma * mu;
    return {h * f - gamma * rho0 * (1.0 + mu) * u0, gamma * rho0 * (1.0 + mu),
            hugoniot_slope(mu) * f - 0.5 * gamma * h - gamma * rho0 * u0, gamma * rho0};
  }
  constexpr double reference_density() const { return rho0; }
};

}  // namespace weft
