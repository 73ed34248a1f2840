// The friction clamp (materials/clamp_grip.hpp, target.clamp = "friction"): the grip law against
// its closed forms, and a gripped sheet that slips under a light grip and is held by a firm one.
#include <gtest/gtest.h>

#include <cmath>

#include "io/scenario.hpp"
#include "materials/clamp_grip.hpp"
#include "solver/simulation.hpp"
#include "support/test_patch.hpp"

using namespace weft;

// Below the hold stretch capacity / k the grip is a spring (no slide, no heat); beyond it the
// force is the capacity, opposite the stretch, and the anchor slides to the hold stretch with
// the friction's work (capacity x slide) as heat; along z it is a spring to the initial height.
TEST(ClampGrip, IsASpringCappedAtItsCapacityInThePlane) {
  const ClampGrip g{2.0, 0.01};  // hold stretch 0.005
  const auto a = g.apply(0.003, -0.002, 0.0, 0.0, 0.0, 0.0);  // |d| = 0.0036 < 0.005
  EXPECT_DOUBLE_EQ(a.fx, -0.006);
  EXPECT_DOUBLE_EQ(a.fy, 0.004);
  EXPECT_EQ(a.ax, 0.0);
  EXPECT_EQ(a.heat, 0.0);
  const auto b = g.apply(1.03, 0.04, 0.2, 1.0, 0.0, 0.1);  // d = (0.03, 0.04), |d| = 0.05
  EXPECT_NEAR(std::hypot(b.fx, b.fy), 0.01, 1e-15);
  EXPECT_NEAR(b.fx / b.fy, 0.75, 1e-12);
  EXPECT_LT(b.fx, 0.0);
  EXPECT_NEAR(std::hypot(1.03 - b.ax, 0.04 - b.ay), 0.005, 1e-15);
  EXPECT_NEAR(b.heat, 0.01 * (0.05 - 0.005), 1e-15);  // capacity x slide
  EXPECT_DOUBLE_EQ(b.fz, -2.0 * 0.1);
  const auto c = g.apply(b.ax + 0.004, b.ay, 0.1, b.ax, b.ay, 0.1);  // back inside: holds
  EXPECT_EQ(c.heat, 0.0);
}

namespace {
// The test patch with a friction clamp, no contact friction and no failure, the projectile at
// rest, and the whole sheet sliding along x at v0 (in its plane: no bar stretches at first).
struct SlidingSheet {
  Simulation sim;
  double v0 = 0.001;  // cm/us (10 m/s)
  double mass = 0;    // of the mobile fabric
  SlidingSheet(double pressure_mpa, bool all_gripped) : sim(scenario(pressure_mpa, all_gripped)) {
    auto& p = sim.particles;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.kind[i] != 0 || p.fixed[i]) continue;
      p.vx[i] = v0;
      mass += p.mass[i];
    }
    sim.bodies[0].velocity = {0, 0, 0};
    sim.recompute();
  }
  static Scenario scenario(double pressure_mpa, bool all_gripped) {
    Scenario s = scenario_from_string(test::test_patch_toml("grip"), "grip.toml");
    if (all_gripped) {  // a free span of a sliver: the band is nearly all the patch
      s.target.span_cm = 0.02;
      s.target.clamp_width_cm = 0.6;
    }
    s.target.clamp = "friction";
    s.target.clamp_pressure_mpa = pressure_mpa;
    s.physics.friction_coefficient = 0;
    s.physics.failure_strain = 0.9;
    s.physics.failure_strain_max = 0.9;
    return s;
  }
  double momentum_x() const {
    double P = 0;
    const auto& p = sim.particles;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.kind[i] == 0 && !p.fixed[i]) P += p.mass[i] * p.vx[i];
    return P;
  }
};
}  // namespace

// A sheet gripped nearly everywhere, sliding under a light grip: every gripped particle slips, so
// the momentum falls at the band's whole capacity, dP/dt = -N C, after the springs' first stretch
// to the hold (an impulse deficit of C t_hold / 2 each); the work, N C v t, is heat; energy closes.
TEST(ClampGrip, ASlidingSheetSlowsAtTheBandsCapacity) {
  SlidingSheet probe(1.0, true);
  const double per_mpa = probe.sim.params.grip.capacity;
  const double n = static_cast<double>(probe.sim.gripped_particles());
  ASSERT_GT(n, 50);
  const double t_end = 3.0;  // us: a tenth of the momentum gone by then
  SlidingSheet sheet(0.1 * probe.mass * probe.v0 / (n * per_mpa * t_end), true);
  Simulation& sim = sheet.sim;
  const double C = sim.params.grip.capacity, k = sim.params.grip.stiffness;
  const double P0 = sheet.momentum_x(), E0 = sim.energy().total();
  while (sim.time() < t_end) sim.step();
  const double t = sim.time(), t_hold = C / k / sheet.v0;
  ASSERT_LT(t_hold, 0.1 * t);
  const double lost = P0 - sheet.momentum_x();
  EXPECT_NEAR(lost, n * C * (t - 0.5 * t_hold), 0.002 * lost);
  const auto e = sim.energy();
  const double v_mean = sheet.v0 - 0.5 * lost / sheet.mass;
  EXPECT_NEAR(e.dissipated_friction, n * C * v_mean * (t - t_hold), 0.01 * e.dissipated_friction);
  EXPECT_NEAR(e.total(), E0, 1e-3 * E0);  // (the slide within a step: O(v dt) of the work)
}

// Gripped firmly (1000 MPa): the band holds the sliding sheet back through its springs, and no
// anchor slides, so there is no friction heat.
TEST(ClampGrip, AFirmGripHoldsTheSheet) {
  SlidingSheet sheet(1000, false);
  Simulation& sim = sheet.sim;
  const auto& p = sim.particles;
  double worst = 0;
  while (sim.time() < 3.0) {
    sim.step();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.kind[i] == 0) worst = std::max(worst, std::abs(p.grip_x[i] - p.x0[i]));
  }
  EXPECT_EQ(sim.energy().dissipated_friction, 0.0);
  EXPECT_EQ(worst, 0.0);  // no anchor moved
  EXPECT_LT(sheet.momentum_x(), 0.8 * sheet.mass * sheet.v0);  // held back (free, it would keep all)
}
