// Fixtures and layered targets: the clamped particles of each fixture against its
// clamped area, the circle fixtures' modelled region, stacks of layers that start apart and stay
// apart under load, the multilayer-as-one geometry of section 5.7.3, and a run of every
// projectile and fixture.
#include <gtest/gtest.h>

#include <cmath>

#include "driver/run.hpp"
#include "geometry/fixture.hpp"
#include "geometry/weave.hpp"
#include "geometry/woven_geometry.hpp"
#include "interactions/ellipsoid_overlap.hpp"
#include "io/scenario.hpp"
#include "materials/material.hpp"
#include "solver/simulation.hpp"

using namespace weft;

namespace {
constexpr double pi = 3.14159265358979323846;

struct Generated {
  WovenGeometry g;
  ParticleState p;
  BondTable bonds;
  WeaveStats st;
};
Generated generate(const Fixture& fx, int layers = 1, int as_one = 1) {
  Generated out;
  out.g = WovenGeometry::derive(FabricSpec{}, as_one);
  out.st = generate_weave(out.g, fx, layers, true, kevlar_km2(), 0, out.p, out.bonds);
  out.bonds.finalize(out.p.size());
  return out;
}

// Lengths of the boundaries that cut through the lattice (the others follow its footprint's
// edges): of the clamped region (the clamp lines, and for circular fixtures the outer edge of the
// modelled fabric), and of the modelled region.
double clamped_cut_length(const Fixture& f, double ly) {
  const double r0 = 0.5 * f.diameter, rc = 0.5 * f.diameter + f.clamp;
  if (f.kind == "clamped_circle") return 2 * pi * r0 + 2 * pi * rc;
  if (f.kind == "strip_across_circle") return 4 * r0 * std::asin(ly / r0) + 4 * rc * std::asin(ly / rc);
  return 2 * 2 * ly;
}
double modelled_cut_length(const Fixture& f, double ly) {
  const double rc = 0.5 * f.diameter + f.clamp;
  if (f.kind == "clamped_circle") return 2 * pi * rc;
  if (f.kind == "strip_across_circle") return 4 * rc * std::asin(ly / rc);
  return 0.0;
}

void expect_clamped_area(const Fixture& fx) {
  const Generated t = generate(fx);
  const double cell = 1.0 / t.g.particles_per_cm2;  // area each particle stands for
  const double row = 2.0 * t.g.l1;                  // one particle row
  std::size_t fixed = 0;
  for (std::size_t i = 0; i < t.p.size(); ++i) {
    fixed += t.p.fixed[i];
    EXPECT_EQ(static_cast<bool>(t.p.fixed[i]), fx.clamped(t.p.x[i], t.p.y[i]));
    ASSERT_TRUE(fx.modelled(t.p.x[i], t.p.y[i]));
  }
  EXPECT_EQ(fixed, t.st.fixed);
  const double lx = t.st.lattice_hx, ly = t.st.lattice_hy;
  // count x area per particle vs the area, within one particle row along the boundaries
  const double tol_c = clamped_cut_length(fx, ly) * row, tol_m = modelled_cut_length(fx, ly) * row + 1e-9;
  EXPECT_NEAR(fixed * cell, fx.clamped_area(lx, ly), tol_c) << fx.kind;
  EXPECT_NEAR(t.p.size() * cell, fx.modelled_area(lx, ly), tol_m) << fx.kind;
  EXPECT_NEAR((t.p.size() - fixed) * cell, fx.modelled_area(lx, ly) - fx.clamped_area(lx, ly), tol_c + tol_m) << fx.kind;
  // the lattice covers the fixture's fabric (to within a yarn pitch on each straight side)
  EXPECT_NEAR(fx.modelled_area(lx, ly), fx.modelled_area(), 2 * (fx.half_x() + fx.half_y()) * 2 * t.g.yarn_pitch) << fx.kind;
  // the clamped band is real: several rows of particles
  EXPECT_GT(fixed * cell, 3 * tol_c) << fx.kind;
}
}  // namespace

