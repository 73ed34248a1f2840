// An equation of state added the way ARCHITECTURE.md "Adding an equation of state" says: a toy
// law written here as a struct and made an equation of state by EquationOfState::of, given to
// some of a small simulation's particles; the compression pass must run those particles with it,
// the closed form below, and the others with their own law.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "materials/equation_of_state.hpp"
#include "materials/material.hpp"
#include "solver/simulation.hpp"

using namespace weft;

namespace {
// A linear law, P = K mu + Gamma rho0 u: the bulk modulus K at every compression and a constant
// Grueneisen coefficient Gamma rho0. Not a material's; a Mie-Grueneisen law with K1 = K and the
// same Gamma (eq 4.50) differs from it by -K Gamma mu^2 / 2 + Gamma rho0 mu u.
struct LinearEos {
  double rho0 = 0, K = 0, gamma = 0;
  constexpr double pressure(double mu, double u) const { return K * mu + gamma * rho0 * u; }
  constexpr double stiffness(double, double) const { return K; }
  constexpr AffineInEnergy affine(double mu) const { return {K * mu, gamma * rho0, K, 0.0}; }
  constexpr double reference_density() const { return rho0; }
};
static_assert(EosLaw<LinearEos>);

constexpr LinearEos kToy{1.45, 0.3, 1.5};

Quat random_quat(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  return Quat{n(rng), n(rng), n(rng), n(rng)}.normalized();
}

// The compression step (eqs 4.45-4.46: dU = -P dV, trapezoidal, the predictor at the energy the
// old pressure leaves) of a particle of the toy law, in closed form.
struct ToyStep {
  double U, P, stiffness;
};
ToyStep toy_step(double V, double V_prev, double V_ref, double m, double P0, double U0) {
  const double dV = V - V_prev, mu = V_ref / V - 1.0, G = kToy.gamma * kToy.rho0;
  const double Pstar = std::max(0.0, kToy.K * mu + G * (U0 - P0 * dV) / m);
  const double U = U0 - 0.5 * (P0 + Pstar) * dV;
  return {U, std::max(0.0, kToy.K * mu + G * U / m), kToy.K * V_ref / (V * V)};
}
}  // namespace

TEST(EquationOfStateRecipe, ToyLawGivesItsClosedFormThroughTheInterface) {
  const EquationOfState eos = EquationOfState::of(kToy);
  ASSERT_NE(eos.as<LinearEos>(), nullptr);
  EXPECT_EQ(eos.as<MieGruneisen>(), nullptr);
  EXPECT_EQ(eos.reference_density(), 1.45);
  EXPECT_EQ(eos.describe(), "");  // (it has no derived values to report)
  const std::vector<double> mus{-0.1, 0.0, 0.05, 0.2, 0.7, 0.013, 0.31, 0.09, 0.5};  // (not a whole vector)
  std::vector<double> a(mus.size()), b(mus.size()), da(mus.size()), db(mus.size());
  eos.affine_batch(mus.data(), mus.size(), a.data(), b.data(), da.data(), db.data());
  for (std::size_t q = 0; q < mus.size(); ++q) {
    const double mu = mus[q];
    for (double u : {0.0, 0.0004, 0.003}) {
      const double P = 0.3 * mu + 1.5 * 1.45 * u;
      EXPECT_NEAR(eos.pressure(mu, u), P, 1e-15);
      EXPECT_EQ(eos.clipped_pressure(mu, u), std::max(0.0, eos.pressure(mu, u)));
      EXPECT_EQ(eos.stiffness(mu, u), 0.3);
      EXPECT_NEAR(a[q] + b[q] * u, P, 1e-15) << mu;
    }
    EXPECT_EQ(da[q], 0.3);
    EXPECT_EQ(db[q], 0.0);
  }
}

