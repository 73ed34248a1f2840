// Forces and torques are minus the gradient of their energies (finite differences), and obey
// Newton's third law, on random configurations of ellipsoids with bars and contacts.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>

#include "interactions/ellipsoid_overlap.hpp"
#include "io/scenario.hpp"
#include "solver/simulation.hpp"
#include "support/momentum_balance.hpp"
#include "support/test_patch.hpp"

using namespace weft;

namespace {
Quat random_quat(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  return Quat{n(rng), n(rng), n(rng), n(rng)}.normalized();
}
Vec3 axis(int k) { return {k == 0 ? 1.0 : 0.0, k == 1 ? 1.0 : 0.0, k == 2 ? 1.0 : 0.0}; }
}  // namespace

TEST(SphereLens, VolumeMatchesClosedFormsAndDerivatives) {
  // Equal spheres: V = pi (4r + d)(2r - d)^2 / 12
  const double r = 0.01, d = 0.015;
  EXPECT_NEAR(sphere_lens(d, r, r).volume, 3.14159265358979 * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12, 1e-18);
  EXPECT_EQ(sphere_lens(0.021, r, r).volume, 0.0);
  // derivatives by finite differences, unequal radii
  const double r1 = 0.009, r2 = 0.006, dist = 0.011, h = 1e-8;
  const LensOverlap o = sphere_lens(dist, r1, r2);
  EXPECT_NEAR(o.d_dist, (sphere_lens(dist + h, r1, r2).volume - sphere_lens(dist - h, r1, r2).volume) / (2 * h), 1e-9);
  EXPECT_NEAR(o.d_r1, (sphere_lens(dist, r1 + h, r2).volume - sphere_lens(dist, r1 - h, r2).volume) / (2 * h), 1e-9);
  EXPECT_NEAR(o.d_r2, (sphere_lens(dist, r1, r2 + h).volume - sphere_lens(dist, r1, r2 - h).volume) / (2 * h), 1e-9);
  // contact area at small overlap ~ pi a^2 with a^2 ~ 2 r_eff delta
  const double delta = 1e-5;
  const LensOverlap s = sphere_lens(r1 + r2 - delta, r1, r2);
  EXPECT_NEAR(-s.d_dist, 3.14159265358979 * 2 * (r1 * r2 / (r1 + r2)) * delta, 1e-3 * -s.d_dist);
}

TEST(EllipsoidOverlap, GradientsMatchFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const Vec3 si{0.0095, 0.0095, 0.0071}, sj{0.011, 0.008, 0.006};
  for (int trial = 0; trial < 20; ++trial) {
    const Quat qi = random_quat(rng), qj = random_quat(rng);
    Vec3 d{u(rng), u(rng), u(rng)};
    d = d * (0.013 / norm(d));
    auto overlap = [&](const Vec3& dv, const Quat& a, const Quat& b) {
      const double dist = norm(dv);
      const Vec3 n = dv / dist;
      const Vec3 inv_i{1 / (si.x * si.x), 1 / (si.y * si.y), 1 / (si.z * si.z)};
      const Vec3 inv_j{1 / (sj.x * sj.x), 1 / (sj.y * sj.y), 1 / (sj.z * sj.z)};
      return pair_overlap(dv, dist, directional_radius(a, inv_i, n, dist), directional_radius(b, inv_j, n, dist));
    };
    const PairOverlap po = overlap(d, qi, qj);
    if (po.volume <= 0) continue;
    const double h = 1e-8, ha = 1e-6;
    for (int k = 0; k < 3; ++k) {
      const double fd = (overlap(d + axis(k) * h, qi, qj).volume - overlap(d - axis(k) * h, qi, qj).volume) / (2 * h);
      EXPECT_NEAR(po.grad_xj[k], fd, 1e-6 * std::abs(po.area) + 1e-12);
      const double fdi = (overlap(d, Quat::from_axis_angle(axis(k), ha) * qi, qj).volume -
                          overlap(d, Quat::from_axis_angle(axis(k), -ha) * qi, qj).volume) / (2 * ha);
      EXPECT_NEAR(po.grad_theta_i[k], fdi, 1e-6 * std::abs(po.area) * 0.01 + 1e-13);
      const double fdj = (overlap(d, qi, Quat::from_axis_angle(axis(k), ha) * qj).volume -
                          overlap(d, qi, Quat::from_axis_angle(axis(k), -ha) * qj).volume) / (2 * ha);
      EXPECT_NEAR(po.grad_theta_j[k], fdj, 1e-6 * std::abs(po.area) * 0.01 + 1e-13);
    }
  }
}

TEST(EllipsoidOverlap, DirectionalRadiusFromQuaternionMatchesMatrixFormAndSemiAxes) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const Vec3 semi{0.011, 0.008, 0.006};
  const Vec3 inv{1 / (semi.x * semi.x), 1 / (semi.y * semi.y), 1 / (semi.z * semi.z)};
  for (int trial = 0; trial < 50; ++trial) {
    const Quat q = random_quat(rng);
    Vec3 n{u(rng), u(rng), u(rng)};
    n = n / norm(n);
    const DirectionalRadius a = directional_radius(q, inv, n, 0.013);
    const DirectionalRadius b = directional_radius(rotation_matrix(q), inv, n, 0.013);
    EXPECT_NEAR(a.r, b.r, 1e-14);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(a.grad_d[k], b.grad_d[k], 1e-12 * norm(b.grad_d) + 1e-18);
      EXPECT_NEAR(a.grad_theta[k], b.grad_theta[k], 1e-12 * norm(b.grad_theta) + 1e-18);
    }
    // along a body axis (rotated into the world) the radius is that semi-axis
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(directional_radius(q, inv, rotate(q, axis(k)), 0.013).r, semi[k], 1e-15);
  }
}

