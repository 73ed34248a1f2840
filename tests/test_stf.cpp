// STF-treated Kevlar: the polynomial EOS of eq 5.45 against hand-computed values, the
// mixture EOS of section 5.2 (reduction to a pure constituent, thermodynamic consistency), the
// EquationOfState dispatch, and an STF scenario's fabric (mass with the fluid, Kevlar bars).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/units.hpp"
#include "io/scenario.hpp"
#include "materials/equation_of_state.hpp"
#include "materials/material.hpp"
#include "materials/mixture_eos.hpp"
#include "materials/polynomial_eos.hpp"
#include "solver/simulation.hpp"

using namespace weft;

namespace {
std::vector<ConstituentLaw> stf_parts() {
  const Material k = kevlar_km2(), si = silica(), peg = peg200();
  return {ConstituentLaw::of(k.eos.law<MieGruneisen>(), k.specific_heat, "kevlar"),
          ConstituentLaw::of(si.eos.law<PolynomialEos>(), si.specific_heat, "silica"),
          ConstituentLaw::of(peg.eos.law<MieGruneisen>(), peg.specific_heat, "peg200")};
}
MixtureEos stf_mixture() {
  const auto f = stf_mass_fractions(1.25, 0.5);
  return MixtureEos(stf_parts(), {f[0], f[1], f[2]});
}
// RK4 for du/dmu = F(mu, u) from (mu0, u0) to mu1 in n steps.
template <class F>
double rk4(F&& rhs, double mu0, double u0, double mu1, int n) {
  const double h = (mu1 - mu0) / n;
  double mu = mu0, u = u0;
  for (int k = 0; k < n; ++k) {
    const double k1 = rhs(mu, u), k2 = rhs(mu + 0.5 * h, u + 0.5 * h * k1), k3 = rhs(mu + 0.5 * h, u + 0.5 * h * k2),
                 k4 = rhs(mu + h, u + h * k3);
    u += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    mu += h;
  }
  return u;
}
}  // namespace

TEST(PolynomialEos, SilicaMatchesHandComputedValues) {
  // P = 0.8737 mu - 1.7087 mu^2 + 1.1857 mu^3 + (0.0377 + 0.667 mu) 2.22 u  (eq 5.45, Table 5.1),
  // values computed by hand (python) for these (mu, u):
  const PolynomialEos e = PolynomialEos::silica_table_5_1();
  EXPECT_NEAR(e.pressure(0.1, 0.0), 0.0714687, 1e-13);
  EXPECT_NEAR(e.pressure(0.1, 0.002), 0.071932236, 1e-13);
  EXPECT_NEAR(e.pressure(0.3, 0.01), 0.14562006, 1e-13);
  EXPECT_NEAR(e.pressure(-0.05, 0.001), -0.0480953055, 1e-13);
  EXPECT_NEAR(e.pressure(0.0, 0.004), 0.000334776, 1e-13);  // B0 rho0 u at mu = 0
  EXPECT_EQ(e.clipped_pressure(-0.05, 0.001), 0.0);
  // dP/dmu at fixed u: A1 + 2 A2 mu + 3 A3 mu^2 + B1 rho0 u
  EXPECT_NEAR(e.stiffness(0.1, 0.0), 0.567531, 1e-13);
  EXPECT_NEAR(e.stiffness(0.3, 0.01), 0.1834264, 1e-13);
  EXPECT_NEAR(e.stiffness(-0.05, 0.001), 1.05494349, 1e-13);
  // The library's silica carries it.
  const Material s = silica();
  ASSERT_NE(s.eos.as<PolynomialEos>(), nullptr);
  EXPECT_NEAR(s.eos.pressure(0.1, 0.002), 0.071932236, 1e-13);
  EXPECT_NEAR(s.density, 2.22, 0);
}

