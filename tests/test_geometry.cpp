// Woven geometry of section 4.2 against the numbers the reference prints (and model.md).
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "geometry/fixture.hpp"
#include "geometry/projectile.hpp"
#include "geometry/weave.hpp"
#include "geometry/woven_geometry.hpp"
#include "materials/material.hpp"

using namespace weft;

TEST(WovenGeometry, Style706MatchesSection42) {
  const WovenGeometry g = WovenGeometry::derive(FabricSpec{});
  EXPECT_NEAR(g.phi, 1.8873, 5e-4);
  EXPECT_NEAR(g.l1, 0.010852, 2e-6);
  EXPECT_NEAR(g.l2, 0.00575, 1e-9);
  EXPECT_NEAR(g.h2, 0.007134, 1e-6);
  EXPECT_NEAR(g.h1, 0.009520, 2e-6);
  EXPECT_NEAR(g.h3, 0.009520, 2e-6);
  EXPECT_NEAR(g.yarn_pitch, 0.06511, 2e-5);
  EXPECT_NEAR(g.yarns_per_inch, 39.0, 0.05);
  EXPECT_NEAR(g.particles_per_cm2, 2830.6, 0.5);
  EXPECT_NEAR(g.particle_mass * g.particles_per_cm2, 0.0180, 1e-12);
  EXPECT_NEAR(g.diagonal_bar_length, 0.022452, 2e-6);
  // eq 4.3: one flat and two diagonal bars over three flat lengths give the crimp exactly.
  EXPECT_NEAR((g.flat_bar_length + 2 * g.diagonal_bar_length) / (3 * g.flat_bar_length), 1.023, 1e-12);
}

TEST(WovenGeometry, MultilayerAsOneScales) {
  const WovenGeometry g1 = WovenGeometry::derive(FabricSpec{});
  const WovenGeometry g3 = WovenGeometry::derive(FabricSpec{}, 3);
  EXPECT_NEAR(g3.l1 / g1.l1, 3.0, 1e-12);
  EXPECT_NEAR(g3.particles_per_cm2 * 9.0, g1.particles_per_cm2, 1e-9);
  EXPECT_NEAR(g3.areal_density, 3.0 * g1.areal_density, 1e-12);
  EXPECT_NEAR(g3.particle_mass / g1.particle_mass, 27.0, 1e-9);
}

TEST(WovenGeometry, YarnScaleKeepsTheArealDensityAndTheStiffnessPerWidth) {
  const WovenGeometry g1 = WovenGeometry::derive(FabricSpec{});
  const WovenGeometry g2 = WovenGeometry::derive(FabricSpec{}, 1, 2);
  EXPECT_NEAR(g2.l1 / g1.l1, 2.0, 1e-12);
  EXPECT_NEAR(g2.h2 / g1.h2, 2.0, 1e-12);
  EXPECT_NEAR(g2.particles_per_cm2 * 4.0, g1.particles_per_cm2, 1e-9);
  EXPECT_NEAR(g2.areal_density, g1.areal_density, 1e-12);  // the same fabric, coarser
  EXPECT_NEAR(g2.particle_mass / g1.particle_mass, 4.0, 1e-9);
  // The yarns' axial rigidity per width, E A per yarn pitch with A = V_s / L, is the real fabric's:
  // the same tension per width at the same strain.
  const auto per_width = [](const WovenGeometry& g) { return g.solid_volume / g.flat_bar_length / g.yarn_pitch; };
  EXPECT_NEAR(per_width(g2) / per_width(g1), 1.0, 1e-9);
  // With multilayer-as-one it composes: lengths x n k, areal density x n.
  const WovenGeometry g32 = WovenGeometry::derive(FabricSpec{}, 3, 2);
  EXPECT_NEAR(g32.l1 / g1.l1, 6.0, 1e-12);
  EXPECT_NEAR(g32.areal_density, 3.0 * g1.areal_density, 1e-12);
  FabricSpec ellipsoid;
  ellipsoid.mass_model = "ellipsoid";
  EXPECT_THROW(WovenGeometry::derive(ellipsoid, 1, 2), std::invalid_argument);
  EXPECT_THROW(WovenGeometry::derive(FabricSpec{}, 1, 0), std::invalid_argument);
}

TEST(WovenGeometry, EllipsoidMassModelIsTheLiteralReference) {
  FabricSpec s;
  s.mass_model = "ellipsoid";
  const WovenGeometry g = WovenGeometry::derive(s);
  EXPECT_NEAR(g.areal_density, 0.0111, 1e-4);  // model.md: 0.0111 g/cm^2
}

class WeaveTest : public ::testing::Test {
 protected:
  void SetUp() override {
    g = WovenGeometry::derive(FabricSpec{});
    fx.width = 0.6;
    fx.span = 0.8;
    fx.clamp = 0.1;
    st = generate_weave(g, fx, 1, true, kevlar_km2(), 0, p, bonds);
    bonds.finalize(p.size());
  }
  WovenGeometry g;
  Fixture fx;
  ParticleState p;
  BondTable bonds;
  WeaveStats st;
};