// A cluster of ellipsoids with bars and contacts, compressed so pressures are non-zero. The
// equation of state has Gamma = 0 so pressure depends on density alone and the compression
// energy of particle i is e_i = int_{V_i}^{V_ref} P dV, integrated here by quadrature.
class ClusterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Material m = kevlar_km2();
    MieGruneisen mg = m.eos.law<MieGruneisen>();
    mg.gamma = 0;
    mg.K3 = 0.2;  // exercise the cubic term too
    m.eos = EquationOfState::of(mg);
    sim.materials = {m};
    sim.params.contact.damping_ratio = 0;
    sim.params.penalty.kappa = 0.3;
    sim.params.skin = 0.02;
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1, 1);
    const int n = 7;
    for (int i = 0; i < n; ++i) {
      ParticleInit pi;
      pi.position = {0.012 * i + 0.002 * u(rng), 0.006 * u(rng), 0.006 * u(rng)};
      pi.orientation = random_quat(rng);
      pi.semi_axes = {0.0095, 0.0085, 0.0071};
      pi.mass = 6.4e-6;
      sim.particles.add(pi);
    }
    sim.initialize();  // stress-free reference volumes in this configuration
    // bars that stay in tension after the compression below: reference lengths 20 % short
    for (int i = 0; i + 2 < n; i += 2) {
      const double l = norm(sim.particles.position(i + 2) - sim.particles.position(i));
      sim.bonds.add(i, i + 2, 0.8 * l, 4.4e-6, 0.64, 0.2574);
    }
    sim.initialize();
    // compress: pull everything 12 % towards the centroid
    for (std::size_t i = 0; i < sim.particles.size(); ++i) {
      sim.particles.x[i] = 0.036 + 0.88 * (sim.particles.x[i] - 0.036);
      sim.particles.y[i] *= 0.88;
    }
    sim.recompute();
  }
  double compression_energy(std::size_t i) const {
    const auto& eos = sim.materials[0].eos;
    const double Vr = sim.particles.vol_ref[i], V = sim.particles.vol[i];
    if (V >= Vr) return 0.0;
    const int N = 2000;  // Simpson on [V, Vr]
    double s = 0;
    for (int k = 0; k <= N; ++k) {
      const double v = V + (Vr - V) * k / N;
      const double w = (k == 0 || k == N) ? 1 : (k % 2 ? 4 : 2);
      s += w * eos.clipped_pressure(Vr / v - 1.0, 0.0);
    }
    return s * (Vr - V) / (3.0 * N);
  }
  double total_potential() {
    sim.recompute();
    const EnergyLedger e = sim.energy();
    double E = e.bar_strain + e.rotational_strain;
    for (std::size_t i = 0; i < sim.particles.size(); ++i) E += compression_energy(i);
    return E;
  }
  Simulation sim;
};

TEST_F(ClusterTest, ConfigurationHasContactsAndTension) {
  int compressed = 0;
  for (std::size_t i = 0; i < sim.particles.size(); ++i) compressed += sim.particles.pressure[i] > 0;
  EXPECT_GE(compressed, 4);
  EXPECT_GT(sim.energy().bar_strain, 0);
}

TEST_F(ClusterTest, ForcesAreMinusTheEnergyGradient) {
  auto& p = sim.particles;
  const std::size_t n = p.size();
  std::vector<Vec3> F(n), T(n);
  for (std::size_t i = 0; i < n; ++i) { F[i] = {p.fx[i], p.fy[i], p.fz[i]}; T[i] = {p.tx[i], p.ty[i], p.tz[i]}; }
  double fscale = 0;
  for (const auto& f : F) fscale = std::max(fscale, norm(f));
  ASSERT_GT(fscale, 0);
  const double h = 1e-8, ha = 1e-6;
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      double* c = k == 0 ? &p.x[i] : k == 1 ? &p.y[i] : &p.z[i];
      const double c0 = *c;
      *c = c0 + h; const double Ep = total_potential();
      *c = c0 - h; const double Em = total_potential();
      *c = c0;
      EXPECT_NEAR(F[i][k], -(Ep - Em) / (2 * h), 2e-4 * fscale) << "particle " << i << " axis " << k;
      const Quat q0 = p.orientation(i);
      auto set_q = [&](const Quat& q) { p.qw[i] = q.w; p.qx[i] = q.x; p.qy[i] = q.y; p.qz[i] = q.z; };
      set_q(Quat::from_axis_angle(axis(k), ha) * q0); const double Rp = total_potential();
      set_q(Quat::from_axis_angle(axis(k), -ha) * q0); const double Rm = total_potential();
      set_q(q0);
      EXPECT_NEAR(T[i][k], -(Rp - Rm) / (2 * ha), 2e-4 * fscale * 0.01) << "torque, particle " << i << " axis " << k;
    }
  }
}

TEST_F(ClusterTest, NewtonsThirdLawForcesAndMoments) {
  const test::MomentumBalance b = test::momentum_balance(sim.particles);
  EXPECT_LT(norm(b.force), b.kForceBound * b.largest_force);
  EXPECT_LT(norm(b.moment), b.kMomentBound * b.moment_scale);
}

TEST_F(ClusterTest, ViscosityDissipatesOnlyInCompression) {
  // Approaching particles: the viscous heat is positive; separating: zero.
  sim.params.contact.damping_ratio = 0.5;
  auto& p = sim.particles;
  for (std::size_t i = 0; i < p.size(); ++i) { p.vx[i] = -0.01 * (p.x[i] - 0.036); p.vy[i] = 0; p.vz[i] = 0; }
  sim.recompute();
  double heat = 0;
  for (std::size_t i = 0; i < p.size(); ++i) heat += sim.scratch.heat_viscous[i];
  EXPECT_GT(heat, 0);
  for (std::size_t i = 0; i < p.size(); ++i) p.vx[i] = -p.vx[i];
  sim.recompute();
  heat = 0;
  for (std::size_t i = 0; i < p.size(); ++i) heat += sim.scratch.heat_viscous[i];
  EXPECT_EQ(heat, 0);
}

