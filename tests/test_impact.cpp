// Small end-to-end impacts with known outcomes, and energy conservation of a whole impact.
#include <gtest/gtest.h>
#include <omp.h>

#include "core/units.hpp"
#include "driver/run.hpp"
#include "io/scenario.hpp"
#include "solver/simulation.hpp"
#include "support/test_patch.hpp"

using namespace weft;

namespace {
// A 1 cm x 1 cm patch of Style 706 fixed on two edges, struck by a 0.1 g, 3 mm steel cylinder:
// small enough for a test, and its outcomes are not in doubt (at 30 m/s the yarns' strain energy
// capacity far exceeds the 0.045 J of the projectile; at 600 m/s failure is immediate).
Scenario small_patch(double v_m_s, double end_us, std::vector<std::string> sets = {}) {
  sets.push_back("projectile.velocity_m_s=" + std::to_string(v_m_s));
  sets.push_back("run.end_time_us=" + std::to_string(end_us));
  Scenario s = scenario_from_string(test::test_patch_toml("test_patch") + R"(shape = "flat_cylinder"
[output]
history_interval_us = 1.0
)", "test_patch.toml", sets);
  return s;
}
RunOptions quiet() {
  RunOptions o;
  o.quiet = true;
  return o;
}
// Two simulations of one scenario are in the same state to the bit: positions, velocities,
// orientations, momenta, energies, temperatures, damage, and the ledger's sums.
void expect_same_state(const Simulation& one, const Simulation& other) {
  const auto& a = one.particles;
  const auto& b = other.particles;
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.x[i], b.x[i]) << "particle " << i;
    ASSERT_EQ(a.vz[i], b.vz[i]) << "particle " << i;
    ASSERT_EQ(a.qw[i], b.qw[i]) << "particle " << i;
    ASSERT_EQ(a.lx[i], b.lx[i]) << "particle " << i;
    ASSERT_EQ(a.internal_energy[i], b.internal_energy[i]) << "particle " << i;
    ASSERT_EQ(a.temperature[i], b.temperature[i]) << "particle " << i;
    ASSERT_EQ(a.damage[i], b.damage[i]) << "particle " << i;
    ASSERT_EQ(a.failure_strain[i], b.failure_strain[i]) << "particle " << i;
  }
  const EnergyLedger ea = one.energy(), eb = other.energy();
  EXPECT_EQ(ea.dissipated_damage, eb.dissipated_damage);
  EXPECT_EQ(ea.dissipated_viscous, eb.dissipated_viscous);
  EXPECT_EQ(ea.dissipated_friction, eb.dissipated_friction);
  EXPECT_EQ(ea.target_kinetic, eb.target_kinetic);
  EXPECT_EQ(ea.target_rotational, eb.target_rotational);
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
  // the energy ledger closes over a run with failure
  EXPECT_LT(sum["energy_j"]["max_relative_error"].get<double>(), 0.01);
  EXPECT_GT(sum["energy_j"]["dissipated_damage"].get<double>(), 0.0);
}

TEST(Impact, LowSpeedIsStoppedByTheSmallPatch) {
  const auto sum = run_scenario(small_patch(30, 120), quiet());
  EXPECT_EQ(sum["outcome"].get<std::string>(), "stopped");
  EXPECT_EQ(sum["residual_velocity_m_s"].get<double>(), 0.0);
}

