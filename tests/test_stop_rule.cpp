// The stop rule (solver/stop_rule.hpp): what lies ahead of the projectile, by construction, and
// small impacts whose outcome is known, normal, oblique, yawed and edge-on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "driver/run.hpp"
#include "io/scenario.hpp"
#include "solver/simulation.hpp"
#include "solver/stop_rule.hpp"
#include "support/test_patch.hpp"

using namespace weft;

namespace {
// The 1 cm x 1 cm patch fixed on two edges, struck by a 0.1 g, 3 mm flat cylinder; `extra` are
// further projectile keys.
Scenario patch(double v_m_s, double end_us, const std::string& extra = "") {
  return scenario_from_string(test::test_patch_toml("stop_rule_patch") + "shape = \"flat_cylinder\"\n" + extra +
                                   "[output]\nhistory_interval_us = 1.0\n",
                               "stop_rule_patch.toml",
                               {"projectile.velocity_m_s=" + std::to_string(v_m_s),
                                "run.end_time_us=" + std::to_string(end_us)});
}
RunOptions quiet() {
  RunOptions o;
  o.quiet = true;
  return o;
}
// Moves the projectile's particles (what the probe reads) by dz along z.
void shift_projectile(Simulation& sim, double dz) {
  const auto& b = sim.bodies[0];
  for (std::size_t j = b.first; j < b.first + b.count; ++j) sim.particles.z[j] += dz;
}
// The projectile's axis (its centre of mass in x, y).
double lateral_distance(const Simulation& sim, std::size_t i) {
  const Vec3 c = sim.bodies[0].position;
  return std::hypot(sim.particles.x[i] - c.x, sim.particles.y[i] - c.y);
}
}  // namespace

// Whether some particle of i's yarn is fixed: the yarns that run between the fixed edges (bars join
// a yarn's particles only; crossing yarns touch, they are not bonded).
bool yarn_is_held(const Simulation& sim, std::size_t i) {
  const auto& p = sim.particles;
  for (std::size_t k = 0; k < p.size(); ++k)
    if (p.fixed[k] && p.yarn[k] == p.yarn[i] && p.layer[k] == p.layer[i]) return true;
  return false;
}

// Above the patch, the projectile has the fabric under its face in front of it: the particles whose
// centres lie inside the face's circle (r = 0.15 cm, to within the silhouette grid's cell and the
// surface particles' size). Those of the yarns that run to the fixed edges are joined to the
// target; those of the crossing yarns are held by contact only.
TEST(StopRule, FabricUnderTheFaceIsAheadAndAttached) {
  Simulation sim(patch(300, 10));
  FabricAheadProbe probe;
  const FabricAhead a = probe.probe(sim);
  int inner = 0, outer = 0, held_inner = 0, held_outer = 0;  // inside r = 0.14 and r = 0.16 cm
  for (std::size_t i = 0; i < sim.particles.size(); ++i) {
    const double r = lateral_distance(sim, i);
    if (sim.particles.kind[i] != 0 || r >= 0.16) continue;
    const bool held = yarn_is_held(sim, i), in = r < 0.14;
    outer += 1;
    held_outer += held ? 1 : 0;
    inner += in ? 1 : 0;
    held_inner += in && held ? 1 : 0;
  }
  ASSERT_GT(inner, 50);
  EXPECT_GE(a.intact, inner);
  EXPECT_LE(a.intact, outer);
  EXPECT_GE(a.attached, held_inner);
  EXPECT_LE(a.attached, held_outer);
  EXPECT_GT(held_inner, 0);
  EXPECT_LT(held_outer, inner);  // the crossing yarns are not joined
  EXPECT_EQ(a.failed, 0);
}

// A friction clamp holds its band as a fixed clamp does: the fabric joined to the gripped
// particles is attached, the same particles as with the band fixed, and so is what is ahead.
TEST(StopRule, AFrictionClampHoldsTheFabricAsAFixedOneDoes) {
  Scenario fixed_s = patch(300, 10);
  Scenario grip_s = fixed_s;
  grip_s.target.clamp = "friction";
  grip_s.target.clamp_pressure_mpa = 10;
  Simulation fixed_sim(fixed_s), grip_sim(grip_s);
  ASSERT_GT(grip_sim.gripped_particles(), 0u);
  FabricAheadProbe a, b;
  const auto& held_fixed = a.attached(fixed_sim);
  const auto& held_grip = b.attached(grip_sim);
  ASSERT_EQ(held_fixed.size(), held_grip.size());
  EXPECT_EQ(held_fixed, held_grip);  // (same generation and sort: the same particle order)
  EXPECT_GT(std::count(held_grip.begin(), held_grip.end(), 1), 100);
  EXPECT_EQ(a.probe(fixed_sim).attached, b.probe(grip_sim).attached);
}

// Carried through and past the patch, nothing is ahead of it.
TEST(StopRule, NothingIsAheadOnceThroughTheFabric) {
  Simulation sim(patch(300, 10));
  shift_projectile(sim, -(sim.weave.top_z - sim.weave.bottom_z) - 1.0);
  FabricAheadProbe probe;
  const FabricAhead a = probe.probe(sim);
  EXPECT_EQ(a.intact, 0);
  EXPECT_EQ(a.failed, 0);
  EXPECT_GT(a.silhouette_cells, 0);
}