TEST(Fixtures, ClampedParticlesMatchTheClampedArea) {
  Fixture a;  // FSP strip, shortened: 1.0 wide, held on two edges 1.4 apart
  a.width = 1.0;
  a.span = 1.4;
  a.clamp = 0.2;
  expect_clamped_area(a);
  Fixture b = a;
  b.kind = "strip_two_clamped_two_free";
  expect_clamped_area(b);
  Fixture c;
  c.kind = "clamped_circle";
  c.diameter = 3.0;
  c.clamp = 0.2;
  expect_clamped_area(c);
  Fixture d;
  d.kind = "strip_across_circle";
  d.diameter = 4.0;
  d.width = 2.0;
  d.clamp = 0.2;
  expect_clamped_area(d);
}

TEST(Fixtures, ClampedCircleModelsOnlyTheCirclePlusTheClampBand) {
  Fixture c;
  c.kind = "clamped_circle";
  c.diameter = 3.0;
  c.clamp = 0.2;
  const Generated t = generate(c);
  const double rc = 1.7;
  double rmax = 0;
  for (std::size_t i = 0; i < t.p.size(); ++i) rmax = std::max(rmax, std::hypot(t.p.x[i], t.p.y[i]));
  EXPECT_LE(rmax, rc + 1e-12);
  EXPECT_GT(rmax, rc - 2 * t.g.l1);  // and the lattice reaches the band's outer edge
  EXPECT_NEAR(c.clamped_area(), pi * (rc * rc - 1.5 * 1.5), 1e-6);
  EXPECT_NEAR(t.p.size() / t.g.particles_per_cm2, pi * rc * rc, 2 * pi * rc * 2 * t.g.l1);
  // Every chain bar joins neighbours (trimming broke no chain into a long bar).
  for (std::size_t b = 0; b < t.bonds.bars(); ++b)
    EXPECT_LT(t.bonds.l0[b], t.g.diagonal_bar_length + 1e-12);
}

TEST(Fixtures, StripAcrossCircleIsClampedOutsideTheCircle) {
  Fixture d;
  d.kind = "strip_across_circle";
  d.diameter = 4.0;
  d.width = 2.0;
  d.clamp = 0.2;
  const Generated t = generate(d);
  double ymax = 0, free_xmax_centre = 0, free_xmax_edge = 0;
  for (std::size_t i = 0; i < t.p.size(); ++i) {
    ymax = std::max(ymax, std::abs(t.p.y[i]));
    if (t.p.fixed[i]) continue;
    if (std::abs(t.p.y[i]) < 0.1) free_xmax_centre = std::max(free_xmax_centre, std::abs(t.p.x[i]));
    if (std::abs(t.p.y[i]) > 0.9) free_xmax_edge = std::max(free_xmax_edge, std::abs(t.p.x[i]));
  }
  EXPECT_LE(ymax, 1.0);
  EXPECT_GT(ymax, 1.0 - t.g.yarn_pitch);  // whole yarns across the strip
  // The free span follows the circle: 4.0 cm on the centre line, sqrt(4^2 - 2^2) = 3.46 at the edges.
  EXPECT_NEAR(2 * free_xmax_centre, 4.0, 4 * t.g.l1);
  EXPECT_NEAR(2 * free_xmax_edge, 2 * std::sqrt(4.0 - 0.81), 4 * t.g.l1);
}

TEST(Layers, StackStartsWithoutOverlapBetweenLayers) {
  Fixture f;
  f.width = 0.4;
  f.span = 0.3;
  f.clamp = 0.05;
  const Generated t = generate(f, 3);
  ASSERT_EQ(t.p.size(), 3 * t.st.per_layer);
  const WovenGeometry& g = t.g;
  int close_pairs = 0;
  for (std::size_t i = 0; i < t.p.size(); ++i) {
    // Each layer is the same lattice, layer_spacing lower.
    if (t.p.layer[i] > 0) {
      const std::size_t j = i - t.st.per_layer;
      EXPECT_DOUBLE_EQ(t.p.x[i], t.p.x[j]);
      EXPECT_DOUBLE_EQ(t.p.y[i], t.p.y[j]);
      EXPECT_NEAR(t.p.z[j] - t.p.z[i], g.layer_spacing, 1e-12);
    }
    const Mat3 Ri = rotation_matrix(t.p.orientation(i));
    const Vec3 inv_i{1 / (t.p.ax[i] * t.p.ax[i]), 1 / (t.p.ay[i] * t.p.ay[i]), 1 / (t.p.az[i] * t.p.az[i])};
    for (std::size_t j = i + 1; j < t.p.size(); ++j) {
      if (t.p.layer[j] == t.p.layer[i]) continue;
      const Vec3 d = t.p.position(j) - t.p.position(i);
      const double dist = norm(d);
      if (dist > 2.5 * g.h1) continue;
      ++close_pairs;
      const Vec3 n = d / dist;
      const Mat3 Rj = rotation_matrix(t.p.orientation(j));
      const Vec3 inv_j{1 / (t.p.ax[j] * t.p.ax[j]), 1 / (t.p.ay[j] * t.p.ay[j]), 1 / (t.p.az[j] * t.p.az[j])};
      const double ri = directional_radius(Ri, inv_i, n, dist).r, rj = directional_radius(Rj, inv_j, n, dist).r;
      ASSERT_EQ(sphere_lens(dist, ri, rj).volume, 0.0) << i << " " << j;
    }
  }
  EXPECT_GT(close_pairs, 100);  // the layers are in contact range: the check is not vacuous
  // The outer surfaces of the stack.
  EXPECT_NEAR(t.st.top_z - t.st.bottom_z, 2 * g.layer_spacing + 2 * (g.l2 + g.h2), 1e-12);
}

