// Material laws against hand-computed values and closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "materials/equation_of_state.hpp"
#include "materials/failure.hpp"
#include "materials/material.hpp"
#include "materials/mie_gruneisen.hpp"
#include "materials/rotational_penalty.hpp"
#include "materials/tension_bar.hpp"

using namespace weft;

TEST(MieGruneisen, KevlarHandValues) {
  const Material k = kevlar_km2();
  const MieGruneisen& mg = k.eos.law<MieGruneisen>();
  EXPECT_NEAR(mg.K1, 0.415336608, 1e-9);   // 1.45 x 0.5352^2
  EXPECT_NEAR(mg.K2, mg.K1, 1e-12);     // s = 1: K2 = K1 (2s - 1)
  EXPECT_NEAR(mg.K3, 0.0, 1e-12);          // s = 1: K3 = 0
  // mu = 0.1, u = 0: P = (K1 mu + K2 mu^2)(1 - Gamma mu / 2)
  EXPECT_NEAR(k.eos.pressure(0.1, 0.0), 0.0439358431, 1e-9);
  EXPECT_NEAR(k.youngs_modulus, 0.640, 5e-4);  // model.md: E = 0.640 Mbar
  EXPECT_NEAR(k.yield_stress / k.youngs_modulus, 0.045, 5e-4);
}

TEST(MieGruneisen, SteelHandValues) {
  const Material s = steel_4340();
  // mu = 0.05, u = 0.001 (cm/us)^2: K1 = 7.842 x 0.4529^2, K2 = 2 K1, K3 = 1.75 K1
  EXPECT_NEAR(s.eos.pressure(0.05, 0.001), 0.0998864447, 1e-9);
  // In tension only the linear term: P_H = K1 mu (eq 4.52)
  EXPECT_NEAR(s.eos.pressure(-0.02, 0.0), -0.0327627136, 1e-9);
  EXPECT_EQ(s.eos.clipped_pressure(-0.02, 0.0), 0.0);
}

TEST(MieGruneisen, StiffnessIsTheDerivative) {
  const Material s = steel_4340();
  for (double mu : {0.01, 0.1, 0.3}) {
    const double h = 1e-6, u = 0.002;
    const double fd = (s.eos.pressure(mu + h, u) - s.eos.pressure(mu - h, u)) / (2 * h);
    EXPECT_NEAR(s.eos.stiffness(mu, u), fd, 1e-6 * std::abs(fd));
  }
}

// The affine form that the compression step uses (one evaluation per particle and step) gives
// the pressure and stiffness of the laws themselves, in compression and tension, with and
// without a reference energy.
TEST(EquationOfState, AffineFormMatchesPressureAndStiffness) {
  MieGruneisen shifted = steel_4340().eos.law<MieGruneisen>();
  shifted.u0 = 0.0004;
  for (const EquationOfState& eos : {kevlar_km2().eos, steel_4340().eos, EquationOfState::of(shifted),
                                     EquationOfState::of(PolynomialEos::silica_table_5_1()), stf_kevlar().eos}) {
    for (double mu : {-0.03, 0.0, 0.02, 0.15, 0.4}) {
      const AffineInEnergy c = eos.affine(mu);
      for (double u : {0.0, 0.0007, 0.003}) {
        const double P = eos.pressure(mu, u), k = eos.stiffness(mu, u);
        EXPECT_NEAR(c.a + c.b * u, P, 1e-12 + 1e-12 * std::abs(P)) << "mu " << mu << " u " << u;
        EXPECT_NEAR(c.da + c.db * u, k, 1e-12 + 1e-12 * std::abs(k)) << "mu " << mu << " u " << u;
      }
    }
  }
}

