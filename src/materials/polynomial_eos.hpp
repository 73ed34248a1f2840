#pragma once
// Seven-term polynomial Mie-Grueneisen equation of state, reference eq 5.45 (section 5.6):
//   P = A0 + A1 mu + A2 mu^2 + A3 mu^3 + (B0 + B1 mu + B2 mu^2) rho0 u,   mu = rho/rho0 - 1 (eq 5.46),
// u the specific internal energy. Table 5.1 gives the silica coefficients (Hare & Managan 2006,
// the reference's [43]); `silica_table_5_1()` returns them. The law is applied as printed for all
// mu (the reference gives no separate tension branch); contact pressures are clipped at zero anyway.
#include <algorithm>

#include "materials/affine_in_energy.hpp"

namespace weft {

struct PolynomialEos {
  double rho0 = 0;                       // reference density, g/cm^3
  double A0 = 0, A1 = 0, A2 = 0, A3 = 0;  // Mbar
  double B0 = 0, B1 = 0, B2 = 0;          // dimensionless

  // Table 5.1 (silica): A0 = 0, A1 = 0.8737, A2 = -1.7087, A3 = 1.1857 Mbar; B0 = 0.0377,
  // B1 = 0.667, B2 = 0; rho0 = 2.22 g/cm^3 (Table 5.2).
  static constexpr PolynomialEos silica_table_5_1() {
    PolynomialEos e;
    e.rho0 = 2.22;
    e.A0 = 0.0; e.A1 = 0.8737; e.A2 = -1.7087; e.A3 = 1.1857;
    e.B0 = 0.0377; e.B1 = 0.667; e.B2 = 0.0;
    return e;
  }

  // The cold part A(mu) and the energy coefficient dP/du = (B0 + B1 mu + B2 mu^2) rho0.
  constexpr double cold(double mu) const { return A0 + mu * (A1 + mu * (A2 + mu * A3)); }
  constexpr double cold_slope(double mu) const { return A1 + mu * (2.0 * A2 + 3.0 * mu * A3); }
  constexpr double energy_coefficient(double mu) const { return (B0 + mu * (B1 + mu * B2)) * rho0; }
  constexpr double energy_coefficient_slope(double mu) const { return (B1 + 2.0 * mu * B2) * rho0; }

  // Eq 5.45.
  constexpr double pressure(double mu, double u) const { return cold(mu) + energy_coefficient(mu) * u; }
  // The contact pressure: particles only push (model.md "Contact and compression").
  constexpr double clipped_pressure(double mu, double u) const { return std::max(0.0, pressure(mu, u)); }
  // dP/dmu at fixed u (used for the stable time step and the contact stiffness).
  constexpr double stiffness(double mu, double u) const {
    return cold_slope(mu) + energy_coefficient_slope(mu) * u;
  }
  // At fixed mu the law is affine in u (the same numbers as pressure() and stiffness()).
  constexpr AffineInEnergy affine(double mu) const {
    return {cold(mu), energy_coefficient(mu), cold_slope(mu), energy_coefficient_slope(mu)};
  }
  constexpr double reference_density() const { return rho0; }
};

}  // namespace weft
