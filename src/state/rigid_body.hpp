#pragma once
// A rigid body (the projectile): its surface particles take part in contact like any other
// particle, and move with the body.
#include <cstdint>
#include <vector>

#include "core/vec3.hpp"

namespace weft {

struct RigidBody {
  double mass = 0;
  Vec3 inertia;             // principal moments, body frame
  Vec3 position, velocity;  // centre of mass
  Quat orientation;         // body -> world
  Vec3 angular_momentum;    // body frame
  Vec3 force, torque;       // world frame, summed from its particles
  std::size_t first = 0, count = 0;   // its particles are [first, first + count)
  std::vector<Vec3> offsets;          // particle centres in the body frame

  Vec3 angular_velocity_world() const {
    const Vec3 wb{angular_momentum.x / inertia.x, angular_momentum.y / inertia.y, angular_momentum.z / inertia.z};
    return rotate(orientation, wb);
  }
  double kinetic_translational() const { return 0.5 * mass * dot(velocity, velocity); }
  double kinetic_rotational() const {
    const Vec3& L = angular_momentum;
    return 0.5 * (L.x * L.x / inertia.x + L.y * L.y / inertia.y + L.z * L.z / inertia.z);
  }
};

}  // namespace weft
