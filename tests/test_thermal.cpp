// Thermomechanics and failure: damage evolution and its heat, rate-dependent failure in
// a strained bar, heat conduction, the melt criterion.
#include <gtest/gtest.h>

#include <cmath>

#include "materials/tension_bar.hpp"
#include "solver/simulation.hpp"

using namespace weft;

namespace {
// Two fabric particles joined by one bar, both clamped (fixed) at a given strain.
Simulation strained_pair(double strain, int n_hat) {
  Simulation sim;
  sim.materials = {kevlar_km2()};
  sim.params.damage.n_hat = n_hat;
  sim.params.failure.eps_f0 = 0.045;
  const double l0 = 0.0217;
  for (int i = 0; i < 2; ++i) {
    ParticleInit pi;
    pi.position = {i * l0 * (1 + strain), 0, 0};
    pi.semi_axes = {0.0095, 0.0095, 0.0071};
    pi.mass = 6.4e-6;
    pi.fixed = true;
    sim.particles.add(pi);
  }
  sim.bonds.add(0, 1, l0, 4.4e-6, 0.64, 0.2574);
  sim.set_fixed_dt(0.01);
  sim.initialize();
  return sim;
}
double total_heat(const Simulation& s) {
  double q = 0;
  for (std::size_t i = 0; i < s.particles.size(); ++i) q += s.particles.heat[i];
  return q;
}
}  // namespace

TEST(Damage, ReachesOneInExactlyNHatStepsAndReleasedEnergyBecomesHeat) {
  for (int n_hat : {1, 4, 10}) {
    Simulation sim = strained_pair(0.06, n_hat);
    const double E0 = sim.energy().bar_strain;
    ASSERT_NEAR(E0, TensionBar::energy(4.4e-6, 0.64, 0.0, 0.0217 * 1.06, 0.0217), 1e-20);
    int steps = 0;
    while (sim.particles.damage[0] < 1.0 && steps < 100) { sim.step(); ++steps; }
    EXPECT_EQ(steps, n_hat);
    EXPECT_EQ(sim.energy().bar_strain, 0.0);
    EXPECT_NEAR(total_heat(sim), E0, 1e-12 * E0);
    EXPECT_NEAR(sim.particles.heat[0], sim.particles.heat[1], 1e-12 * E0);  // zeta = 1/2
    EXPECT_NEAR(sim.energy().dissipated_damage, E0, 1e-12 * E0);
    EXPECT_GT(sim.particles.temperature[0], 293.0);
  }
}

TEST(Damage, NoDamageBelowTheFailureStrain) {
  Simulation sim = strained_pair(0.04, 5);
  for (int k = 0; k < 20; ++k) sim.step();
  EXPECT_EQ(sim.particles.damage[0], 0.0);
  EXPECT_EQ(total_heat(sim), 0.0);
}

TEST(Damage, BarPulledAtConstantRateFailsAtEqB5) {
  // One end clamped, the other moved at a constant strain rate: damage starts when the strain
  // reaches eps_f0 (1 + gamma eps_dot) (appendix B, eq B.5), below the cap.
  for (double rate : {0.01, 0.03}) {  // 1/us
    Simulation sim = strained_pair(0.0, 10);
    sim.params.failure.eps_f_max = 1.0;
    const double l0 = 0.0217, dt = 0.002;
    sim.set_fixed_dt(dt);
    double strain_at_onset = -1;
    for (int k = 0; k < 100000 && strain_at_onset < 0; ++k) {
      sim.particles.x[1] = l0 * (1.0 + rate * (sim.time() + dt));
      sim.step();
      if (sim.particles.damage[1] > 0) strain_at_onset = sim.particles.x[1] / l0 - 1.0;
    }
    EXPECT_NEAR(strain_at_onset, 0.045 * (1.0 + 1.0 * rate), 2.0 * rate * dt + 1e-4) << rate;
  }
}

TEST(Conduction, ConservesEnergyAndDrivesTemperaturesTogether) {
  // Two free particles overlapping like a crossing; Gamma = 0 so the hot one's thermal energy
  // raises no pressure and they stay at rest.
  Simulation sim;
  Material m = kevlar_km2();
  MieGruneisen mg = m.eos.law<MieGruneisen>();
  mg.gamma = 0;
  m.eos = EquationOfState::of(mg);
  sim.materials = {m};
  sim.params.contact.conductivity = 2e-8;
  for (int i = 0; i < 2; ++i) {
    ParticleInit pi;
    pi.position = {0, 0, i * 0.0115};
    pi.semi_axes = {0.0095, 0.0095, 0.0071};
    pi.mass = 6.4e-6;
    sim.particles.add(pi);
  }
  sim.set_fixed_dt(0.01);
  sim.initialize();
  const double cv = sim.materials[0].specific_heat;
  sim.particles.heat[0] = sim.particles.internal_energy[0] = 6.4e-6 * cv * 300;  // 300 K hotter
  sim.particles.temperature[0] = 593;
  const double U0 = sim.particles.internal_energy[0] + sim.particles.internal_energy[1];
  double gap = 300;
  for (int k = 0; k < 200; ++k) {
    sim.step();
    const double g = sim.particles.temperature[0] - sim.particles.temperature[1];
    EXPECT_LE(g, gap + 1e-9);
    EXPECT_GE(g, -1e-9);  // no overshoot
    gap = g;
  }
  EXPECT_LT(gap, 30);  // real progress (e-fold time about 0.5 us)
  EXPECT_NEAR(sim.particles.internal_energy[0] + sim.particles.internal_energy[1], U0, 1e-12 * U0);
  EXPECT_NEAR(0.5 * (sim.particles.temperature[0] + sim.particles.temperature[1]), 443, 1e-6);
}

TEST(Melt, HeatedParticleFails) {
  Simulation sim = strained_pair(0.0, 3);
  sim.params.melt_failure = true;
  const double cv = sim.materials[0].specific_heat;
  sim.particles.heat[0] = sim.particles.internal_energy[0] = 6.4e-6 * cv * 410;  // 703 K
  sim.particles.temperature[0] = 703;
  for (int k = 0; k < 3; ++k) sim.step();
  EXPECT_EQ(sim.particles.damage[0], 1.0);
  EXPECT_EQ(sim.particles.damage[1], 0.0);
  Simulation cold = strained_pair(0.0, 3);
  for (int k = 0; k < 3; ++k) cold.step();
  EXPECT_EQ(cold.particles.damage[0], 0.0);
}

// The melt criterion reads the parameters and materials of the step, not those at start-up:
// switched off after initialisation, the same hot particle does not fail; a material whose melt
// temperature is raised above it does not either.
TEST(Melt, FollowsParametersChangedAfterStartUp) {
  for (int variant = 0; variant < 2; ++variant) {
    Simulation sim = strained_pair(0.0, 3);
    if (variant == 0) sim.params.melt_failure = false;
    else sim.materials[0].melt_temperature = 800;
    const double cv = sim.materials[0].specific_heat;
    sim.particles.heat[0] = sim.particles.internal_energy[0] = 6.4e-6 * cv * 410;  // 703 K
    sim.particles.temperature[0] = 703;
    for (int k = 0; k < 3; ++k) sim.step();
    EXPECT_EQ(sim.particles.damage[0], 0.0) << variant;
  }
}