TEST(PolynomialEos, StiffnessIsTheDerivative) {
  const PolynomialEos e = PolynomialEos::silica_table_5_1();
  for (double mu : {-0.2, 0.0, 0.15, 0.6})
    for (double u : {0.0, 0.01}) {
      const double h = 1e-6;
      const double fd = (e.pressure(mu + h, u) - e.pressure(mu - h, u)) / (2 * h);
      EXPECT_NEAR(e.stiffness(mu, u), fd, 1e-8);
    }
}

TEST(MixtureEos, MassFractionsDensityAndHeatFromTheMassRatios) {
  const auto f = stf_mass_fractions(1.25, 0.5);  // eqs 5.6-5.8
  EXPECT_NEAR(f[0], 0.8000, 1e-12);
  EXPECT_NEAR(f[1], 0.1333333333, 1e-9);
  EXPECT_NEAR(f[2], 0.0666666667, 1e-9);
  const Material m = stf_kevlar();
  ASSERT_NE(m.eos.as<MixtureEos>(), nullptr);
  const MixtureEos& mx = m.eos.law<MixtureEos>();
  // eq 5.28: (0.8/1.45 + 0.13333/2.22 + 0.06667/1.1239)^-1 (hand: 1.49008766)
  EXPECT_NEAR(mx.rho0(), 1.4900876619, 1e-9);
  EXPECT_NEAR(m.density, mx.rho0(), 0);
  // volume fractions f_k rho0 / rho_k0 (the weights of eq 5.19)
  EXPECT_NEAR(mx.volume_fraction(0), 0.8221173307, 1e-9);
  EXPECT_NEAR(mx.volume_fraction(1), 0.0894947545, 1e-9);
  EXPECT_NEAR(mx.volume_fraction(2), 0.0883879148, 1e-9);
  // eq 5.15: 0.8 x 0.0142 + 0.13333 x 0.0073 + 0.06667 x 0.0072 = 0.01281333 per kK
  EXPECT_NEAR(m.specific_heat, 0.0128133333e-3, 1e-12);
  // the yarn keeps Kevlar's elastic and strength constants
  EXPECT_EQ(m.youngs_modulus, kevlar_km2().youngs_modulus);
  EXPECT_EQ(m.yield_stress, kevlar_km2().yield_stress);
  EXPECT_EQ(m.melt_temperature, 700);
}

TEST(MixtureEos, ReducesExactlyToEachPureConstituent) {
  const auto parts = stf_parts();
  for (int k = 0; k < 3; ++k) {
    std::vector<double> f(3, 0.0);
    f[k] = 1.0;
    const MixtureEos mx(parts, f);
    EXPECT_NEAR(mx.rho0(), parts[k].rho0(), 1e-15);
    for (double mu : {-0.3, -0.05, 0.0, 0.02, 0.25, 0.9, 2.5, 5.0 /* beyond the table */})
      for (double u : {0.0, 0.003, 0.02}) {
        const double P = parts[k].pressure(mu, u);
        EXPECT_NEAR(mx.pressure(mu, u), P, 1e-14 + 1e-13 * std::abs(P)) << parts[k].name << " mu " << mu << " u " << u;
        const double K = parts[k].form == ConstituentLaw::Form::polynomial ? parts[k].poly.stiffness(mu, u)
                                                                            : parts[k].mg.stiffness(mu, u);
        EXPECT_NEAR(mx.stiffness(mu, u), K, 1e-12 + 1e-12 * std::abs(K)) << parts[k].name << " mu " << mu;
      }
  }
}

