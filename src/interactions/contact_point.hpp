#pragma once
// Where a touching pair's friction acts, and the slip there (eqs 5.38-5.40).
// The contact point lies in the plane of the lens circle of the overlap model, at lev_i from c_i
// and lev_j from c_j along the unit line of centres n (r_i, r_j the two directional radii).
// Computed from j's side, n flips sign and the levers swap, so the contact point is the same.
#include "core/vec3.hpp"

namespace weft {

struct ContactPoint {
  Vec3 n, rci, rcj;  // unit i -> j; levers from c_i and from c_j to the contact point
  double lev_i = 0, lev_j = 0;
};

// From the levers along n.
inline ContactPoint contact_point_at(const Vec3& n, double lev_i, double lev_j) {
  ContactPoint c;
  c.n = n;
  c.lev_i = lev_i;
  c.lev_j = lev_j;
  c.rci = n * lev_i;
  c.rcj = n * (-lev_j);
  return c;
}
// From the separation d = c_j - c_i, its length and the directional radii.
inline ContactPoint contact_point(const Vec3& d, double dist, double ri, double rj) {
  const double d2 = dist * dist;
  const double lev_i = (d2 + ri * ri - rj * rj) / (2.0 * dist);
  const double lev_j = (d2 + rj * rj - ri * ri) / (2.0 * dist);
  return contact_point_at(d / dist, lev_i, lev_j);
}
// Slip of i relative to j at the contact point, for the given velocities and world angular
// velocities: the relative velocity of the two material points there, less its normal part.
inline Vec3 contact_slip(const ContactPoint& c, const Vec3& vi, const Vec3& wi, const Vec3& vj, const Vec3& wj) {
  const Vec3 vrel = (vi + cross(wi, c.rci)) - (vj + cross(wj, c.rcj));
  return vrel - c.n * dot(vrel, c.n);
}

}  // namespace weft
