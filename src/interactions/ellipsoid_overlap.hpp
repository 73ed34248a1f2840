#pragma once
// Overlap volume of two ellipsoidal particles (model.md "Contact and compression").
//
// Approximation (documented in docs/physics.md): each ellipsoid is replaced, for this pair, by a
// sphere whose radius is the ellipsoid's directional radius along the line of centres,
//   r(n) = (n^T A n)^(-1/2),  A = R diag(1/a^2, 1/b^2, 1/c^2) R^T,
// and the overlap is the exact lens volume of those two spheres. The overlap is a smooth function
// of the separation vector and both orientations, so its gradients (below) give forces and
// torques that are exactly minus the gradient of the compression energy.
#include <algorithm>
#include <cmath>

#include "core/units.hpp"
#include "core/vec3.hpp"

namespace weft {

struct DirectionalRadius {
  double r = 0;
  Vec3 grad_d;      // dr/dd, d = c_j - c_i the separation vector
  Vec3 grad_theta;  // dr/dtheta for a world-frame rotation of this ellipsoid
};

namespace detail {
// From an = A n and s = n^T A n: ds/dd = 2 (A n - s n)/dist, ds/dtheta = 2 (A n) x n,
// dr/ds = -r^3 / 2 (r = s^(-1/2), passed in).
inline DirectionalRadius directional_radius_from(const Vec3& an, double s, double r, const Vec3& n, double dist) {
  DirectionalRadius out;
  out.r = r;
  const double r3 = out.r * out.r * out.r;
  out.grad_d = (an - n * s) * (-r3 / dist);
  out.grad_theta = cross(an, n) * (-r3);
  return out;
}
}  // namespace detail

// R: body->world rotation, inv_sq: (1/a^2, 1/b^2, 1/c^2), n: unit line of centres, dist = |d|.
inline DirectionalRadius directional_radius(const Mat3& R, const Vec3& inv_sq, const Vec3& n, double dist) {
  const Vec3 nb = R.transpose_times(n);
  const Vec3 anb{inv_sq.x * nb.x, inv_sq.y * nb.y, inv_sq.z * nb.z};
  const double sq = dot(nb, anb);
  return detail::directional_radius_from(R * anb, sq, 1.0 / std::sqrt(sq), n, dist);
}
// The same from the orientation quaternion q (body->world) directly: n into the body frame and
// A n back by two rotations, so no shape matrix has to be formed or stored.
// In two halves, so a pair whose radii do not reach can be dropped after the first: the radius
// needs only n in the body frame (one rotation), its gradients A n back in the world (another).
struct BodyDirection {
  Vec3 anb;      // A n in the body frame
  double s = 0;  // n^T A n
  double r = 0;  // the directional radius s^(-1/2)
};
inline BodyDirection body_direction(const Quat& q, const Vec3& inv_sq, const Vec3& n) {
  BodyDirection b;
  const Vec3 nb = rotate(q.conj(), n);
  b.anb = {inv_sq.x * nb.x, inv_sq.y * nb.y, inv_sq.z * nb.z};
  b.s = dot(nb, b.anb);
  b.r = 1.0 / std::sqrt(b.s);
  return b;
}
inline DirectionalRadius directional_radius(const Quat& q, const BodyDirection& b, const Vec3& n, double dist) {
  return detail::directional_radius_from(rotate(q, b.anb), b.s, b.r, n, dist);
}
inline DirectionalRadius directional_radius(const Quat& q, const Vec3& inv_sq, const Vec3& n, double dist) {
  return directional_radius(q, body_direction(q, inv_sq, n), n, dist);
}

// A sphere's directional radius is its radius, with zero gradients.
inline DirectionalRadius sphere_radius(double r) { return {r, {}, {}}; }

struct LensOverlap {
  double volume = 0;
  double d_dist = 0;  // dV/d(dist)  (minus the contact area)
  double d_r1 = 0;    // dV/dr1
  double d_r2 = 0;    // dV/dr2
};

// Lens volume of two spheres of radii r1, r2 whose centres are dist > 0 apart:
//   V = pi (r1 + r2 - d)^2 (d^2 + 2 d (r1 + r2) - 3 (r1 - r2)^2) / (12 d)
// Without branches (each case is computed and selected), so a loop over pairs vectorises.
inline LensOverlap sphere_lens(double dist, double r1, double r2) {
  const double R = r1 + r2;
  const double delta = r1 - r2;
  const double g = R - dist;
  const double p = dist * dist + 2.0 * dist * R - 3.0 * delta * delta;
  const double inv_dist = 1.0 / dist;
  const double c = units::pi / 12.0 * inv_dist;
  const double gp2 = 2.0 * g * p, g2 = g * g;
  const double volume = c * g2 * p;
  // d/d(dist): g' = -1, p' = 2 d + 2 R, c' = -c/d
  const double d_dist = c * (g2 * (2.0 * dist + 2.0 * R) - gp2) - volume * inv_dist;
  // d/dr1: g' = 1, p' = 2 d - 6 delta; d/dr2: g' = 1, p' = 2 d + 6 delta
  const double d_r1 = c * (gp2 + g2 * (2.0 * dist - 6.0 * delta));
  const double d_r2 = c * (gp2 + g2 * (2.0 * dist + 6.0 * delta));
  // One sphere inside the other: the smaller one's volume.
  const bool inside = dist <= std::abs(delta);
  const bool first_smaller = r1 < r2;
  const double rs = first_smaller ? r1 : r2;
  const double area_s = 4.0 * units::pi * rs * rs;
  const bool apart = dist >= R;
  LensOverlap o;
  o.volume = apart ? 0.0 : (inside ? area_s * rs / 3.0 : volume);
  o.d_dist = apart || inside ? 0.0 : d_dist;
  o.d_r1 = apart ? 0.0 : (inside ? (first_smaller ? area_s : 0.0) : d_r1);
  o.d_r2 = apart ? 0.0 : (inside ? (first_smaller ? 0.0 : area_s) : d_r2);
  return o;
}

// Everything one pair contributes: the overlap O and its gradients with respect to the
// position of j (minus that of i), and the orientations of i and j.
struct PairOverlap {
  double volume = 0;
  double area = 0;    // -dO/d(dist), the contact area
  double r_eff = 0;   // r1 r2 / (r1 + r2), for the geometric contact stiffness
  Vec3 n;             // unit line of centres i -> j
  Vec3 grad_xj;       // dO/dc_j (= -dO/dc_i)
  Vec3 grad_theta_i;  // dO/dtheta_i
  Vec3 grad_theta_j;  // dO/dtheta_j
};

// (Without branches: apart, the lens derivatives are zero and so is everything but n and r_eff.)
inline PairOverlap pair_overlap(const Vec3& d, double dist, const DirectionalRadius& ri_dir,
                                const DirectionalRadius& rj_dir) {
  PairOverlap po;
  const LensOverlap lens = sphere_lens(dist, ri_dir.r, rj_dir.r);
  po.volume = lens.volume;
  po.n = d / dist;
  po.area = -lens.d_dist;
  po.r_eff = ri_dir.r * rj_dir.r / (ri_dir.r + rj_dir.r);
  po.grad_xj = po.n * lens.d_dist + ri_dir.grad_d * lens.d_r1 + rj_dir.grad_d * lens.d_r2;
  po.grad_theta_i = ri_dir.grad_theta * lens.d_r1;
  po.grad_theta_j = rj_dir.grad_theta * lens.d_r2;
  return po;
}

}  // namespace weft
