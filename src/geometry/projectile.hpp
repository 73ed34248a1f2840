#pragma once
// Rigid projectile built from surface particles. The body's mass properties come from the true
// solid (geometry/projectile_solid.hpp), its contact from spheres whose centres lie one radius
// inside that solid's surface.
#include <string>
#include <vector>

#include "geometry/projectile_solid.hpp"
#include "materials/material.hpp"
#include "state/particle_state.hpp"
#include "state/rigid_body.hpp"

namespace weft {

struct ProjectileSpec {
  std::string shape = "flat_cylinder";  // "flat_cylinder" | "chisel_cylinder"
  double mass = 1.1, diameter = 0.56, length = 0.5695;  // g, cm
  double chisel_angle_rad = 0;   // bevel face vs the end plane (chisel_cylinder)
  double chisel_flat = 0;        // cm, width of the flat at the tip (chisel_cylinder)
  // "end": the axis along the flight, nose end first; "edge": the axis in the fabric plane (along
  // world y), the rim first.
  std::string strike = "end";
  double spacing = 0.0095;  // surface sphere radius; striking surfaces are sampled at this spacing,
                            // the others (touching spheres) at twice it, cm
  double obliquity_rad = 0;  // velocity and body tilted about world y from the fabric normal
  double yaw_rad = 0;        // body axis tilted from the velocity, about the axis normal to both
                             // the velocity and world y
  double roll_rad = 0;       // body turned about its own axis first (the chisel edge's direction)
  double spin_turns_per_cm = 0;  // rifling: spin rate = 2 pi v x this, about the body axis
  double speed = 0.03;       // cm/us

  ProjectileSolid solid() const;
};

// Orientation of the geometric frame (projectile_solid.hpp) in the world at launch:
// R_y(obliquity) R_x(yaw) R_strike R_z(roll).
Quat launch_orientation(const ProjectileSpec& spec);

// Sphere centres covering the solid's surface, in its geometric frame: the nose (flat face, or the
// chisel's flat and bevels) and the edge where the nose meets the side at `front` spacing, the side
// wall at `side`, the back face at `back`. Chisel noses use the front spacing on the side wall up
// to the top of the bevels. Every centre lies exactly one radius inside the surface (on the
// surface of the solid eroded by the radius).
std::vector<Vec3> projectile_surface_points(const ProjectileSolid& solid, double radius, double front, double side,
                                            double back);
// The same with the spacings the spec's strike gives (striking surfaces at the radius, the others
// at twice it).
std::vector<Vec3> projectile_surface_points(const ProjectileSpec& spec);

// Extent of the projectile's silhouette on the fabric plane about its centre of mass (cm): the
// largest |x|, |y| and distance from the centre. For aperture checks.
struct ProjectileFootprint {
  double half_x = 0, half_y = 0, radius = 0;
};
ProjectileFootprint projectile_footprint(const ProjectileSpec& spec);

// Adds the projectile's particles (spheres of radius `spacing`) to `p` as body `body_index`, with
// its lowest point `standoff` above `surface_z` and its centre of mass over the origin. The body
// frame is the solid's principal frame; the spin, if any, sets its angular momentum.
RigidBody build_projectile(const ProjectileSpec& spec, int material_index, int body_index, double surface_z,
                           double standoff, ParticleState& p);

}  // namespace weft