// The Verlet list against brute force on a random cloud: particles at rest, a few fast ones and a
// few moving every which way (wide margins against the others, none between two that move
// together), fixed particles, a rigid body and bars. Every pair whose mid-horizon positions are
// closer than the two search radii plus their relative travel over half the horizon is listed,
// nothing much farther is, the excluded pairs are not, the rows are sorted and symmetric, and
// each slot's mirror names the same pair from the partner's row.
namespace {
// A sheet of the given extent: thin and wide (short columns, three taken whole as one run), or
// thick (long columns, a z window per column).
void check_neighbor_list(double width, double thickness) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  ParticleState p;
  const int n = 1500;
  for (int i = 0; i < n; ++i) {
    ParticleInit pi;
    pi.position = {width * u(rng), 0.66 * width * u(rng), thickness * u(rng)};
    if (i % 3 == 1) pi.position = p.position(i - 1) + Vec3{0.012, 0, 0};  // bonded to i - 1 below
    // a hub bonded to six particles around it (more than the build holds in registers)
    if (i >= 602 && i <= 617 && i % 3 == 2) pi.position = p.position(599) + Vec3{0.002 * ((i - 599) / 3), 0.001, 0.0005};
    if (i >= n - 40) pi.position = {0.3 + 0.1 * u(rng), 0.2 + 0.1 * u(rng), 0.5 * thickness - 0.02 + 0.04 * u(rng)};  // the body, in the sheet
    pi.velocity = i % 50 == 0 ? Vec3{0, 0, 0.4 + u(rng)} : Vec3{};  // fast fragments: wide margins
    if (i % 50 == 7) pi.velocity = {0.6 * u(rng) - 0.3, 0.6 * u(rng) - 0.3, 0.6 * u(rng) - 0.3};
    if (i >= n - 40) pi.velocity = {0.1, 0.0, 0.3};  // the body: one velocity
    pi.semi_axes = {0.01, 0.008, 0.006};
    pi.mass = 1e-5;
    pi.fixed = i % 97 == 0 || i % 97 == 1;
    pi.body = i >= n - 40 ? 0 : -1;
    p.add(pi);
  }
  BondTable bonds;
  for (int i = 0; i + 1 < n; i += 3) bonds.add(i, i + 1, 0.01, 1e-6, 1, 1);
  for (int i = 602; i <= 617; i += 3) bonds.add(599, i, 0.01, 1e-6, 1, 1);
  bonds.finalize(n);
  // particles at rest that a force is setting in motion: their skins grow with the acceleration
  for (int i = 25; i < n - 40; i += 50) p.fz[i] = (10.0 + 190.0 * u(rng)) * p.mass[i];
  std::vector<double> reach(n);
  for (int i = 0; i < n; ++i) reach[i] = std::max({p.ax[i], p.ay[i], p.az[i]});
  NeighborList nl;
  nl.skin = 0.004;
  nl.horizon = 0.02;  // us: the fastest-accelerating particles' half-skins reach their cap of 5 skin
  nl.wide_share = 25;  // up to 60 rows scanned apart: the fast fragments and the fastest-accelerating
  nl.build(p, bonds, reach);
  const double T = nl.horizon;
  auto half_skin = [&](int i) {
    const double accel = std::sqrt(p.fx[i] * p.fx[i] + p.fy[i] * p.fy[i] + p.fz[i] * p.fz[i]) * p.inv_mass[i];
    return std::max(0.5 * nl.skin, std::min(0.5 * accel * T * T, 5.0 * nl.skin));
  };
  auto mid = [&](int i) { return p.position(i) + p.velocity(i) * (0.5 * T); };  // where each would be at T / 2
  auto excluded = [&](int i, int j) {
    return (p.fixed[i] && p.fixed[j]) || (p.body[i] >= 0 && p.body[i] == p.body[j]) || bonds.bonded(i, j);
  };
  auto listed = [&](int i, int j) {
    const std::int32_t* r = nl.row(i);
    return std::binary_search(r, r + nl.count(i), j);
  };
  std::size_t expected_pairs = 0, excluded_near = 0;
  for (int i = 0; i < n; ++i) {
    const std::int32_t* r = nl.row(i);
    ASSERT_TRUE(std::is_sorted(r, r + nl.count(i)));
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const double d = norm(mid(i) - mid(j));
      const Vec3 dv = p.velocity(i) - p.velocity(j);
      const double cut = reach[i] + reach[j] + half_skin(i) + half_skin(j) + 0.5 * T * (std::abs(dv.x) + std::abs(dv.y) + std::abs(dv.z));
      if (excluded(i, j)) {
        excluded_near += d < cut;
        EXPECT_FALSE(listed(i, j)) << i << " " << j;
        continue;
      }
      if (d < cut - 1e-6) { EXPECT_TRUE(listed(i, j)) << i << " " << j; ++expected_pairs; }
      if (d > cut + 1e-4) { EXPECT_FALSE(listed(i, j)) << i << " " << j; }
    }
    for (int k = 0; k < nl.count(i); ++k) {
      const std::int32_t j = r[k];
      EXPECT_TRUE(listed(j, i)) << "row " << j << " lacks " << i;
      const std::size_t s = nl.slot(i, k), m = nl.mirror(s);
      EXPECT_EQ(nl.mirror(m), s);
      EXPECT_EQ(m - nl.slot(j, 0) < static_cast<std::size_t>(nl.count(j)), true);
      EXPECT_EQ(nl.row(j)[m - nl.slot(j, 0)], i);
    }
    const std::int32_t a = nl.first_above(i);
    for (int k = 0; k < nl.count(i); ++k) EXPECT_EQ(r[k] > i, k >= a);
    // the flat list of upper pairs holds exactly the row's tail above i, in order
    ASSERT_EQ(nl.upper_begin(i + 1) - nl.upper_begin(i), static_cast<std::size_t>(nl.count(i) - a));
    for (int k = a; k < nl.count(i); ++k) {
      const std::size_t u = nl.upper_begin(i) + static_cast<std::size_t>(k - a);
      EXPECT_EQ(nl.upper_i()[u], i);
      EXPECT_EQ(nl.upper_j()[u], r[k]);
      EXPECT_EQ(nl.upper_slot()[u], nl.slot(i, k));
    }
  }
  EXPECT_EQ(nl.upper_pairs(), nl.pairs() / 2);
  EXPECT_GT(expected_pairs, 400u);   // the cloud is dense enough to test something
  EXPECT_GT(excluded_near, 50u);     // and the exclusions are exercised
  for (int i = 602; i <= 617; i += 3) EXPECT_FALSE(listed(599, i)) << "hub and its partner " << i;
  // The body's rows (one body, its particles last) are assembled from the rows below them: the
  // same list, slot for slot, as when every row is scanned.
  std::size_t body_entries = 0;
  for (int i = n - 40; i < n; ++i) body_entries += static_cast<std::size_t>(nl.count(i));
  EXPECT_GT(body_entries, 15u) << body_entries;  // the body is in the sheet: its rows are exercised
  auto expect_same_list = [&](const NeighborList& other) {
    ASSERT_EQ(other.slots(), nl.slots());
    ASSERT_EQ(other.upper_pairs(), nl.upper_pairs());
    EXPECT_EQ(other.longest_row(), nl.longest_row());
    for (int i = 0; i < n; ++i) {
      ASSERT_EQ(other.count(i), nl.count(i)) << "row " << i;
      EXPECT_EQ(other.first_above(i), nl.first_above(i));
      for (int k = 0; k < nl.count(i); ++k) {
        EXPECT_EQ(other.row(i)[k], nl.row(i)[k]) << "row " << i << " entry " << k;
        EXPECT_EQ(other.mirror(other.slot(i, k)), nl.mirror(nl.slot(i, k)));
      }
    }
  };
  NeighborList scanned;
  scanned.skin = nl.skin;
  scanned.horizon = nl.horizon;
  scanned.assemble_body_rows = false;
  scanned.build(p, bonds, reach);
  expect_same_list(scanned);
  // The fast fragments' rows are scanned apart in wider windows, with cells sized for the rest:
  // the same list, slot for slot, as with cells sized for the widest particle.
  EXPECT_GT(nl.wide_rows(), 10u) << nl.wide_rows();
  EXPECT_LE(nl.wide_rows(), static_cast<std::size_t>(n) / nl.wide_share);
  NeighborList uniform;
  uniform.skin = nl.skin;
  uniform.horizon = nl.horizon;
  uniform.scan_wide_apart = false;
  uniform.build(p, bonds, reach);
  EXPECT_EQ(uniform.wide_rows(), 0u);
  expect_same_list(uniform);
}
// n equal ellipsoids at random in the box [0, box), particle i with velocity_of(i) (drawn after
// its position, from the same generator).
template <class Velocity>
ParticleState random_cloud(std::mt19937& rng, int n, const Vec3& box, Velocity&& velocity_of) {
  std::uniform_real_distribution<double> u(0, 1);
  ParticleState p;
  for (int i = 0; i < n; ++i) {
    ParticleInit pi;
    pi.position = {box.x * u(rng), box.y * u(rng), box.z * u(rng)};
    pi.velocity = velocity_of(i);
    pi.semi_axes = {0.01, 0.008, 0.006};
    pi.mass = 1e-5;
    p.add(pi);
  }
  return p;
}
// n ellipsoids, each of its own shape and orientation, at random in the box [0, box), of mass
// 6.4e-6, into sim; particle i of material material_of(rng) (drawn last, from the same generator).
template <class MaterialOf>
void add_random_ellipsoids(Simulation& sim, std::mt19937& rng, int n, const Vec3& box, MaterialOf&& material_of) {
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < n; ++i) {
    ParticleInit pi;
    pi.position = {box.x * u(rng), box.y * u(rng), box.z * u(rng)};
    pi.orientation = random_quat(rng);
    pi.semi_axes = {0.008 + 0.006 * u(rng), 0.006 + 0.003 * u(rng), 0.004 + 0.002 * u(rng)};
    pi.mass = 6.4e-6;
    pi.material = material_of(rng);
    sim.particles.add(pi);
  }
}
}  // namespace