// A disc of fabric under the face cut free by a ring of failed particles is a fragment: intact and
// ahead, but joined to nothing fixed. Failing the ring's inside too makes it debris.
TEST(StopRule, APlugCutFreeIsDetached) {
  Simulation sim(patch(300, 10));
  auto& p = sim.particles;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = lateral_distance(sim, i);
    if (p.kind[i] == 0 && r > 0.2 && r < 0.3) p.damage[i] = 1.0;  // a ring several particles wide
  }
  FabricAheadProbe probe;
  const FabricAhead a = probe.probe(sim);
  EXPECT_GT(a.intact, 0);
  EXPECT_EQ(a.attached, 0);
  // The ring's own bars: one whose particles both failed carries no load (eq 4.31), so the cut holds.
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.kind[i] == 0 && lateral_distance(sim, i) <= 0.2) p.damage[i] = 1.0;
  const FabricAhead b = probe.probe(sim);
  EXPECT_EQ(b.intact, 0);
  EXPECT_GT(b.failed, 0);
}

// The same cut with one yarn left whole across the ring keeps the plug joined to the target.
TEST(StopRule, OneWholeYarnKeepsThePlugAttached) {
  Simulation sim(patch(300, 10));
  auto& p = sim.particles;
  // the yarn running to the fixed edges whose particles come nearest the axis
  std::size_t nearest = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.kind[i] == 0 && lateral_distance(sim, i) < lateral_distance(sim, nearest) && yarn_is_held(sim, i)) nearest = i;
  ASSERT_TRUE(yarn_is_held(sim, nearest));
  const int yarn = p.yarn[nearest], layer = p.layer[nearest];
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = lateral_distance(sim, i);
    const bool whole = p.yarn[i] == yarn && p.layer[i] == layer;
    if (p.kind[i] == 0 && r > 0.2 && r < 0.3 && !whole) p.damage[i] = 1.0;
  }
  FabricAheadProbe probe;
  const FabricAhead a = probe.probe(sim);
  EXPECT_GT(a.attached, 0);
}

// A projectile at rest in a dimple of intact fabric is not perforated, however deep the dimple:
// held on the patch below its surface with the fabric wrapped ahead of it, the probe still sees
// that fabric. Here an edge-on disk pressed on the patch until stopped.
TEST(StopRule, AnEdgeOnDiskStoppedByIntactFabricIsNeverPerforated) {
  Scenario s = patch(60, 150, "strike = \"edge\"\nlength_cm = 0.1\n");
  s.physics.failure_strain = 0.9;  // no failure: the fabric must hold it
  s.physics.failure_strain_max = 0.9;
  s.physics.melt_failure = false;
  const auto sum = run_scenario(s, quiet());
  EXPECT_EQ(sum["failed_particles"].get<int>(), 0);
  EXPECT_EQ(sum["outcome"].get<std::string>(), "stopped") << sum["outcome_reason"];
  EXPECT_EQ(sum["outcome_decision"]["clause"].get<std::string>(), "stopped");
  EXPECT_GT(sum["outcome_decision"]["nose_depth_cm"].get<double>(), sum["outcome_decision"]["pass_depth_cm"].get<double>())
      << "the dimple must be deeper than the stack, so that only the fabric ahead can hold the rule back";
}

// Through the patch: normal, oblique and yawed, a fast cylinder perforates, with nothing attached
// ahead and its velocity settled; a slow one is stopped.
TEST(StopRule, NormalObliqueAndYawedImpactsAreDecided) {
  for (const std::string attitude : {"", "obliquity_deg = 30\n", "yaw_deg = 20\n"}) {
    const auto fast = run_scenario(patch(600, 40, attitude), quiet());
    EXPECT_EQ(fast["outcome"].get<std::string>(), "perforated") << attitude << fast["outcome_reason"];
    const auto& d = fast["outcome_decision"];
    EXPECT_EQ(d["clause"].get<std::string>(), "perforated") << attitude;
    EXPECT_EQ(d["attached_ahead"].get<int>(), 0) << attitude;
    EXPECT_LT(d["velocity_change_fraction"].get<double>(), StopRule::settle_fraction) << attitude;
    EXPECT_GT(fast["residual_velocity_m_s"].get<double>(), 300.0) << attitude;
    EXPECT_LT(fast["residual_velocity_m_s"].get<double>(), 600.0) << attitude;
    EXPECT_GT(fast["failed_particles"].get<int>(), 0) << attitude;
    const auto slow = run_scenario(patch(30, 120, attitude), quiet());
    EXPECT_EQ(slow["outcome"].get<std::string>(), "stopped") << attitude << slow["outcome_reason"];
  }
}

// The steel disk edge first on three physical layers as one, in a 5.5 cm clamped circle: the disk's
// edge rests in a dimple of intact fabric deeper than the stack, with only a few of its particles
// touching. Through 15 us nothing has failed and nothing is decided: the fabric ahead holds the rule
// back (a rule that watched which particles touch called this perforated at 9.6 us, at the impact
// speed).
TEST(StopRule, AnEdgeOnSteelDiskInADimpleOfIntactFabricIsNotPerforated) {
  const Scenario s = scenario_from_string(R"(name = "edge_on_disk"
[fabric]
layers = 1
multilayer_as_one = 3
[target]
fixture = "clamped_circle"
diameter_cm = 5.5
[projectile]
preset = "steel_disk"
velocity_m_s = 297
[run]
end_time_us = 15
)", "edge_on_disk.toml");
  const auto sum = run_scenario(s, quiet());
  EXPECT_EQ(sum["outcome"].get<std::string>(), "in_contact_at_end") << sum["outcome_reason"];
  const auto& d = sum["outcome_decision"];
  EXPECT_EQ(d["clause"].get<std::string>(), "end_time");
  EXPECT_GT(d["nose_depth_cm"].get<double>(), d["pass_depth_cm"].get<double>());
  EXPECT_GT(d["attached_ahead"].get<int>(), 0);
  EXPECT_EQ(sum["failed_particles"].get<int>(), 0);
}
