#pragma once
// The sums Newton's third law makes zero over a particle system: the total force, and the total
// moment about the origin (each particle's force's moment plus its torque), with the scales a
// test's bounds need: the largest force, and the sum of the moments' magnitudes.
#include <algorithm>

#include "core/vec3.hpp"
#include "state/particle_state.hpp"

namespace weft::test {

struct MomentumBalance {
  Vec3 force{}, moment{};
  double largest_force = 0, moment_scale = 0;
  // The stored pair forces and torques are single precision (ForceScratch::PairRecord): the force
  // goes to both particles as +f and -f of one value, so the total force is exact, while the two
  // torques and the force's moment are rounded apart, so the total moment holds to 2^-24 of each
  // pair's moments. A torque left out, or given the wrong sign, is of the order of moment_scale.
  static constexpr double kForceBound = 1e-12, kMomentBound = 1e-6;
};

inline MomentumBalance momentum_balance(const ParticleState& p) {
  MomentumBalance b;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 f{p.fx[i], p.fy[i], p.fz[i]}, t{p.tx[i], p.ty[i], p.tz[i]};
    const Vec3 m = cross(p.position(i), f);
    b.force += f;
    b.moment += m + t;
    b.largest_force = std::max(b.largest_force, norm(f));
    b.moment_scale += norm(m) + norm(t);
  }
  return b;
}

}  // namespace weft::test