TEST(NeighborList, MatchesBruteForceAndIsSymmetricWithMirrorsInAThinSheet) { check_neighbor_list(1.2, 0.03); }
TEST(NeighborList, MatchesBruteForceAndIsSymmetricWithMirrorsInAThickStack) { check_neighbor_list(0.6, 0.6); }

// A state that went bad in this step's drift reaches the build before the step's check catches
// it: a particle whose velocity is not a number must not make the build fault (its conservative
// radius lands in no histogram bin, its cell in none of the grid). It lists nothing and nothing
// lists it; the rest of the list is built as without it, wide rows included.
TEST(NeighborList, ABuildOverANonFiniteParticleDoesNotFault) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 400;
  ParticleState p = random_cloud(rng, n, {0.4, 0.4, 0.03}, [&](int i) {
    return i % 40 == 0 ? Vec3{0.0, 0.0, 1.0 + u(rng)} : Vec3{};  // a few fast ones: wide rows
  });
  BondTable bonds;
  bonds.finalize(n);
  std::vector<double> reach(n, 0.01);
  auto build = [&](NeighborList& nl) {
    nl.skin = 0.004;
    nl.horizon = 0.02;
    nl.wide_share = 20;
    nl.build(p, bonds, reach);
  };
  NeighborList clean;
  build(clean);
  ASSERT_GT(clean.wide_rows(), 0u);
  const int bad = 17;
  const std::vector<int> near_bad(clean.row(bad), clean.row(bad) + clean.count(bad));
  p.vx[bad] = std::numeric_limits<double>::quiet_NaN();
  NeighborList nl;
  ASSERT_NO_THROW(build(nl));
  EXPECT_EQ(nl.count(bad), 0);
  EXPECT_EQ(nl.slots() + 2 * near_bad.size(), clean.slots());
  for (int i = 0; i < n; ++i) {
    if (i == bad) continue;
    std::vector<int> expected;
    for (int k = 0; k < clean.count(i); ++k)
      if (clean.row(i)[k] != bad) expected.push_back(clean.row(i)[k]);
    EXPECT_EQ(std::vector<int>(nl.row(i), nl.row(i) + nl.count(i)), expected) << "row " << i;
  }
}