// The compression update is skipped where a particle's volume has not changed since an update at
// the same energy (ForceScratch::eos_current). The skip must change nothing: a run that forces
// every update is the same to the bit, through contact, heating and failure.
TEST(Impact, SkippedCompressionUpdatesChangeNothing) {
  const Scenario s = small_patch(600, 30);
  Simulation skipping(s), updating(s);
  std::size_t skipped = 0;
  for (int k = 0; k < 400; ++k) {
    for (std::size_t i = 0; i < skipping.particles.size(); ++i)
      skipped += skipping.scratch.eos_current[i] && skipping.particles.vol[i] == skipping.particles.vol_prev[i];
    std::fill(updating.scratch.eos_current.begin(), updating.scratch.eos_current.end(), 0);
    skipping.step();
    updating.step();
  }
  const auto& a = skipping.particles;
  const auto& b = updating.particles;
  double heat = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.internal_energy[i], b.internal_energy[i]) << "particle " << i;
    ASSERT_EQ(a.pressure[i], b.pressure[i]) << "particle " << i;
    ASSERT_EQ(a.x[i], b.x[i]) << "particle " << i;
    ASSERT_EQ(a.vz[i], b.vz[i]) << "particle " << i;
    heat += a.heat[i];
  }
  EXPECT_GT(skipped, 100 * a.size());  // most of the updates were skipped
  EXPECT_GT(heat, 0);                  // and heat was deposited, which must undo the skip
  EXPECT_GT(skipping.scratch.touching_pairs(), 100u);
}

// A step that ends with StepEnd::continues does the next step's first half kick and drift in the
// same pass as its own second half kick (Simulation::kick_into_next), and the friction heat
// takes v(n+1) from the copies that pass made. Every value must be the one the two passes give:
// runs of 400 steps through contact, heating and failure, one of plain steps, one continuing every
// step and one continuing all but every seventh, end in the same state to the bit, with the same
// kinetic energy after every step and the same sums in the ledger. (Not an Impact test, so that
// the sanitizer build runs it too: scripts/test_sanitized.sh.)
TEST(Integrator, StepsThatContinueGiveTheSameNumbersAsStepsThatEnd) {
  const Scenario s = small_patch(600, 30);
  Simulation plain(s), fused(s), mixed(s);
  for (int k = 0; k < 400; ++k) {
    const bool last = k + 1 == 400;
    plain.step();
    fused.step(last ? Simulation::StepEnd::observed : Simulation::StepEnd::continues);
    mixed.step(last || k % 7 == 6 ? Simulation::StepEnd::observed : Simulation::StepEnd::continues);
    ASSERT_EQ(plain.translational_kinetic(), fused.translational_kinetic()) << "step " << k;
    ASSERT_EQ(plain.translational_kinetic(), mixed.translational_kinetic()) << "step " << k;
    ASSERT_EQ(plain.dt(), fused.dt()) << "step " << k;
    ASSERT_EQ(fused.drift_pending(), !last);
  }
  EXPECT_FALSE(mixed.drift_pending());
  for (const Simulation* other : {&fused, &mixed}) {
    expect_same_state(plain, *other);
    EXPECT_EQ(plain.time(), other->time());
    EXPECT_EQ(plain.bodies[0].velocity.z, other->bodies[0].velocity.z);
  }
  // the run did what the check needs: contact, friction heat and failure
  const EnergyLedger e = plain.energy();
  EXPECT_GT(e.dissipated_friction, 0);
  EXPECT_GT(e.dissipated_damage, 0);
  EXPECT_GT(plain.failed_particles(), 0);
}

// A run ends a step observed wherever something reads the state after it (a history row, a
// snapshot, a checkpoint, the end, a possible stop) and continues the others. Its results are those
// of a run that ends every step observed, for a perforation and for a stop (whose velocity, not a
// known time, decides it).
TEST(Impact, ARunThatContinuesItsStepsGivesTheResultsOfOneThatDoesNot) {
  for (const double v : {600.0, 30.0}) {
    const Scenario s = small_patch(v, v > 100 ? 30 : 120);
    RunOptions every = quiet();
    every.fuse_steps = false;
    const auto a = run_scenario(s, every);
    const auto b = run_scenario(s, quiet());
    EXPECT_EQ(a["outcome"], b["outcome"]) << v << " m/s";
    EXPECT_EQ(a["outcome_reason"], b["outcome_reason"]) << v << " m/s";
    EXPECT_EQ(a["steps"], b["steps"]) << v << " m/s";
    EXPECT_EQ(a["end_time_us"], b["end_time_us"]) << v << " m/s";
    EXPECT_EQ(a["projectile_axial_velocity_end_m_s"], b["projectile_axial_velocity_end_m_s"]) << v << " m/s";
    EXPECT_EQ(a["failed_particles"], b["failed_particles"]) << v << " m/s";
    EXPECT_EQ(a["energy_j"], b["energy_j"]) << v << " m/s";
    // (the runs differ: most of the second's steps continued, none of the first's)
    EXPECT_EQ(a["steps_continued"].get<long>(), 0);
    EXPECT_GT(b["steps_continued"].get<long>(), b["steps"].get<long>() / 2) << v << " m/s";
  }
}