TEST(MixtureEos, PressureIsRhoSquaredDuDrhoAtConstantEntropy) {
  // Independently of the mixture law's tables: each constituent's isentrope with the common
  // entropy scaling sigma (eq 5.13) starts at mu = 0 from u_k = c_vk T0 (exp(sigma) - 1) and
  // follows du_k/dmu = P_k(mu, u_k) / (rho_k0 (1 + mu)^2) (eqs 5.14, 5.16; RK4). The mixture's
  // energy at constant entropy is u(mu) = sum_k f_k u_k(mu) (eq 5.9); its pressure must be
  // rho^2 du/drho = rho0 (1 + mu)^2 du/dmu (eq 5.10), and the law's split must recover the u_k.
  const MixtureEos mx = stf_mixture();
  const auto parts = stf_parts();
  const double T0 = 293.0;
  auto constituent_u = [&](int k, double sigma, double mu) {
    const ConstituentLaw& c = parts[k];
    const double u0 = c.reference_energy() + c.specific_heat * T0 * (std::exp(sigma) - 1.0);
    auto rhs = [&](double m, double u) { return c.pressure(m, u) / (c.rho0() * (1 + m) * (1 + m)); };
    return rk4(rhs, 0.0, u0, mu, 2000);
  };
  auto mixture_u = [&](double sigma, double mu) {
    double u = 0;
    for (int k = 0; k < 3; ++k) u += mx.mass_fraction(k) * constituent_u(k, sigma, mu);
    return u;
  };
  for (double sigma : {0.0, 0.4, 1.1})
    for (double mu : {-0.1, 0.0501, 0.2, 0.6}) {  // nodes and mid-cell points of the law's table
      const double u = mixture_u(sigma, mu);
      const double h = 1e-4;
      const double dudmu = (mixture_u(sigma, mu + h) - mixture_u(sigma, mu - h)) / (2 * h);
      const double P_fd = mx.rho0() * (1 + mu) * (1 + mu) * dudmu;
      const double P = mx.pressure(mu, u);
      EXPECT_NEAR(P, P_fd, 1e-6 * std::abs(P) + 1e-10) << "sigma " << sigma << " mu " << mu;
      double uk[3];
      mx.split(mu, u, uk);
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(uk[k], constituent_u(k, sigma, mu), 1e-8 * std::abs(uk[k]) + 1e-13) << k << " mu " << mu;
    }
  // The mixture's own isentrope (du/dmu = P / (rho0 (1+mu)^2)) is the entropy-scaled sum.
  const double sigma = 0.7;
  auto rhs = [&](double m, double u) { return mx.pressure(m, u) / (mx.rho0() * (1 + m) * (1 + m)); };
  const double u_end = rk4(rhs, 0.0, mixture_u(sigma, 0.0), 0.8, 4000);
  EXPECT_NEAR(u_end, mixture_u(sigma, 0.8), 1e-9 * std::abs(u_end));
  // Temperature (eq 5.26) at the reference density: a common temperature rise of the parts.
  const double dT = 120.0;
  EXPECT_NEAR(mx.temperature(0.0, mx.isentrope_energy(0.0) + mx.specific_heat() * dT, T0), T0 + dT, 1e-9);
}

TEST(MixtureEos, StiffnessIsTheDerivative) {
  const MixtureEos mx = stf_mixture();
  for (double mu : {-0.2, -0.01, 0.03, 0.3, 1.2})
    for (double u : {0.0, 0.004, 0.03}) {
      const double h = 1e-6;
      const double fd = (mx.pressure(mu + h, u) - mx.pressure(mu - h, u)) / (2 * h);
      EXPECT_NEAR(mx.stiffness(mu, u), fd, 1e-7 * std::abs(fd) + 1e-9) << mu << " " << u;
    }
}