// The list's promise over time: particles at rest, moving together, moving every which way, under
// constant accelerations and given sudden kicks (then, in a second half, at constant velocities
// only), moved step by step; whenever needs_rebuild says so the list is built again, and at every
// step every pair within contact reach (the sum of the two reaches) is listed. Both ends of a
// list's life occur: a particle straying from its predicted path, and the horizon (the only end
// in the second half, where every path is exact and pairs still close in on each other).
TEST(NeighborList, NoPairComesIntoReachUnlistedBetweenBuilds) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 500;
  ParticleState p = random_cloud(rng, n, {0.25, 0.25, 0.08}, [&](int i) {
    const int group = i % 3;
    if (group == 1) return Vec3{0.3, 0.0, 0.05};  // moving together
    if (group == 2) return Vec3{0.4 * u(rng) - 0.2, 0.4 * u(rng) - 0.2, 0.4 * u(rng) - 0.2};
    return Vec3{};
  });
  BondTable bonds;
  bonds.finalize(n);
  std::vector<double> reach(n);
  for (int i = 0; i < n; ++i) reach[i] = std::max({p.ax[i], p.ay[i], p.az[i]});
  std::vector<Vec3> accel(n);
  for (int i = 0; i < n; i += 4) accel[i] = {40.0 * u(rng) - 20.0, 40.0 * u(rng) - 20.0, 40.0 * u(rng) - 20.0};
  auto set_forces = [&] {
    for (int i = 0; i < n; ++i) { p.fx[i] = accel[i].x * p.mass[i]; p.fy[i] = accel[i].y * p.mass[i]; p.fz[i] = accel[i].z * p.mass[i]; }
  };
  set_forces();
  NeighborList nl;
  nl.skin = 0.004;
  nl.horizon = 0.03;  // us
  const double dt = 0.001;
  double t = 0, built = 0;
  nl.build(p, bonds, reach, t);
  int builds_at_horizon = 0, builds_early = 0, in_reach = 0;
  for (int step = 0; step < 400; ++step) {
    // the second half: no accelerations, no kicks, so only the horizon ends a list's life
    if (step == 200) {
      for (auto& a : accel) a = Vec3{};
      set_forces();
    }
    for (int i = 0; i < n; ++i) {  // constant acceleration over the step, and now and then a kick
      p.x[i] += dt * p.vx[i] + 0.5 * dt * dt * accel[i].x;
      p.y[i] += dt * p.vy[i] + 0.5 * dt * dt * accel[i].y;
      p.z[i] += dt * p.vz[i] + 0.5 * dt * dt * accel[i].z;
      p.vx[i] += dt * accel[i].x; p.vy[i] += dt * accel[i].y; p.vz[i] += dt * accel[i].z;
      if (step < 200 && u(rng) < 0.0001) { p.vx[i] += 0.2 * u(rng) - 0.1; p.vy[i] += 0.2 * u(rng) - 0.1; p.vz[i] += 0.2 * u(rng) - 0.1; }
    }
    t += dt;
    if (nl.needs_rebuild(p, t)) {
      (t - built >= nl.horizon - 1e-12 ? builds_at_horizon : builds_early) += 1;
      nl.build(p, bonds, reach, t);
      built = t;
    }
    for (int i = 0; i < n; ++i) {
      const std::int32_t* r = nl.row(i);
      for (int j = i + 1; j < n; ++j) {
        if (norm(p.position(i) - p.position(j)) >= reach[i] + reach[j]) continue;
        ++in_reach;
        ASSERT_TRUE(std::binary_search(r, r + nl.count(i), j)) << "step " << step << ": pair " << i << " " << j;
      }
    }
  }
  EXPECT_GT(in_reach, 20000);  // the cloud is dense enough to test something
  EXPECT_GT(builds_at_horizon, 3);
  EXPECT_GT(builds_early, 3);
  // Particles that move together need no margin for it: the same cloud, all moving at one
  // velocity, lists exactly the pairs of the cloud at rest.
  ParticleState rest = p, moving = p;
  for (int i = 0; i < n; ++i) {
    rest.vx[i] = rest.vy[i] = rest.vz[i] = 0;
    moving.vx[i] = 0.3; moving.vy[i] = -0.1; moving.vz[i] = 0.2;
    rest.fx[i] = rest.fy[i] = rest.fz[i] = moving.fx[i] = moving.fy[i] = moving.fz[i] = 0;
    // (the moving cloud's mid-horizon positions are the resting one's shifted: start it back by
    // half the horizon's travel, so both are tested at the same relative positions)
    moving.x[i] -= 0.5 * nl.horizon * 0.3; moving.y[i] += 0.5 * nl.horizon * 0.1; moving.z[i] -= 0.5 * nl.horizon * 0.2;
  }
  NeighborList a, b;
  a.skin = b.skin = nl.skin;
  a.horizon = b.horizon = nl.horizon;
  a.build(rest, bonds, reach, 0.0);
  b.build(moving, bonds, reach, 0.0);
  EXPECT_GT(a.pairs(), 400u);
  EXPECT_NEAR(static_cast<double>(b.pairs()), static_cast<double>(a.pairs()), 0.01 * static_cast<double>(a.pairs()));
}

