// Robust runs: injected faults are caught within one step with a diagnosis, runs are
// deterministic, and the scenario parser survives random input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "driver/run.hpp"
#include "io/scenario.hpp"
#include "solver/simulation.hpp"

using namespace weft;

namespace {
Scenario tiny() {
  return scenario_from_string(R"(
name = "tiny"
[target]
width_cm = 0.8
span_cm = 0.8
[projectile]
shape = "flat_cylinder"
mass_g = 0.1
diameter_cm = 0.3
velocity_m_s = 200
[run]
end_time_us = 3
threads = 2
)", "tiny.toml");
}
RunOptions quiet() {
  RunOptions o;
  o.quiet = true;
  return o;
}
}  // namespace

TEST(FaultInjection, NaNIsCaughtWithinOneStep) {
  RunOptions o = quiet();
  long injected_at = -1;
  std::size_t victim = 0;
  o.before_step = [&](Simulation& sim) {
    if (sim.steps() == 20) {
      victim = sim.particles.size() / 3;
      sim.particles.vx[victim] = std::numeric_limits<double>::quiet_NaN();
      injected_at = sim.steps();
    }
  };
  try {
    run_scenario(tiny(), o);
    FAIL() << "the NaN was not caught";
  } catch (const RunFailure& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
    EXPECT_NE(msg.find("particle " + std::to_string(victim)), std::string::npos) << msg;
  }
  EXPECT_EQ(injected_at, 20);
}

TEST(FaultInjection, EnergyBlowUpIsCaughtWithinOneStep) {
  RunOptions o = quiet();
  long caught_after = -1;
  o.before_step = [&](Simulation& sim) {
    if (sim.steps() == 20) sim.particles.vz[sim.particles.size() / 2] = 50.0;  // 500 km/s: energy from nothing
    caught_after = sim.steps();
  };
  try {
    run_scenario(tiny(), o);
    FAIL() << "the energy blow-up was not caught";
  } catch (const RunFailure& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("kinetic energy"), std::string::npos) << msg;
    EXPECT_NE(msg.find("step 21"), std::string::npos) << msg;  // the step right after the injection
  }
  EXPECT_EQ(caught_after, 20);
}

TEST(FaultInjection, EscapedParticleIsDiagnosed) {
  Simulation sim(tiny());
  sim.step();
  sim.particles.x[5] = 1e4;
  try {
    sim.check_state();
    FAIL() << "not caught";
  } catch (const RunFailure& e) {
    EXPECT_NE(std::string(e.what()).find("left the domain"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("particle 5"), std::string::npos);
  }
}

TEST(Determinism, SameScenarioAndThreadsGiveTheSameResult) {
  const auto a = run_scenario(tiny(), quiet());
  const auto b = run_scenario(tiny(), quiet());
  for (const auto& [k, v] : a.items()) {
    if (is_timing_key(k)) continue;
    EXPECT_EQ(v, b[k]) << k;
  }
  EXPECT_GT(a["steps"].get<long>(), 50);
}

// Bounded random fuzzing of the scenario parser: mutations of valid scenarios must either parse
// or raise InputError, never anything else (the sanitizer build checks memory safety too).
TEST(ScenarioFuzz, RandomMutationsParseOrRaiseInputError) {
  const std::vector<std::string> seeds = {
      "name = \"a\"\n[fabric]\nlayers = 2\ncrimp = 0.02\n[projectile]\nvelocity_m_s = 300\n",
      "[target]\nfixture = \"clamped_circle\"\ndiameter_cm = 5.0\n[run]\nend_time_us = 10\n",
      "[physics]\ndamage_steps = 5\nrotational_kappa = 0.2\n[output]\nhistory_interval_us = 1\n",
      "[projectile]\npreset = \"al_cylinder\"\n[target]\nfixture = \"strip_two_clamped_two_free\"\n"};
  const std::string alphabet = "[]=.\"'#\n _abcdefghijklmnopqrstuvwxyz0123456789-+eE{},\\\t";
  std::mt19937 rng(1234);
  int parsed = 0, rejected = 0;
  for (int it = 0; it < 4000; ++it) {
    std::string s = seeds[it % seeds.size()];
    const int edits = 1 + static_cast<int>(rng() % 6);
    for (int e = 0; e < edits && !s.empty(); ++e) {
      const std::size_t pos = rng() % s.size();
      switch (rng() % 4) {
        case 0: s[pos] = alphabet[rng() % alphabet.size()]; break;
        case 1: s.insert(pos, 1, alphabet[rng() % alphabet.size()]); break;
        case 2: s.erase(pos, 1 + rng() % 4); break;
        default: s.insert(pos, s.substr(rng() % s.size(), 1 + rng() % 12)); break;
      }
    }
    try {
      scenario_from_string(s, "fuzz.toml");
      ++parsed;
    } catch (const InputError&) {
      ++rejected;
    } catch (const std::exception& ex) {
      FAIL() << "unexpected exception '" << ex.what() << "' for input:\n" << s;
    }
  }
  EXPECT_GT(parsed, 10);
  EXPECT_GT(rejected, 1000);
}