// Random ellipsoids in a thin box, 40 % of them of the toy law and the rest 4340 steel
// (Mie-Grueneisen), mixed so that the compression stage changes law often; pulled 2 % together
// after the stress-free start (compression, and tension where an overlap shrinks), with energies
// and old pressures that are not zero and every particle due. Each toy particle's energy,
// pressure and bulk stiffness from compute_overlaps must be the closed form's, and measurably not
// those of a Mie-Grueneisen law with the same K and Gamma; each steel particle's its own law's.
TEST(EquationOfStateRecipe, CompressionPassRunsTheToyParticlesWithTheToyLaw) {
  Simulation sim;
  Material toy = kevlar_km2();
  toy.name = "toy";
  toy.eos = EquationOfState::of(kToy);
  sim.materials = {toy, steel_4340()};
  sim.params.skin = 0.01;
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 600; ++i) {
    ParticleInit pi;
    pi.position = {0.35 * u(rng), 0.35 * u(rng), 0.03 * u(rng)};
    pi.orientation = random_quat(rng);
    pi.semi_axes = {0.008 + 0.006 * u(rng), 0.006 + 0.003 * u(rng), 0.004 + 0.002 * u(rng)};
    pi.mass = 6.4e-6;
    pi.material = u(rng) < 0.4 ? 0 : 1;
    sim.particles.add(pi);
  }
  sim.initialize();
  auto& p = sim.particles;
  auto& s = sim.scratch;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] = 0.175 + 0.98 * (p.x[i] - 0.175);
    p.y[i] = 0.175 + 0.98 * (p.y[i] - 0.175);
    p.internal_energy[i] = 2e-9 * u(rng);
    p.pressure[i] = 0.004 * u(rng);
    s.eos_current[i] = 0;
  }
  const ParticleState before = p;
  compute_overlaps(p, sim.neighbors, sim.params.contact, s, &sim.materials);

  const MieGruneisen like_toy{kToy.rho0, kToy.K, 0.0, 0.0, kToy.gamma, 0.0};
  const EquationOfState steel = steel_4340().eos;
  int toy_compressed = 0, toy_tension = 0, steel_particles = 0;
  double largest_mg_gap = 0;  // relative, over the toy particles in compression
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double V = p.vol[i], V_prev = before.vol_prev[i], V_ref = before.vol_ref[i], m = before.mass[i];
    const double P0 = before.pressure[i], U0 = before.internal_energy[i], dV = V - V_prev;
    ASSERT_EQ(p.vol_prev[i], V) << i;
    if (p.material[i] == 0) {
      const ToyStep r = toy_step(V, V_prev, V_ref, m, P0, U0);
      const double mu = V_ref / V - 1.0;
      // the sizes of the terms each result is summed from (mu = V_ref / V - 1 carries a rounding
      // of V_ref / V, and U0 - P0 dV and U0 - (P0 + P*) dV / 2 may nearly cancel), to scale the
      // rounding tolerance
      const double G = kToy.gamma * kToy.rho0, K_terms = kToy.K * (1.0 + std::abs(mu));
      const double scale_U = std::abs(U0) + (std::abs(P0) + K_terms + G * (std::abs(U0) + std::abs(P0 * dV)) / m) * std::abs(dV);
      const double scale_P = K_terms + G * scale_U / m;
      EXPECT_NEAR(p.internal_energy[i], r.U, 1e-14 * scale_U) << i;
      EXPECT_NEAR(p.pressure[i], r.P, 1e-14 * scale_P) << i;
      EXPECT_NEAR(s.eos_stiffness[i], r.stiffness, 1e-14 * r.stiffness) << i;
      if (mu > 0.005) {
        ++toy_compressed;
        // the same step with the Mie-Grueneisen law of eq 4.50
        const double Pstar = like_toy.clipped_pressure(mu, (U0 - P0 * dV) / m);
        const double U_mg = U0 - 0.5 * (P0 + Pstar) * dV;
        largest_mg_gap = std::max(largest_mg_gap, std::abs(like_toy.clipped_pressure(mu, U_mg / m) - r.P) / r.P);
      }
      toy_tension += mu < 0;
    } else {
      ++steel_particles;
      const double mu = V_ref / V - 1.0;
      const double Pstar = steel.clipped_pressure(mu, (U0 - P0 * dV) / m);
      const double U = U0 - 0.5 * (P0 + Pstar) * dV;
      EXPECT_NEAR(p.internal_energy[i], U, 1e-13 * (std::abs(U0) + std::abs((P0 + Pstar) * dV))) << i;
      EXPECT_NEAR(p.pressure[i], steel.clipped_pressure(mu, U / m), 1e-15 + 1e-13 * p.pressure[i]) << i;  // (Mbar)
    }
  }
  EXPECT_GT(toy_compressed, 30);
  EXPECT_GT(toy_tension, 5);
  EXPECT_GT(steel_particles, 200);
  EXPECT_GT(largest_mg_gap, 1e-2);  // (the test tells the two laws apart)
}