// The constants the contact passes read by particle type (ForceScratch::ContactType): each
// particle's row holds its own values, and particles with the same values share one row.
TEST(ContactTypes, EachParticleReadsItsOwnConstantsAndEqualOnesShareARow) {
  // the small impact patch: fabric, some of it clamped, and a rigid projectile
  Simulation sim(scenario_from_string(test::test_patch_toml("types"), "types.toml"));
  const auto& p = sim.particles;
  const auto& s = sim.scratch;
  ASSERT_EQ(s.contact_type.size(), p.size());
  std::set<std::array<double, 9>> distinct;
  int fixed = 0, in_body = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const ForceScratch::ContactType& t = s.contact_types.at(s.contact_type[i]);
    const bool f = p.fixed[i] != 0, b = p.body[i] >= 0;
    fixed += f ? 1 : 0;
    in_body += b ? 1 : 0;
    EXPECT_EQ(t.inv_a2, 1.0 / (p.ax[i] * p.ax[i]));
    EXPECT_EQ(t.inv_b2, 1.0 / (p.ay[i] * p.ay[i]));
    EXPECT_EQ(t.inv_c2, 1.0 / (p.az[i] * p.az[i]));
    const double m = f ? 0.0 : b ? sim.bodies[static_cast<std::size_t>(p.body[i])].mass : p.mass[i];
    EXPECT_EQ(t.inertial_mass, m);
    EXPECT_EQ(t.inv_inertial_mass, m > 0 ? 1.0 / m : 0.0);
    EXPECT_EQ(t.iix, f || b ? 0.0 : p.inv_ix[i]);
    EXPECT_EQ(t.iiy, f || b ? 0.0 : p.inv_iy[i]);
    EXPECT_EQ(t.iiz, f || b ? 0.0 : p.inv_iz[i]);
    EXPECT_EQ(t.tau0, sim.materials.at(static_cast<std::size_t>(p.material[i])).friction_stress);
    distinct.insert(t.key());
  }
  ASSERT_GT(fixed, 0);
  ASSERT_GT(in_body, 0);
  EXPECT_EQ(s.contact_types.size(), distinct.size());  // no two rows alike
  EXPECT_GE(s.contact_types.size(), 3u);               // free fabric, clamped fabric, projectile at least
  EXPECT_LT(s.contact_types.size(), 16u);              // a few kinds, not a row per particle
}

// The overlap pass stages its pairs and computes them in a vectorised loop (forces.cpp,
// overlap_block): every pair that overlaps must get a record, and each record must hold what the
// one-pair functions give for that pair alone, in a cloud large enough for several blocks of
// rows and partial vectors.
TEST(ContactPass, VectorisedOverlapsMatchTheOnePairFunctions) {
  Simulation sim;
  sim.materials = {kevlar_km2()};
  sim.params.skin = 0.004;
  std::mt19937 rng(5);
  add_random_ellipsoids(sim, rng, 1500, {0.6, 0.6, 0.04}, [](std::mt19937&) { return 0; });
  sim.initialize();
  const auto& p = sim.particles;
  const auto& s = sim.scratch;
  const auto& nl = sim.neighbors;
  std::size_t overlapping = 0, matched = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (int k = nl.first_above(i); k < nl.count(i); ++k) {
      const std::int32_t j = nl.row(i)[k];
      const Vec3 d = p.position(j) - p.position(i);
      const double dist = norm(d);
      const Vec3 nrm = d / dist;
      auto inv_axes2 = [&](std::int32_t k) {
        return Vec3{1.0 / (p.ax[k] * p.ax[k]), 1.0 / (p.ay[k] * p.ay[k]), 1.0 / (p.az[k] * p.az[k])};
      };
      const PairOverlap po = pair_overlap(d, dist, directional_radius(p.orientation(i), inv_axes2(static_cast<std::int32_t>(i)), nrm, dist),
                                          directional_radius(p.orientation(j), inv_axes2(j), nrm, dist));
      if (!(po.volume > 0)) continue;
      ++overlapping;
      // its record, from i's packed row
      const ForceScratch::PairRecord* rec = nullptr;
      for (int m = 0; m < s.pair_count[i]; ++m)
        if (s.pair(nl, i, m).j == j) rec = &s.pair(nl, i, m);
      ASSERT_NE(rec, nullptr) << i << " " << j;
      const double g = norm(po.grad_xj), t = std::max(norm(po.grad_theta_i), norm(po.grad_theta_j));
      EXPECT_NEAR(rec->ov, po.volume, 1e-12 * po.volume);
      EXPECT_NEAR(rec->area, po.area, 1e-12 * po.area);
      // (the lens radius and the gradients are stored in single precision: to its rounding, one
      // unit in the last place of a float, 2^-23 of the value, at most)
      constexpr double kFloat = 1.0 / (1 << 23);
      EXPECT_NEAR(rec->reff, po.r_eff, kFloat * po.r_eff);
      EXPECT_LT(norm(Vec3{rec->gx, rec->gy, rec->gz} - po.grad_xj), 2 * kFloat * g);
      EXPECT_LT(norm(Vec3{rec->ttix, rec->ttiy, rec->ttiz} - po.grad_theta_i), 2 * kFloat * t + 1e-300);
      EXPECT_LT(norm(Vec3{rec->ttjx, rec->ttjy, rec->ttjz} - po.grad_theta_j), 2 * kFloat * t + 1e-300);
      ++matched;
    }
  }
  EXPECT_EQ(s.touching_pairs(), overlapping);  // no record for a pair that does not overlap
  EXPECT_EQ(matched, overlapping);
  EXPECT_GT(overlapping, 300u);  // dense enough: many blocks and vector tails
}