TEST_F(WeaveTest, CountsAndDensity) {
  const double area = (st.warp_yarns * g.yarn_pitch) * (st.fill_yarns * g.yarn_pitch);
  EXPECT_EQ(p.size(), static_cast<std::size_t>(12 * st.warp_yarns * st.fill_yarns));
  EXPECT_NEAR(p.size() / area, g.particles_per_cm2, 1e-6);
  // Bars: chain bars (n-1 per chain) plus one pair bar per particle pair.
  const std::size_t chains = 2 * (st.warp_yarns + st.fill_yarns);
  EXPECT_EQ(bonds.bars(), p.size() - chains + p.size() / 2);
  // The chain bars join consecutive particles of one chain (along the yarn: warp along x, fill
  // along y); the pair bars join the side-by-side particles of a yarn's two chains, across it
  // (only chain bars enter the failure average, eq 4.42).
  std::size_t pair_bars = 0;
  for (std::size_t b = 0; b < bonds.bars(); ++b) {
    const std::int32_t i = bonds.bi[b], j = bonds.bj[b];
    ASSERT_EQ(p.yarn[i], p.yarn[j]);
    const bool warp = p.yarn[i] < st.warp_yarns;
    const double along = warp ? p.x[j] - p.x[i] : p.y[j] - p.y[i];
    const double across = warp ? p.y[j] - p.y[i] : p.x[j] - p.x[i];
    if (bonds.along_chain[b]) {
      EXPECT_NEAR(std::abs(along), 2 * g.l1, 1e-12) << "bar " << b;
      EXPECT_EQ(across, 0.0) << "bar " << b;
    } else {
      ++pair_bars;
      EXPECT_EQ(along, 0.0) << "bar " << b;
      EXPECT_NEAR(std::abs(across), 2 * g.l3, 1e-12) << "bar " << b;
    }
  }
  EXPECT_EQ(pair_bars, p.size() / 2);
  // every particle has one or two chain bars (n_n of eq 4.42)
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_TRUE(bonds.chain_bars[i] == 1 || bonds.chain_bars[i] == 2) << i;
}

TEST_F(WeaveTest, HeightSequenceAndPhasing) {
  // Every particle at height +-l2 sits exactly over/under a particle of the crossing yarn, at
  // the opposite height; mid-plane particles have no such partner.
  int crossings = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (std::abs(p.z[i]) < 1e-12) continue;
    int partners = 0;
    for (std::size_t j = 0; j < p.size(); ++j) {
      if (std::abs(p.x[i] - p.x[j]) < 1e-9 && std::abs(p.y[i] - p.y[j]) < 1e-9 && i != j) {
        ++partners;
        EXPECT_NEAR(p.z[j], -p.z[i], 1e-12);
        EXPECT_NE(p.yarn[i], p.yarn[j]);
      }
    }
    EXPECT_EQ(partners, 1) << "particle " << i;
    ++crossings;
  }
  EXPECT_EQ(crossings, static_cast<int>(2 * p.size() / 3));
  const int expected[6] = {1, 1, 0, -1, -1, 0};
  for (int n = 0; n < 12; ++n) EXPECT_EQ(weave_height(n), expected[n % 6]);
}

TEST_F(WeaveTest, BarLengthsAreFlatOrDiagonal) {
  for (std::size_t b = 0; b < bonds.bars(); ++b) {
    const double l = bonds.l0[b];
    const bool flat = std::abs(l - g.flat_bar_length) < 1e-12;
    const bool diag = std::abs(l - g.diagonal_bar_length) < 1e-12;
    EXPECT_TRUE(flat || diag) << l;
  }
}

TEST_F(WeaveTest, ClampedParticlesMatchTheFixtureArea) {
  std::size_t fixed = 0;
  for (std::size_t i = 0; i < p.size(); ++i) fixed += p.fixed[i];
  EXPECT_EQ(fixed, st.fixed);
  // The clamped fraction of particles equals the clamped fraction of the modelled area to within
  // one column of particles on each side.
  const double hx = 0.5 * (3 * st.fill_yarns - 1) * 2 * g.l1;
  const double frac_expected = 1.0 - fx.span / (2.0 * hx);
  const double frac = static_cast<double>(fixed) / p.size();
  EXPECT_NEAR(frac, frac_expected, 2.0 * g.l1 * 2 / (2.0 * hx) + 1e-9);
}

TEST(Fixture, ClampedCircle) {
  Fixture f;
  f.kind = "clamped_circle";
  f.diameter = 2.0;
  f.clamp = 0.2;
  EXPECT_FALSE(f.clamped(0.9, 0.0));
  EXPECT_TRUE(f.clamped(0.8, 0.8));
  // only the circle plus the clamp band is modelled: the clamped area is the band's annulus
  EXPECT_FALSE(f.modelled(1.1, 1.1));
  EXPECT_NEAR(f.clamped_area(), 3.14159265358979 * (1.2 * 1.2 - 1.0), 1e-6);
}

TEST(Projectile, FlatCylinderInertiaAndSurface) {
  ParticleState p;
  ProjectileSpec s;
  const RigidBody b = build_projectile(s, 0, 0, 0.0, 0.01, p);
  EXPECT_DOUBLE_EQ(b.mass, 1.1);
  const double r = 0.28, L = s.length;
  EXPECT_NEAR(b.inertia.z, 0.5 * 1.1 * r * r, 1e-12);
  EXPECT_NEAR(b.inertia.x, 1.1 * (3 * r * r + L * L) / 12, 1e-12);
  // Nose 0.01 above the surface; particles within the cylinder's envelope.
  double lowest = 1e9;
  for (std::size_t i = 0; i < p.size(); ++i) {
    lowest = std::min(lowest, p.z[i] - s.spacing);
    EXPECT_LE(std::hypot(p.x[i], p.y[i]) + s.spacing, r + 1e-12);
  }
  EXPECT_NEAR(lowest, 0.01, 1e-12);
  EXPECT_LT(p.size(), 8000u);
}