TEST(Layers, StackKeepsTheLayersApartUnderPressure) {
  // A 2-layer patch pressed by a rigid flat projectile at low speed (no failure).
  Scenario s = scenario_from_string(R"(
name = "press"
[fabric]
layers = 2
[target]
width_cm = 0.6
span_cm = 0.6
clamp_width_cm = 0.05
[projectile]
preset = "fsp_22"
shape = "flat_cylinder"
mass_g = 0.1
diameter_cm = 0.3
velocity_m_s = 40
[physics]
melt_failure = false
rate_dependent_failure = false
failure_strain = 0.9
failure_strain_max = 0.9
)", "press.toml");
  Simulation sim(s);
  const auto& p = sim.particles;
  const std::size_t per = sim.weave.per_layer;
  const WovenGeometry& g = sim.geometry;
  // layer-0 particle i and layer-1 particles near it in plane (particles are sorted in space, so
  // select layers by their layer index)
  std::vector<std::size_t> layer0, layer1;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.layer[i] == 0) layer0.push_back(i);
    if (p.layer[i] == 1) layer1.push_back(i);
  }
  ASSERT_EQ(layer0.size(), per);
  ASSERT_EQ(layer1.size(), per);
  std::vector<std::vector<std::size_t>> below(p.size());
  for (std::size_t i : layer0)
    for (std::size_t j : layer1)
      if (std::hypot(p.x[i] - p.x[j], p.y[i] - p.y[j]) < g.h1) below[i].push_back(j);
  double min_gap = 1e9, layer1_push = 0;
  for (int step = 0; step < 600 && sim.time() < 6.0; ++step) {
    sim.step();
    if (step % 25) continue;
    for (std::size_t i : layer0)
      for (std::size_t j : below[i]) {
        if (std::hypot(p.x[i] - p.x[j], p.y[i] - p.y[j]) > g.h1) continue;  // only at the same x, y
        min_gap = std::min(min_gap, p.z[i] - p.z[j]);
        ASSERT_GT(p.z[i], p.z[j]) << "layer 0 particle " << i << " passed below layer 1 particle " << j
                                  << " at t = " << sim.time();
      }
    for (std::size_t j : layer1) layer1_push = std::min(layer1_push, p.z[j] - p.z0[j]);
  }
  sim.check_state();
  // The load went through the stack: layer 1 was pushed down, and the layers were pressed closer
  // than they started (the up/down particles over each other start 2 h2 + gap apart).
  EXPECT_LT(layer1_push, -0.5 * g.layer_spacing) << "layer 1 was not pressed";
  EXPECT_LT(min_gap, g.layer_spacing - 2 * g.l2) << "the layers never touched";
  EXPECT_GT(min_gap, 0.5 * (g.layer_spacing - 2 * g.l2)) << "the layers interpenetrated";
}