// compute_overlaps updates every particle's compression in a staged, vectorised loop
// (CompressionStage, EquationOfState::compression_steps): each particle that is due (its volume
// changed, or its energy changed since its last update) must get what compression_update gives it
// alone (to a few units in the last place for Mie-Grueneisen and the polynomial law, where the
// compiler may place its fused multiply-adds differently: the same bits on the development host;
// to rounding for the mixture, whose coefficients come in a batch), and the rest must be left as
// they were; with the three laws, particles in compression and in tension, energies not zero, and
// two materials mixed, whose particles must each take their own law's numbers.
// The pass on one thread and on two (other shares of the rows, other blocks, other stages) must
// agree to the bit: no particle's rounding may depend on where it falls.
TEST(ContactPass, StagedCompressionUpdatesMatchTheOneParticleUpdate) {
  Material mie = kevlar_km2();
  Material polynomial = kevlar_km2();
  polynomial.eos = EquationOfState::of(PolynomialEos::silica_table_5_1());
  const Material mixture = stf_kevlar();
  const int threads = omp_get_max_threads();
  for (const Material& material : {mie, polynomial, mixture}) {
    // the same state twice (the same draws), one for each thread count
    Simulation sims[2];
    ParticleState ref;
    ForceScratch ref_s;
    for (int t = 0; t < 2; ++t) {
      Simulation& sim = sims[t];
      sim.materials = {material, steel_4340()};
      sim.params.skin = 0.004;
      std::mt19937 rng(9);
      std::uniform_real_distribution<double> u(0, 1);
      add_random_ellipsoids(sim, rng, 1500, {0.5, 0.5, 0.04}, [&](std::mt19937& g) { return u(g) < 0.3 ? 1 : 0; });
      sim.initialize();
      auto& p = sim.particles;
      auto& s = sim.scratch;
      compute_overlaps(p, sim.neighbors, sim.params.contact, s, &sim.materials);  // (every one current)
      // a fifth of the particles moved a little (their volumes and their partners' change), some
      // reference volumes smaller (tension where the overlap is small), energies that are not
      // zero, and a fifth marked as not current (due although their volume stays)
      for (std::size_t i = 0; i < p.size(); ++i) {
        if (u(rng) < 0.2) p.x[i] += 0.002 * (u(rng) - 0.5);
        if (u(rng) < 0.3) p.vol_ref[i] *= 0.97;
        p.internal_energy[i] = 1e-9 * u(rng);
        if (u(rng) < 0.2) s.eos_current[i] = 0;
      }
      if (t == 0) {
        ref = p;
        ref_s.resize_particles(p.size());
        ref_s.eos_stiffness = s.eos_stiffness;
        ref_s.eos_current = s.eos_current;
      }
      omp_set_num_threads(t == 0 ? 1 : 2);
      compute_overlaps(p, sim.neighbors, sim.params.contact, s, &sim.materials);
      omp_set_num_threads(threads);
    }
    const ParticleState& p = sims[0].particles;
    const ForceScratch& s = sims[0].scratch;
    for (std::size_t i = 0; i < p.size(); ++i) {  // one thread and two
      ASSERT_EQ(p.pressure[i], sims[1].particles.pressure[i]) << i;
      ASSERT_EQ(p.internal_energy[i], sims[1].particles.internal_energy[i]) << i;
      ASSERT_EQ(s.eos_stiffness[i], sims[1].scratch.eos_stiffness[i]) << i;
    }
    // one by one, from the state before, with the volumes the pass found
    ref.vol = p.vol;
    int due = 0, tension = 0;
    // (the mixture's coefficients come from a batch of table look-ups, MixtureEos::affine_batch,
    // the same numbers to rounding; its pressure a + b u is a difference of terms up to 1e4 times
    // larger at these states, so its tolerance is relative to a pressure of 1e-3 Mbar as well)
    const bool mix = material.eos.as<MixtureEos>() != nullptr;
    const double rel = mix ? 1e-13 : 4e-16;
    const auto near = [&](double a, double b, double floor = 0.0) {
      return std::abs(a - b) <= rel * (std::abs(b) + (mix ? floor : 0.0));
    };
    for (std::size_t i = 0; i < ref.size(); ++i) {
      if (ref.vol[i] != ref.vol_prev[i] || !ref_s.eos_current[i]) {
        ++due;
        tension += ref.vol[i] > ref.vol_ref[i];
        compression_update(ref, i, sims[0].materials[ref.material[i]].eos, ref_s);
      } else {
        ASSERT_EQ(p.pressure[i], ref.pressure[i]) << i;  // (not due: as it was, to the bit)
        ASSERT_EQ(p.internal_energy[i], ref.internal_energy[i]) << i;
        ASSERT_EQ(s.eos_stiffness[i], ref_s.eos_stiffness[i]) << i;
      }
      ASSERT_TRUE(near(p.pressure[i], ref.pressure[i], 1e-3)) << i << ": " << p.pressure[i] << " " << ref.pressure[i];
      ASSERT_TRUE(near(p.internal_energy[i], ref.internal_energy[i])) << i << ": " << p.internal_energy[i] << " " << ref.internal_energy[i];
      ASSERT_TRUE(near(s.eos_stiffness[i], ref_s.eos_stiffness[i])) << i << ": " << s.eos_stiffness[i] << " " << ref_s.eos_stiffness[i];
      ASSERT_EQ(p.vol_prev[i], ref.vol_prev[i]) << i;
      ASSERT_EQ(s.eos_current[i], ref_s.eos_current[i]) << i;
    }
    EXPECT_GT(due, static_cast<int>(p.size()) / 4);  // (many stages, and tails of a stage that are not whole vectors)
    EXPECT_LT(due, static_cast<int>(p.size()));
    EXPECT_GT(tension, 20);
  }
}

namespace {
// One warp yarn of the test patch, pulled along its axis so that every bar along its two chains
// has the strain e (each particle placed the bar's stretched length from the one before it, at
// its own height), while the pair bars between the chains keep their length (both chains have the
// same heights: the side-by-side particles stay side by side). Returns the yarn's particles.
std::vector<std::size_t> pull_warp_yarn(Simulation& sim, double e) {
  auto& p = sim.particles;
  const int yarn = sim.weave.warp_yarns / 2;
  std::map<double, std::vector<std::size_t>> chains;  // by y: the yarn's two chains
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.kind[i] == static_cast<std::uint8_t>(ParticleKind::fabric) && p.yarn[i] == yarn) chains[p.y[i]].push_back(i);
  EXPECT_EQ(chains.size(), 2u);
  std::vector<std::size_t> all;
  for (auto& [y, chain] : chains) {
    std::sort(chain.begin(), chain.end(), [&](std::size_t a, std::size_t b) { return p.x[a] < p.x[b]; });
    std::vector<double> x(chain.size());
    x[0] = p.x[chain[0]];
    for (std::size_t k = 1; k < chain.size(); ++k) {
      const std::size_t a = chain[k - 1], b = chain[k];
      const double l0 = norm(p.position(b) - p.position(a)), dz = p.z[b] - p.z[a];
      x[k] = x[k - 1] + std::sqrt((1 + e) * (1 + e) * l0 * l0 - dz * dz);
    }
    for (std::size_t k = 0; k < chain.size(); ++k) p.x[chain[k]] = x[k];
    all.insert(all.end(), chain.begin(), chain.end());
  }
  return all;
}
}  // namespace

