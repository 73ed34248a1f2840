// Projectiles of the reference experiments: masses and inertias against the true solids,
// the chisel nose of the .22 calibre FSP, launch attitude and spin, and their scenario checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/units.hpp"
#include "geometry/projectile.hpp"
#include "geometry/projectile_presets.hpp"
#include "geometry/projectile_solid.hpp"
#include "io/scenario.hpp"
#include "materials/material.hpp"

using namespace weft;

namespace {
constexpr double pi = 3.14159265358979323846;

Scenario scenario(const std::string& text, const std::vector<std::string>& sets = {}) {
  return scenario_from_string(text, "p.toml", sets);
}
std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    scenario_from_string(text, "p.toml", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
RigidBody body_of(const Scenario& s, ParticleState& p) {
  return build_projectile(projectile_spec_of(s), 1, 0, 0.0, 0.01, p);
}
double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

// Independent integration of the chisel solid for the test: a fine (x, y) grid over the
// cross-section, each column integrated exactly in z from the nose surface to the back face.
struct Reference {
  double volume = 0, cz = 0, Ixx = 0, Iyy = 0, Izz = 0, Ixz = 0;  // per unit density, about the centroid
};
Reference integrate_columns(double R, double L, double theta, double flat, int n) {
  double V = 0, Sz = 0, Sxx = 0, Syy = 0, Szz = 0, Sxz = 0;
  const double h = 2.0 * R / n;
  for (int i = 0; i < n; ++i) {
    const double x = -R + (i + 0.5) * h;
    const double zb = std::max(0.0, (std::abs(x) - 0.5 * flat) * std::tan(theta));
    for (int j = 0; j < n; ++j) {
      const double y = -R + (j + 0.5) * h;
      if (x * x + y * y > R * R) continue;
      const double dA = h * h, len = L - zb;
      V += dA * len;
      Sz += dA * 0.5 * (L * L - zb * zb);
      Szz += dA * (L * L * L - zb * zb * zb) / 3.0;
      Sxx += dA * x * x * len;
      Syy += dA * y * y * len;
      Sxz += dA * x * 0.5 * (L * L - zb * zb);
    }
  }
  Reference r;
  r.volume = V;
  r.cz = Sz / V;
  const double Mzz = Szz - V * r.cz * r.cz;
  r.Ixx = Syy + Mzz;
  r.Iyy = Sxx + Mzz;
  r.Izz = Sxx + Syy;
  r.Ixz = -Sxz;
  return r;
}

// Signed distance to the surface of the chisel solid, for points inside it (a convex
// intersection: the largest of the constraints' signed distances).
double chisel_sdf(const Vec3& p, double R, double L, double theta, double flat) {
  const double a = 0.5 * flat;
  double d = std::hypot(p.x, p.y) - R;
  d = std::max(d, -p.z);
  d = std::max(d, p.z - L);
  for (int side = -1; side <= 1; side += 2)  // bevel planes through (side a, 0, 0), outward normal
    d = std::max(d, side * p.x * std::sin(theta) - p.z * std::cos(theta) - a * std::sin(theta));
  return d;
}
}  // namespace

TEST(ProjectileSolid, FlatCylinderMatchesClosedForms) {
  ProjectileSolid s;
  s.radius = 0.635;
  s.length = 2.54;
  const SolidMassProperties m = mass_properties(s);
  const double V = pi * 0.635 * 0.635 * 2.54;
  EXPECT_NEAR(m.volume / V, 1.0, 1e-10);
  EXPECT_NEAR(m.centroid.z, 1.27, 1e-10);
  const Vec3 I = cylinder_inertia(V, 0.635, 2.54);
  EXPECT_NEAR(m.inertia[0][0] / I.x, 1.0, 1e-10);
  EXPECT_NEAR(m.inertia[1][1] / I.y, 1.0, 1e-10);
  EXPECT_NEAR(m.inertia[2][2] / I.z, 1.0, 1e-10);
  EXPECT_NEAR(m.inertia[0][2], 0.0, 1e-12 * m.inertia[0][0]);
}

TEST(ProjectileSolid, PrincipalAxesOfARotatedTensor) {
  // R diag(1, 2, 5) R^T for an arbitrary rotation: the moments and axes come back.
  const Mat3 R = rotation_matrix(Quat::from_axis_angle({0.3, -0.5, 0.8}, 0.7));
  const double d[3] = {1.0, 2.0, 5.0};
  double T[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      T[i][j] = 0;
      for (int k = 0; k < 3; ++k) T[i][j] += R.m[i][k] * d[k] * R.m[j][k];
    }
  Vec3 m;
  Mat3 Q;
  principal_axes(T, m, Q);
  const double got[3] = {m.x, m.y, m.z};
  for (int k = 0; k < 3; ++k) {
    // each returned axis is an eigenvector: T q = lambda q
    const Vec3 q = Q.column(k);
    Vec3 Tq{T[0][0] * q.x + T[0][1] * q.y + T[0][2] * q.z, T[1][0] * q.x + T[1][1] * q.y + T[1][2] * q.z,
            T[2][0] * q.x + T[2][1] * q.y + T[2][2] * q.z};
    EXPECT_NEAR(norm(Tq - q * got[k]), 0.0, 1e-12);
  }
  std::vector<double> sorted(got, got + 3);
  std::sort(sorted.begin(), sorted.end());
  EXPECT_NEAR(sorted[0], 1.0, 1e-12);
  EXPECT_NEAR(sorted[1], 2.0, 1e-12);
  EXPECT_NEAR(sorted[2], 5.0, 1e-12);
  const Vec3 c0 = Q.column(0), c1 = Q.column(1), c2 = Q.column(2);
  EXPECT_NEAR(dot(cross(c0, c1), c2), 1.0, 1e-12);  // a proper rotation
}

TEST(Projectiles, AluminiumCylinderMassAndInertia) {
  const Scenario s = scenario("[projectile]\npreset = \"al_cylinder\"\n[target]\nfixture = \"strip_across_circle\"\n");
  ParticleState p;
  const RigidBody b = body_of(s, p);
  const double m = 8.69, R = 0.635, L = 2.54;  // seed 3.2.3
  EXPECT_DOUBLE_EQ(b.mass, m);
  // The real solid at 6061-T6's density weighs what was measured, to 0.5 %.
  EXPECT_LT(rel(aluminium_6061_t6().density * pi * R * R * L, m), 0.005);
  EXPECT_LT(rel(b.inertia.x, m * (3 * R * R + L * L) / 12), 0.005);
  EXPECT_LT(rel(b.inertia.y, m * (3 * R * R + L * L) / 12), 0.005);
  EXPECT_LT(rel(b.inertia.z, 0.5 * m * R * R), 0.005);
  // flat end first: the body axis is along the flight
  EXPECT_NEAR(rotate(b.orientation, Vec3{0, 0, 1}).z, 1.0, 1e-12);
}

TEST(Projectiles, SteelDiskMassInertiaAndEdgeFirst) {
  const Scenario s = scenario("[projectile]\npreset = \"steel_disk\"\n[target]\nfixture = \"clamped_circle\"\ndiameter_cm = 20.32\n",
                              {"fabric.multilayer_as_one=3"});
  ParticleState p;
  const RigidBody b = body_of(s, p);
  const double m = 56.68, R = 0.5 * 3.81, t = 0.635;  // seed 3.2.3
  EXPECT_DOUBLE_EQ(b.mass, m);
  EXPECT_LT(rel(steel_4340().density * pi * R * R * t, m), 0.005);
  EXPECT_LT(rel(b.inertia.x, m * (3 * R * R + t * t) / 12), 0.005);
  EXPECT_LT(rel(b.inertia.y, m * (3 * R * R + t * t) / 12), 0.005);
  EXPECT_LT(rel(b.inertia.z, 0.5 * m * R * R), 0.005);
  // Edge first: the disk's axis lies in the fabric plane and its rim leads.
  const Vec3 axis = rotate(b.orientation, Vec3{0, 0, 1});
  EXPECT_NEAR(std::abs(axis.y), 1.0, 1e-12);
  double zmin = 1e9, zmax = -1e9;
  for (std::size_t i = 0; i < p.size(); ++i) {
    zmin = std::min(zmin, p.z[i] - p.ax[i]);
    zmax = std::max(zmax, p.z[i] + p.ax[i]);
  }
  EXPECT_NEAR(zmax - zmin, 3.81, 0.02);  // the silhouette stands a diameter tall
  EXPECT_NEAR(zmin, 0.01, 1e-12);        // lowest point at the standoff
  const ProjectileFootprint f = projectile_footprint(projectile_spec_of(s));
  EXPECT_NEAR(2 * f.half_x, 3.81, 1e-3);
  EXPECT_NEAR(2 * f.half_y, 0.635, 1e-3);
}

TEST(Projectiles, FspMassAndInertiaOfTheChiselSolid) {
  const Scenario s = scenario("");  // fsp_22 is the default
  EXPECT_EQ(s.projectile.shape, "chisel_cylinder");
  const ProjectileSpec ps = projectile_spec_of(s);
  const ProjectileSolid sol = ps.solid();
  const double R = 0.28, theta = 35.0 * pi / 180.0, flat = 0.012 * 2.54;
  // 17 grains = 1.1 g: the modelled solid at 4340's density weighs it.
  const double rho = steel_4340().density;
  EXPECT_LT(rel(rho * sol.volume(), 1.1), 1e-6);
  // and its length is the drawing's 0.254 in to within its tolerance
  EXPECT_NEAR(s.projectile.length_cm / 2.54, 0.254, 0.005);
  ParticleState p;
  const RigidBody b = body_of(s, p);
  EXPECT_DOUBLE_EQ(b.mass, 1.1);
  const Reference ref = integrate_columns(R, sol.length, theta, flat, 3000);
  const double scale = 1.1 / ref.volume;  // reference inertia at the same mass
  EXPECT_LT(rel(ref.volume * rho, 1.1), 0.005);
  EXPECT_LT(rel(b.inertia.x, scale * ref.Ixx), 0.005) << b.inertia.x << " vs " << scale * ref.Ixx;
  EXPECT_LT(rel(b.inertia.y, scale * ref.Iyy), 0.005) << b.inertia.y << " vs " << scale * ref.Iyy;
  EXPECT_LT(rel(b.inertia.z, scale * ref.Izz), 0.005) << b.inertia.z << " vs " << scale * ref.Izz;
  EXPECT_NEAR(ref.Ixz, 0.0, 1e-9);  // the two mirror planes make the cylinder frame principal
  // The chisel makes the body non-axisymmetric: across the chisel edge (x) differs from along it.
  EXPECT_GT(b.inertia.x, b.inertia.y * 1.01);
  // The centroid sits behind the mid-length (the nose lost material): the body frame's origin.
  const SolidMassProperties mp = mass_properties(sol);
  EXPECT_GT(mp.centroid.z, 0.5 * sol.length);
  EXPECT_NEAR(mp.centroid.z, ref.cz, 1e-5);
}

TEST(Projectiles, ChiselSurfaceParticlesLieOnTheModelledSurface) {
  const Scenario s = scenario("");
  const ProjectileSpec ps = projectile_spec_of(s);
  const ProjectileSolid sol = ps.solid();
  const double R = sol.radius, L = sol.length, th = sol.chisel_angle, f = sol.chisel_flat, r = ps.spacing;
  EXPECT_NEAR(th * 180.0 / pi, 35.0, 1e-12);
  EXPECT_NEAR(f, 0.012 * 2.54, 1e-12);
  const std::vector<Vec3> pts = projectile_surface_points(ps);
  ASSERT_GT(pts.size(), 1000u);
  // Every sphere touches the solid's surface from inside: its centre is exactly one radius deep.
  for (const Vec3& q : pts) ASSERT_NEAR(chisel_sdf(q, R, L, th, f), -r, 1e-9) << q.x << " " << q.y << " " << q.z;
  // The flat: the lowest centres (one radius above the tip) span the flat less the rounding of
  // its edges by the spheres, r tan(theta/2) on each side.
  double xflat = 0;
  int nflat = 0;
  for (const Vec3& q : pts)
    if (std::abs(q.z - r) < 1e-12) { xflat = std::max(xflat, std::abs(q.x)) ; ++nflat; }
  EXPECT_GT(nflat, 20);
  // (the nose-edge curve also has points at z = r on the flat's ends, within the flat)
  EXPECT_NEAR(2.0 * (xflat + r * std::tan(0.5 * th)), f, 1e-9);
  // The bevels: centres above the flat and inside the rim lie on planes at 35 degrees to the end
  // plane (least-squares slope of z against |x|).
  double sx = 0, sz = 0, sxx = 0, sxz = 0;
  int n = 0;
  for (const Vec3& q : pts) {
    if (q.z < r + 1e-9 || std::hypot(q.x, q.y) > R - 1.5 * r || q.z > sol.bevel_depth()) continue;
    const double x = std::abs(q.x);
    sx += x; sz += q.z; sxx += x * x; sxz += x * q.z;
    ++n;
  }
  ASSERT_GT(n, 200);
  const double slope = (n * sxz - sx * sz) / (n * sxx - sx * sx);
  EXPECT_NEAR(std::atan(slope) * 180.0 / pi, 35.0, 1e-6);
  // No holes in the nose: every point of the true nose surface inside the rim is within
  // 1.2 radii of a sphere centre (hexagonal spacing r gives at most sqrt(4/3) = 1.155 r).
  std::vector<Vec3> nose;
  for (const Vec3& q : pts)
    if (q.z < sol.bevel_depth() + 3 * r) nose.push_back(q);
  double worst = 0;
  const int g = 80;
  for (int i = 0; i < g; ++i)
    for (int j = 0; j < g; ++j) {
      const double x = -R + (i + 0.5) * 2 * R / g, y = -R + (j + 0.5) * 2 * R / g;
      if (std::hypot(x, y) > R - r) continue;
      const Vec3 surf{x, y, sol.nose_height(x)};
      double best = 1e9;
      for (const Vec3& q : nose) best = std::min(best, norm(q - surf));
      worst = std::max(worst, best);
    }
  EXPECT_LT(worst, 1.2 * r);
  // The body built from them: offsets are the points about the centroid (principal frame = the
  // cylinder frame here).
  ParticleState p;
  const RigidBody b = build_projectile(ps, 1, 0, 0.0, 0.0, p);
  const SolidMassProperties mp = mass_properties(sol);
  ASSERT_EQ(b.offsets.size(), pts.size());
  for (std::size_t k = 0; k < pts.size(); k += 97) EXPECT_NEAR(norm(b.offsets[k] - (pts[k] - mp.centroid)), 0.0, 1e-12);
}

TEST(Projectiles, FlatNoseAndEdgeSurfacesAreOneRadiusDeep) {
  for (const char* preset : {"al_cylinder", "steel_disk"}) {
    const Scenario s = scenario(std::string("[projectile]\npreset = \"") + preset +
                                "\"\n[target]\nfixture = \"clamped_circle\"\ndiameter_cm = 20.32\n",
                                {"fabric.multilayer_as_one=3"});
    const ProjectileSpec ps = projectile_spec_of(s);
    const ProjectileSolid sol = ps.solid();
    const std::vector<Vec3> pts = projectile_surface_points(ps);
    ASSERT_GT(pts.size(), 1000u);
    for (const Vec3& q : pts)
      ASSERT_NEAR(std::max({std::hypot(q.x, q.y) - sol.radius, -q.z, q.z - sol.length}), -ps.spacing, 1e-9) << preset;
  }
}

TEST(Projectiles, SpinYawObliquityAndRoll) {
  // Spin: one turn per 16 in of travel, 2 pi v / (16 x 2.54 cm), about the body axis.
  const Scenario s = scenario("[projectile]\nspin = true\nvelocity_m_s = 300\n");
  EXPECT_NEAR(s.projectile.spin_turns_per_cm, 1.0 / (16 * 2.54), 1e-15);
  ParticleState p;
  const RigidBody b = body_of(s, p);
  const double omega = 2 * pi * 0.03 / (16 * 2.54);  // rad/us
  const Vec3 w = b.angular_velocity_world();
  EXPECT_NEAR(norm(w), omega, 1e-12);
  EXPECT_NEAR(w.z, -omega, 1e-12);                     // right-handed about the flight direction
  EXPECT_NEAR(b.angular_momentum.z, -b.inertia.z * omega, 1e-15);
  EXPECT_NEAR(norm(w) * 1e6, 4638, 1);                 // rad/s at 300 m/s
  // The particles carry the rigid velocity field.
  for (std::size_t i = 0; i < p.size(); i += 101) {
    const Vec3 v{p.vx[i], p.vy[i], p.vz[i]};
    EXPECT_NEAR(norm(v - (b.velocity + cross(w, p.position(i) - b.position))), 0.0, 1e-14);
  }
  // Without spin nothing turns.
  ParticleState p2;
  EXPECT_EQ(norm(body_of(scenario(""), p2).angular_velocity_world()), 0.0);
  // Yaw: the axis tilts from the velocity by the yaw; obliquity tilts the velocity from the normal.
  const Scenario y = scenario("[projectile]\nyaw_deg = 10\nobliquity_deg = 30\n");
  ParticleState p3;
  const RigidBody by = body_of(y, p3);
  const Vec3 axis = rotate(by.orientation, Vec3{0, 0, -1});  // nose direction
  const Vec3 vhat = by.velocity / norm(by.velocity);
  EXPECT_NEAR(std::acos(dot(axis, vhat)) * 180 / pi, 10.0, 1e-9);
  EXPECT_NEAR(std::acos(-vhat.z) * 180 / pi, 30.0, 1e-9);
  // Roll turns the chisel edge (body y) about the axis.
  ParticleState p4;
  const RigidBody br = body_of(scenario("[projectile]\nroll_deg = 90\n"), p4);
  EXPECT_NEAR(std::abs(rotate(br.orientation, Vec3{0, 1, 0}).x), 1.0, 1e-12);
}

TEST(Projectiles, ScenarioChecks) {
  std::string e = error_of("[projectile]\npreset = \"steel_disk\"\n[target]\nfixture = \"clamped_circle\"\ndiameter_cm = 3.5\n");
  EXPECT_NE(e.find("larger than the aperture"), std::string::npos) << e;
  e = error_of("[projectile]\npreset = \"steel_disk\"\n[target]\nfixture = \"strip_across_circle\"\nwidth_cm = 0.5\n");
  EXPECT_NE(e.find("wider than the strip"), std::string::npos) << e;
  e = error_of("[target]\nwidth_cm = 0.5\n");
  EXPECT_NE(e.find("wider than the strip"), std::string::npos) << e;
  e = error_of("[projectile]\npreset = \"al_cylinder\"\n[target]\nspan_cm = 1.2\n");
  EXPECT_NE(e.find("free span"), std::string::npos) << e;
  // A yawed projectile's silhouette grows.
  e = error_of("[projectile]\npreset = \"al_cylinder\"\nyaw_deg = 60\n[target]\nfixture = \"clamped_circle\"\ndiameter_cm = 2.5\n");
  EXPECT_NE(e.find("larger than the aperture"), std::string::npos) << e;
  e = error_of("[projectile]\nspin = false\nspin_turns_per_cm = 0.1\n");
  EXPECT_NE(e.find("contradicts"), std::string::npos) << e;
  e = error_of("[projectile]\nspin = true\nspin_turns_per_cm = 0\n");
  EXPECT_NE(e.find("spin_turns_per_cm must be > 0"), std::string::npos) << e;
  e = error_of("[projectile]\nchisel_flat_cm = 0.6\n");
  EXPECT_NE(e.find("chisel_flat_cm"), std::string::npos) << e;
  e = error_of("[projectile]\nlength_cm = 0.1\n");
  EXPECT_NE(e.find("deeper than the projectile is long"), std::string::npos) << e;
  e = error_of("[projectile]\nchisel_angle_deg = 90\n");
  EXPECT_NE(e.find("projectile.chisel_angle_deg"), std::string::npos) << e;
  e = error_of("[projectile]\nsurface_spacing_cm = 0.3\n");
  EXPECT_NE(e.find("surface_spacing_cm"), std::string::npos) << e;
  e = error_of("[projectile]\nstrike = \"side\"\n");
  EXPECT_NE(e.find("projectile.strike"), std::string::npos) << e;
  e = error_of("[projectile]\nyaw_deg = 95\n");
  EXPECT_NE(e.find("projectile.yaw_deg"), std::string::npos) << e;
  // A twist alone switches spin on; the resolved scenario round-trips.
  const Scenario t = scenario("[projectile]\nspin_turns_per_cm = 0.05\n");
  EXPECT_TRUE(t.projectile.spin);
  const Scenario r = scenario_from_string(resolved_toml(t), "r.toml");
  EXPECT_EQ(resolved_toml(r), resolved_toml(t));
  EXPECT_DOUBLE_EQ(r.projectile.spin_turns_per_cm, 0.05);
  // Presets make the examples short.
  const Scenario d = scenario("[projectile]\npreset = \"steel_disk\"\n[target]\nfixture = \"clamped_circle\"\ndiameter_cm = 20.32\n");
  EXPECT_EQ(d.projectile.strike, "edge");
  EXPECT_DOUBLE_EQ(d.projectile.length_cm, 0.635);
  EXPECT_EQ(d.projectile.material, "steel_4340");
}