// The integrator's, the damage, the bar and the heat loops cut their ranges among the threads by
// the threads' measured speeds (ThreadSplit). Where the cuts fall must change nothing: two runs
// with the cuts held far apart, one each way, and one whose cuts move freely, are the same to the
// bit through contact, heating and failure, in the state and in the sums of the energy ledger.
TEST(Impact, HowTheLoopsAreCutAmongTheThreadsChangesNoResult) {
  if (omp_get_max_threads() < 2) GTEST_SKIP() << "needs two OpenMP threads";
  const Scenario s = small_patch(600, 30);
  Simulation first_heavy(s), last_heavy(s), moving(s);
  first_heavy.hold_thread_shares({0.85, 0.15});
  last_heavy.hold_thread_shares({0.15, 0.85});
  ASSERT_GT(first_heavy.particles.size(), 8 * ThreadSplit::kGrain);  // cuts far apart, in grains
  for (int k = 0; k < 400; ++k) {
    first_heavy.step();
    last_heavy.step();
    moving.step();
    ASSERT_EQ(first_heavy.translational_kinetic(), last_heavy.translational_kinetic()) << "step " << k;
    ASSERT_EQ(first_heavy.translational_kinetic(), moving.translational_kinetic()) << "step " << k;
  }
  for (const Simulation* other : {&last_heavy, &moving}) expect_same_state(first_heavy, *other);
  // the run did what the check needs: contact, friction heat and failure
  const EnergyLedger e = first_heavy.energy();
  EXPECT_GT(e.dissipated_friction, 0);
  EXPECT_GT(e.dissipated_damage, 0);
  EXPECT_GT(first_heavy.failed_particles(), 0);
}

// The contact passes cut the rows into shares by the number of threads (ForceScratch::
// pair_shares), and the shares into blocks: how many threads run must change nothing either.
// One run on one thread and one on two are the same to the bit through contact, compression,
// heating and failure. (Each Mie-Grueneisen or mixture compression update takes one vectorised
// loop wherever it falls, CompressionStage: a particle updated on its own rounds differently.)
// The same with the reference model (the reference friction law, on a neat shear stress so that
// it acts: its nominal areas are staged per pair from the particles' contact counts).
TEST(Impact, TheNumberOfThreadsChangesNoResult) {
  if (omp_get_max_threads() < 2) GTEST_SKIP() << "needs two OpenMP threads";
  const int threads = omp_get_max_threads();
  const Scenario reference = small_patch(600, 30, {"physics.model=reference", "physics.friction_stress_mpa=50"});
  ASSERT_EQ(reference.physics.friction_law, "reference");
  for (const Scenario& s : {small_patch(600, 30), reference}) {
    omp_set_num_threads(1);
    Simulation one(s);
    omp_set_num_threads(2);
    Simulation two(s);
    ASSERT_GT(one.particles.size(), 8 * ThreadSplit::kGrain);
    for (int k = 0; k < 400; ++k) {
      omp_set_num_threads(1);
      one.step();
      omp_set_num_threads(2);
      two.step();
      ASSERT_EQ(one.translational_kinetic(), two.translational_kinetic()) << s.physics.model << ", step " << k;
    }
    omp_set_num_threads(threads);
    expect_same_state(one, two);
    const EnergyLedger e = one.energy();
    EXPECT_GT(e.dissipated_friction, 0) << s.physics.model;
    EXPECT_GT(e.dissipated_damage, 0) << s.physics.model;
    EXPECT_GT(one.failed_particles(), 0) << s.physics.model;
  }
}