TEST(TensionBar, ForceIsMinusEnergyGradientAndTensionOnly) {
  const double V0 = 4.4e-6, E = 0.64, l0 = 0.0217;
  for (double d : {0.0, 0.3}) {
    for (double l : {0.0220, 0.0225, 0.0230}) {
      const double h = 1e-9;
      const double fd = (TensionBar::energy(V0, E, d, l + h, l0) - TensionBar::energy(V0, E, d, l - h, l0)) / (2 * h);
      EXPECT_NEAR(TensionBar::tension(V0, E, d, l, l0), fd, 1e-6 * fd);
    }
    EXPECT_EQ(TensionBar::tension(V0, E, d, 0.021, l0), 0.0);  // compression carries nothing
    EXPECT_EQ(TensionBar::energy(V0, E, d, 0.021, l0), 0.0);
  }
  EXPECT_EQ(TensionBar::tension(V0, E, 1.0, 0.03, l0), 0.0);  // fully damaged
}

TEST(RotationalPenalty, TorqueIsMinusEnergyGradient) {
  const RotationalPenalty pen{0.3};
  const double V0 = 4.4e-6, mu = 0.2574, d = 0.1;
  const Quat ej = Quat::from_axis_angle({0.2, -0.5, 0.8}, 0.4);
  for (const Quat ei : {Quat::from_axis_angle({1, 0.3, 0}, 0.7), Quat::from_axis_angle({0, 0, 1}, 2.9)}) {
    const Vec3 t = pen.torque_on_i(V0, mu, d, ei, ej);
    for (int k = 0; k < 3; ++k) {
      Vec3 axis{};
      (k == 0 ? axis.x : k == 1 ? axis.y : axis.z) = 1;
      const double h = 1e-6;
      const Quat ep = Quat::from_axis_angle(axis, h) * ei, em = Quat::from_axis_angle(axis, -h) * ei;
      const double fd = -(pen.energy(V0, mu, d, ep, ej) - pen.energy(V0, mu, d, em, ej)) / (2 * h);
      EXPECT_NEAR(t[k], fd, 1e-6 * std::abs(fd) + 1e-18);
    }
  }
  // e and -e are the same rotation: the penalty uses the closer sign.
  const Quat e = Quat::from_axis_angle({0, 1, 0}, 0.2);
  EXPECT_NEAR(pen.energy(V0, mu, 0, e, Quat{-e.w, -e.x, -e.y, -e.z}), 0.0, 1e-20);
}

TEST(RateDependentFailure, ConstantStrainRateFollowsEqB5UpToTheCap) {
  // Appendix B: under a constant strain rate the failure strain evolves until the strain reaches
  // it, at eps_f = eps_f0 (1 + gamma eps_dot) (eq B.5), capped at eps_f_max.
  RateDependentFailureStrain law;
  law.eps_f0 = 0.045;
  law.gamma_us = 1.0;
  law.eps_f_max = 1.0;  // no cap for the first check
  for (double rate : {0.005, 0.02, 0.08}) {  // 1/us
    double eps = 0, epsf = law.eps_f0;
    const double dt = 1e-4;
    while (eps < epsf) {
      epsf = law.advance(epsf, rate, dt);
      eps += rate * dt;
    }
    EXPECT_NEAR(eps, law.eps_f0 * (1 + law.gamma_us * rate), 2e-4) << rate;
  }
  law.eps_f_max = 0.0533;
  double eps = 0, epsf = law.eps_f0;
  while (eps < epsf) {
    epsf = law.advance(epsf, 0.5, 1e-4);
    eps += 0.5 * 1e-4;
  }
  EXPECT_NEAR(epsf, 0.0533, 1e-12);
  law.enabled = false;
  EXPECT_EQ(law.advance(0.045, 0.5, 1.0), 0.045);
}

TEST(DamageEvolution, ReachesOneInExactlyNHatSteps) {
  const DamageEvolution dmg{7};
  double d = 0;
  int steps = 0;
  while (d < 1.0) { d = dmg.advance(d); ++steps; }
  EXPECT_EQ(steps, 7);
}
