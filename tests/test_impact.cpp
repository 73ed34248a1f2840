// Small end-to-end impacts with known outcomes, and energy conservation of a whole impact.
#include <gtest/gtest.h>

#include "core/units.hpp"
#include "io/scenario.hpp"
#include "solver/run.hpp"
#include "support/test_patch.hpp"

using namespace weft;

namespace {
// A 1 cm x 1 cm patch of Style 706 fixed on two edges, struck by a 0.1 g, 3 mm steel cylinder:
// small enough for a test, and its outcomes are not in doubt (at 30 m/s the yarns' strain energy
// capacity far exceeds the 0.045 J of the projectile; at 600 m/s failure is immediate).
Scenario small_patch(double v_m_s, double end_us) {
  Scenario s = Scenario::from_string(test::test_patch_toml("test_patch") + R"(shape = "flat_cylinder"
[output]
history_interval_us = 1.0
)", "test_patch.toml", {"projectile.velocity_m_s=" + std::to_string(v_m_s), "run.end_time_us=" + std::to_string(end_us)});
  return s;
}
RunOptions quiet() {
  RunOptions o;
  o.quiet = true;
  return o;
}
}  // namespace

TEST(Impact, LowSpeedWithoutFailureConservesEnergy) {
  Scenario s = small_patch(30, 60);
  s.physics.failure_strain = 0.9;  // no failure
  s.physics.failure_strain_max = 0.9;
  s.physics.melt_failure = false;
  const auto sum = run_scenario(s, quiet());
  EXPECT_LT(sum["energy_j"]["max_relative_error"].get<double>(), 0.01);
  // the fabric took a real share of the energy (the test is not trivially passed by no contact)
  const double taken = sum["energy_j"]["projectile_kinetic_initial"].get<double>() -
                       sum["energy_j"]["projectile_kinetic_final"].get<double>();
  EXPECT_GT(taken / sum["energy_j"]["projectile_kinetic_initial"].get<double>(), 0.5);
  EXPECT_EQ(sum["failed_particles"].get<int>(), 0);
}

TEST(Impact, HighSpeedPerforatesTheSmallPatch) {
  const auto sum = run_scenario(small_patch(600, 30), quiet());
  EXPECT_EQ(sum["outcome"].get<std::string>(), "perforated");
  EXPECT_GT(sum["residual_velocity_m_s"].get<double>(), 300.0);
  EXPECT_LT(sum["residual_velocity_m_s"].get<double>(), 600.0);
  EXPECT_GT(sum["failed_particles"].get<int>(), 0);
  // the energy ledger closes over a run with failure (issue 3)
  EXPECT_LT(sum["energy_j"]["max_relative_error"].get<double>(), 0.01);
  EXPECT_GT(sum["energy_j"]["dissipated_damage"].get<double>(), 0.0);
}

TEST(Impact, LowSpeedIsStoppedByTheSmallPatch) {
  const auto sum = run_scenario(small_patch(30, 120), quiet());
  EXPECT_EQ(sum["outcome"].get<std::string>(), "stopped");
  EXPECT_EQ(sum["residual_velocity_m_s"].get<double>(), 0.0);
}