// The affine form that the compression step takes (MixtureEos::affine: one table look-up per
// particle and step, and affine_batch, the compression stage's) against the split's own pressure
// and stiffness: in tension, across the table (at nodes and between them) and beyond both of its
// ends, for the STF mixture and for each pure constituent.
TEST(MixtureEos, AffineFormMatchesPressureAndStiffness) {
  const auto parts = stf_parts();
  std::vector<MixtureEos> laws{stf_mixture()};
  for (int k = 0; k < 3; ++k) {
    std::vector<double> f(3, 0.0);
    f[k] = 1.0;
    laws.emplace_back(parts, f);
  }
  // the batch of the compression stage at the same compressions (and a count that is not a
  // whole number of its chunks)
  const std::vector<double> mus{-0.7, -0.2, -0.0137, 0.0, 0.002, 0.0501, 0.3, 1.2, 3.999, 5.0 /* beyond the table */,
                                -0.6 /* the table's lower end */, -0.65, 4.002, 0.1234, 0.777, 2.0001, 3.5, -0.4, 0.0005};
  const std::size_t n = mus.size();
  for (const MixtureEos& mx : laws) {
    std::vector<double> a(n), b(n), da(n), db(n);
    mx.affine_batch(mus.data(), n, a.data(), b.data(), da.data(), db.data());
    for (std::size_t q = 0; q < n; ++q) {
      const double mu = mus[q];
      const AffineInEnergy c = mx.affine(mu);
      for (double u : {-0.001, 0.0, 0.004, 0.03}) {
        const double P = mx.pressure(mu, u), K = mx.stiffness(mu, u);
        const double tol_P = 1e-13 * (std::abs(P) + std::abs(c.a)) + 1e-15, tol_K = 1e-13 * (std::abs(K) + std::abs(c.da)) + 1e-15;
        EXPECT_NEAR(c.a + c.b * u, P, tol_P) << "mu " << mu << " u " << u;
        EXPECT_NEAR(c.da + c.db * u, K, tol_K) << "mu " << mu << " u " << u;
        EXPECT_NEAR(a[q] + b[q] * u, P, tol_P) << "batch, mu " << mu << " u " << u;
        EXPECT_NEAR(da[q] + db[q] * u, K, tol_K) << "batch, mu " << mu << " u " << u;
      }
    }
  }
}

// Each library material carries its own law, and every call gives that law's numbers; the batch
// of affine forms is affine() at each compression; only the mixture has derived values to report.
TEST(EquationOfState, DispatchesToEachLaw) {
  const Material k = kevlar_km2(), s = silica(), x = stf_kevlar();
  ASSERT_NE(k.eos.as<MieGruneisen>(), nullptr);
  ASSERT_NE(s.eos.as<PolynomialEos>(), nullptr);
  ASSERT_NE(x.eos.as<MixtureEos>(), nullptr);
  EXPECT_EQ(k.eos.as<PolynomialEos>(), nullptr);
  EXPECT_EQ(s.eos.as<MieGruneisen>(), nullptr);
  EXPECT_EQ(x.eos.as<MieGruneisen>(), nullptr);
  EXPECT_THROW(k.eos.law<MixtureEos>(), std::logic_error);
  const MieGruneisen& mg = k.eos.law<MieGruneisen>();
  const PolynomialEos& poly = s.eos.law<PolynomialEos>();
  const MixtureEos& mix = x.eos.law<MixtureEos>();
  for (double mu : {-0.05, 0.1, 0.4}) {
    // (to rounding: the law inline here may place its fused multiply-adds otherwise than the
    // adapter's copy of it)
    EXPECT_DOUBLE_EQ(k.eos.pressure(mu, 0.002), mg.pressure(mu, 0.002));
    EXPECT_DOUBLE_EQ(k.eos.stiffness(mu, 0.002), mg.stiffness(mu, 0.002));
    EXPECT_DOUBLE_EQ(s.eos.pressure(mu, 0.002), poly.pressure(mu, 0.002));
    EXPECT_DOUBLE_EQ(s.eos.stiffness(mu, 0.002), poly.stiffness(mu, 0.002));
    EXPECT_DOUBLE_EQ(x.eos.pressure(mu, 0.002), mix.pressure(mu, 0.002));
    EXPECT_DOUBLE_EQ(x.eos.clipped_pressure(mu, 0.002), std::max(0.0, mix.pressure(mu, 0.002)));
  }
  EXPECT_EQ(k.eos.reference_density(), 1.45);
  EXPECT_EQ(s.eos.reference_density(), 2.22);
  EXPECT_EQ(x.eos.reference_density(), mix.rho0());
  // The mixture is stiffer than neat Kevlar at the reference state (silica, Table 5.1's A1).
  EXPECT_GT(x.eos.stiffness(0, 0), k.eos.stiffness(0, 0));
  // the batch (a count that is not a whole number of vectors)
  const std::vector<double> mus{-0.3, -0.05, 0.0, 0.01, 0.1, 0.25, 0.4, 0.9, 1.7, 3.2, 0.033};
  const std::size_t n = mus.size();
  for (const Material* m : {&k, &s, &x}) {
    std::vector<double> a(n), b(n), da(n), db(n);
    m->eos.affine_batch(mus.data(), n, a.data(), b.data(), da.data(), db.data());
    for (std::size_t q = 0; q < n; ++q) {
      const AffineInEnergy c = m->eos.affine(mus[q]);
      const double tol = 1e-13 * (std::abs(c.a) + std::abs(c.b) + std::abs(c.da) + std::abs(c.db));
      EXPECT_NEAR(a[q], c.a, tol) << m->name << " mu " << mus[q];
      EXPECT_NEAR(b[q], c.b, tol) << m->name << " mu " << mus[q];
      EXPECT_NEAR(da[q], c.da, tol) << m->name << " mu " << mus[q];
      EXPECT_NEAR(db[q], c.db, tol) << m->name << " mu " << mus[q];
    }
  }
  EXPECT_EQ(k.eos.describe(), "");
  EXPECT_EQ(s.eos.describe(), "");
  EXPECT_EQ(x.eos.describe().rfind("mixture EOS (eqs 5.1-5.28): kevlar_km2 f 0.8000 phi 0.8221, silica f 0.1333", 0), 0u)
      << x.eos.describe();
}

