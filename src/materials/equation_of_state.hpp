#pragma once
// The equation of state a material carries: one of the laws below, chosen by a tag. The solver's
// loops call pressure()/clipped_pressure()/stiffness(), which switch on the tag (inline, no
// virtual dispatch); the laws themselves stay small structs with pure functions.
//   mie_gruneisen  eqs 4.50-4.53 (Kevlar KM-2, 4340 steel, Al 6061-T6, PEG 200)
//   polynomial     eq 5.45 (silica, Table 5.1)
//   mixture        eqs 5.1-5.28 (STF Kevlar: Kevlar + silica + PEG 200)
#include <algorithm>
#include <cstdint>

#include "materials/mie_gruneisen.hpp"
#include "materials/mixture_eos.hpp"
#include "materials/polynomial_eos.hpp"

namespace weft {

enum class EosKind : std::uint8_t { mie_gruneisen, polynomial, mixture };

struct EquationOfState {
  EosKind kind = EosKind::mie_gruneisen;
  MieGruneisen mg;     // used when kind == mie_gruneisen
  PolynomialEos poly;  // used when kind == polynomial
  MixtureEos mixture;  // used when kind == mixture

  static EquationOfState of(const MieGruneisen& m) {
    EquationOfState e;
    e.kind = EosKind::mie_gruneisen;
    e.mg = m;
    return e;
  }
  static EquationOfState of(const PolynomialEos& p) {
    EquationOfState e;
    e.kind = EosKind::polynomial;
    e.poly = p;
    return e;
  }
  static EquationOfState of(MixtureEos m) {
    EquationOfState e;
    e.kind = EosKind::mixture;
    e.mixture = std::move(m);
    return e;
  }

  // P(mu, u), mu = rho/rho0 - 1, u the specific internal energy.
  double pressure(double mu, double u) const {
    switch (kind) {
      case EosKind::polynomial: return poly.pressure(mu, u);
      case EosKind::mixture: return mixture.pressure(mu, u);
      default: return mg.pressure(mu, u);
    }
  }
  // The contact pressure: particles only push (model.md "Contact and compression").
  double clipped_pressure(double mu, double u) const { return std::max(0.0, pressure(mu, u)); }
  // dP/dmu at fixed u.
  double stiffness(double mu, double u) const {
    switch (kind) {
      case EosKind::polynomial: return poly.stiffness(mu, u);
      case EosKind::mixture: return mixture.stiffness(mu, u);
      default: return mg.stiffness(mu, u);
    }
  }
  // Every law is affine in the specific internal energy at a fixed compression (AffineInEnergy;
  // the mixture too, MixtureEos::affine), so a compression step needs one evaluation of the law.
  AffineInEnergy affine(double mu) const {
    switch (kind) {
      case EosKind::polynomial: return poly.affine(mu);
      case EosKind::mixture: return mixture.affine(mu);
      default: return mg.affine(mu);
    }
  }
  double reference_density() const {
    switch (kind) {
      case EosKind::polynomial: return poly.rho0;
      case EosKind::mixture: return mixture.rho0();
      default: return mg.rho0;
    }
  }
};

}  // namespace weft