TEST(Layers, MultilayerAsOneFollowsSection573) {
  for (const char* mass_model : {"areal_density", "ellipsoid"}) {
    FabricSpec spec;
    spec.mass_model = mass_model;
    const WovenGeometry g1 = WovenGeometry::derive(spec), g3 = WovenGeometry::derive(spec, 3);
    // one layer of three times the thickness, the same crimp: every length three times
    EXPECT_NEAR(g3.phi, g1.phi, 1e-12);
    for (auto [a, b] : {std::pair{g3.l1, g1.l1}, {g3.l2, g1.l2}, {g3.h1, g1.h1}, {g3.h2, g1.h2}, {g3.h3, g1.h3},
                        {g3.yarn_pitch, g1.yarn_pitch}, {g3.layer_spacing, g1.layer_spacing},
                        {g3.flat_bar_length, g1.flat_bar_length}, {g3.diagonal_bar_length, g1.diagonal_bar_length}})
      EXPECT_NEAR(a / b, 3.0, 1e-12);
    EXPECT_NEAR(g1.particles_per_cm2 / g3.particles_per_cm2, 9.0, 1e-9);     // n^2 fewer per area
    EXPECT_NEAR(g3.particle_volume / g1.particle_volume, 27.0, 1e-9);        // n^3 larger
    EXPECT_NEAR(g3.particle_mass / g1.particle_mass, 27.0, 1e-9);
    EXPECT_NEAR(g3.solid_volume / g1.solid_volume, 27.0, 1e-9);
    EXPECT_NEAR(g3.areal_density / g1.areal_density, 3.0, 1e-9);             // n times one layer's
  }
  // The generated target: about a ninth of the particles over the same fixture.
  Fixture c;
  c.kind = "clamped_circle";
  c.diameter = 3.0;
  c.clamp = 0.2;
  const Generated t1 = generate(c, 1, 1), t3 = generate(c, 1, 3);
  EXPECT_NEAR(static_cast<double>(t1.p.size()) / t3.p.size(), 9.0, 0.5);
  EXPECT_NEAR(t3.p.size() * t3.g.particle_mass / (t1.p.size() * t1.g.particle_mass), 3.0, 0.2);
}

TEST(Layers, SummaryReportsTheModelledLayers) {
  Scenario s = scenario_from_string(R"(
[fabric]
layers = 2
multilayer_as_one = 3
[target]
width_cm = 1.2
span_cm = 1.2
[run]
end_time_us = 0.2
)", "ml.toml");
  RunOptions o;
  o.quiet = true;
  const auto sum = run_scenario(s, o);
  EXPECT_EQ(sum["layers"].get<int>(), 2);
  EXPECT_EQ(sum["modelled_physical_layers"].get<int>(), 6);
  EXPECT_NEAR(sum["target_areal_density_g_cm2"].get<double>(), 6 * 0.0180, 1e-12);
}

TEST(Layers, EveryProjectileAndFixtureRuns) {
  // Small targets (three layers modelled as one) and a few steps each: every projectile on one
  // fixture, every fixture with the FSP.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"fsp_22", "fixture = \"strip_two_fixed_two_free\"\nwidth_cm = 1.0\nspan_cm = 1.0"},
      {"fsp_22", "fixture = \"strip_two_clamped_two_free\"\nwidth_cm = 1.0\nspan_cm = 1.0"},
      {"fsp_22", "fixture = \"clamped_circle\"\ndiameter_cm = 1.2"},
      {"fsp_22", "fixture = \"strip_across_circle\"\ndiameter_cm = 1.4\nwidth_cm = 1.0"},
      {"al_cylinder", "fixture = \"strip_across_circle\"\ndiameter_cm = 2.0\nwidth_cm = 1.6"},
      {"steel_disk", "fixture = \"clamped_circle\"\ndiameter_cm = 4.1"},
  };
  for (const auto& [projectile, target] : cases) {
    Scenario s = scenario_from_string("[fabric]\nlayers = 2\nmultilayer_as_one = 3\n[projectile]\npreset = \"" + projectile +
                                           "\"\nspin = true\n[target]\n" + target + "\n[run]\nend_time_us = 0.1\n",
                                       "every.toml");
    RunOptions o;
    o.quiet = true;
    const auto sum = run_scenario(s, o);
    EXPECT_TRUE(sum["complete"].get<bool>()) << projectile << " " << target;
    EXPECT_GT(sum["steps"].get<long>(), 0) << projectile << " " << target;
    EXPECT_GT(sum["fixed_particles"].get<long>(), 0) << projectile << " " << target;
    EXPECT_NEAR(sum["impact_velocity_m_s"].get<double>(), 300.0, 1e-9);
  }
}