TEST(StfFabric, ScenarioBuildsTheTreatedFabric) {
  const std::string text = R"(
[target]
width_cm = 0.4
span_cm = 0.4
[projectile]
mass_g = 0.02
diameter_cm = 0.15
velocity_m_s = 200
)";
  const Scenario neat = scenario_from_string(text, "s.toml");
  const Scenario stf = scenario_from_string(text, "s.toml", {"fabric.treatment=stf"});
  EXPECT_EQ(stf.fabric.treatment, "stf");
  EXPECT_NEAR(neat.physics.friction_coefficient, 0.23, 0);
  Simulation a(neat), b(stf);
  EXPECT_EQ(a.materials[0].name, "kevlar_km2");
  EXPECT_EQ(a.materials[0].friction_stress, 0.0);  // tau0 is ignored for neat fabric (its own stress: 0 by default)
  EXPECT_EQ(b.materials[0].name, "stf_kevlar");
  EXPECT_NEAR(b.materials[0].friction_stress, stf.physics.bingham_yield_stress_mpa * units::mpa_to_mbar, 1e-18);
  // Areal density and particle masses include the fluid (0.0180 x 1.25); the bars' V0 stays the
  // Kevlar solid volume; the bars keep Kevlar's modulus.
  EXPECT_NEAR(b.geometry.areal_density, 0.0180 * 1.25, 1e-12);
  EXPECT_NEAR(b.geometry.particle_mass, 1.25 * a.geometry.particle_mass, 1e-18);
  EXPECT_NEAR(b.geometry.solid_volume, a.geometry.solid_volume, 1e-20);
  ASSERT_EQ(a.bonds.bars(), b.bonds.bars());
  for (std::size_t k = 0; k < b.bonds.bars(); k += 97) {
    EXPECT_NEAR(b.bonds.V0[k], a.bonds.V0[k], 1e-20);
    EXPECT_EQ(b.bonds.E[k], a.bonds.E[k]);
  }
  EXPECT_NEAR(b.particles.mass[0], 1.25 * a.particles.mass[0], 1e-18);
  // It runs: a few steps stay finite.
  for (int k = 0; k < 20; ++k) b.step();
  EXPECT_NO_THROW(b.check_state());
  EXPECT_TRUE(std::isfinite(b.energy().total()));
}