// The failure criterion (eqs 4.41-4.42) averages a particle's strain in tension over the bars
// along its chain. With pair bars on, a yarn pulled along its axis to 1.2 eps_f fails at every
// one of its particles, and one pulled to 0.9 eps_f nowhere; compressed, its average is 0, not
// negative. (With the pair bars, which carry no strain here, in the average, a particle with two
// chain bars and one pair bar would see 2/3 of the yarn's strain: 0.8 eps_f at 1.2 eps_f.)
TEST(FailureAverage, AYarnPulledAlongItsAxisFailsAboveTheFailureStrainOnly) {
  Scenario s = scenario_from_string(test::test_patch_toml("yarn_pull"), "yarn_pull.toml");
  ASSERT_TRUE(s.fabric.pair_bars);
  s.physics.rate_dependent_failure = false;  // the failure strain stays eps_f0
  s.physics.melt_failure = false;
  for (const double factor : {1.2, 0.9, -0.5}) {
    Simulation sim(s);
    const double eps_f = sim.params.failure.eps_f0;
    const std::vector<std::size_t> yarn = pull_warp_yarn(sim, factor * eps_f);
    ASSERT_GT(yarn.size(), 20u);
    int pair_bars = 0;
    for (std::size_t b = 0; b < sim.bonds.bars(); ++b) pair_bars += sim.bonds.along_chain[b] == 0;
    ASSERT_GT(pair_bars, 0);
    sim.recompute();
    auto& p = sim.particles;
    for (const std::size_t i : yarn) {
      ASSERT_NEAR(p.avg_strain[i], std::max(factor, 0.0) * eps_f, 1e-9) << "particle " << i << " at " << factor;
      ASSERT_GE(p.avg_strain[i], 0.0);
    }
    sim.step();  // the criterion, from the strains of the last force evaluation (eq 4.41)
    std::set<std::size_t> in_yarn(yarn.begin(), yarn.end());
    for (std::size_t i = 0; i < p.size(); ++i) {
      const bool expect_failing = factor > 1 && in_yarn.count(i) > 0;
      ASSERT_EQ(p.failing[i] != 0, expect_failing) << "particle " << i << " at " << factor << " eps_f";
    }
  }
}

// The average's terms directly: a chain particle with one bar stretched by e and one compressed
// by c averages e / 2 (the compressed bar counts 0), and a stretched pair bar does not enter.
TEST(FailureAverage, CountsChainBarsOnlyAndTheirStrainInTensionOnly) {
  Simulation sim;
  sim.materials = {kevlar_km2()};
  sim.params.skin = 0.02;
  const double L = 0.0217, e = 0.03, c = 0.02;
  const double x[3] = {0, L * (1 + e), L * (1 + e) + L * (1 - c)};
  for (int k = 0; k < 4; ++k) {
    ParticleInit pi;
    pi.position = k < 3 ? Vec3{x[k], 0, 0} : Vec3{x[1], 0.05, 0};  // 3: beside 1, far (no contact)
    pi.semi_axes = {0.0095, 0.0095, 0.0071};
    pi.mass = 6.4e-6;
    sim.particles.add(pi);
  }
  sim.bonds.add(0, 1, L, 4.4e-6, 0.64, 0.2574);
  sim.bonds.add(1, 2, L, 4.4e-6, 0.64, 0.2574);
  sim.bonds.add(1, 3, 0.025, 4.4e-6, 0.64, 0.2574, false);  // a pair bar, stretched by 100 %
  sim.initialize();
  const auto& p = sim.particles;
  EXPECT_EQ(sim.bonds.chain_bars[1], 2);
  EXPECT_EQ(sim.bonds.chain_bars[3], 0);
  EXPECT_NEAR(p.avg_strain[0], e, 1e-12);
  EXPECT_NEAR(p.avg_strain[1], 0.5 * e, 1e-12);
  EXPECT_EQ(p.avg_strain[2], 0.0);
  EXPECT_EQ(p.avg_strain[3], 0.0);  // only a pair bar: no chain strain
  EXPECT_LT(p.fy[3], 0.0);          // (yet the pair bar pulls it back)
}

// With strength scatter the criterion compares each particle's average strain with its own
// failure strain, w_i eps_f: a yarn pulled to 0.9 eps_f fails exactly at its particles whose
// factor is below 0.9, and at no other.
TEST(FailureAverage, WithStrengthScatterAYarnFailsWhereItsFactorIsBelowItsStrain) {
  Scenario s = scenario_from_string(test::test_patch_toml("yarn_pull"), "yarn_pull.toml");
  s.physics.rate_dependent_failure = false;
  s.physics.melt_failure = false;
  s.physics.strength_scatter = "weibull";
  s.physics.strength_weibull_modulus = 4;  // wide, so that some of one yarn's particles are weak
  Simulation sim(s);
  const double eps_f = sim.params.failure.eps_f0;
  const std::vector<std::size_t> yarn = pull_warp_yarn(sim, 0.9 * eps_f);
  sim.recompute();
  sim.step();
  auto& p = sim.particles;
  std::set<std::size_t> in_yarn(yarn.begin(), yarn.end());
  int weak = 0, strong = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const bool expect_failing = in_yarn.count(i) > 0 && p.strength[i] < 0.9 * (1 - 1e-9);
    if (in_yarn.count(i) && std::abs(p.strength[i] - 0.9) < 1e-6) continue;  // (on the edge)
    ASSERT_EQ(p.failing[i] != 0, expect_failing) << "particle " << i << ", factor " << p.strength[i];
    (expect_failing ? weak : strong) += in_yarn.count(i) > 0;
  }
  EXPECT_GT(weak, 0);
  EXPECT_GT(strong, 0);
}
