#pragma once
// Particle data, structure of arrays (one contiguous array per field) so the hot loops stream
// through memory and vectorise. Every loop of the solver goes through this type; a later MPI
// backend adds ghost particles after `owned()` and a GPU backend mirrors the same arrays.
#include <cstdint>
#include <vector>

#include "core/vec3.hpp"

namespace weft {

enum class ParticleKind : std::uint8_t { fabric = 0, projectile = 1 };

struct ParticleInit {
  Vec3 position;
  Vec3 velocity;
  Quat orientation;
  Vec3 semi_axes;       // body frame semi-axes, cm
  double mass = 0;      // g
  int material = 0;     // index into the material table
  ParticleKind kind = ParticleKind::fabric;
  bool fixed = false;   // clamped: never moves
  std::int32_t layer = -1;
  std::int32_t yarn = -1;
  std::int32_t body = -1;  // rigid body index, -1 = free particle
};

struct ParticleState {
  // kinematics
  std::vector<double> x, y, z, vx, vy, vz, fx, fy, fz;
  std::vector<double> x0, y0, z0;              // initial positions
  std::vector<double> grip_x, grip_y;          // in-plane anchor of a friction clamp's grip (ClampGrip)
  std::vector<double> qw, qx, qy, qz;          // orientation, unit quaternion (eq 4.21-4.24)
  std::vector<double> lx, ly, lz;              // angular momentum, body frame
  std::vector<double> tx, ty, tz;              // torque, world frame
  // shape and inertia
  std::vector<double> ax, ay, az;              // semi-axes, body frame
  std::vector<double> inv_ix, inv_iy, inv_iz;  // inverse principal moments
  std::vector<double> mass, inv_mass;
  // thermodynamics and compression
  std::vector<double> vol_free;    // ellipsoid volume 4/3 pi a b c
  std::vector<double> vol_ref;     // reference volume on the initial configuration
  std::vector<double> vol;         // current volume
  std::vector<double> internal_energy;  // U, energy units
  std::vector<double> pressure;    // clipped EOS pressure, Mbar
  std::vector<double> temperature; // K
  std::vector<double> heat;        // dissipated energy deposited in the particle (part of U)
  std::vector<double> vol_prev;    // volume at the previous step
  std::vector<double> stiffness;   // effective translational stiffness (time step)
  std::vector<double> rot_stiffness;
  // failure
  std::vector<double> damage;          // d in [0, 1]
  std::vector<double> failure_strain;  // eps_f (evolves by eq 4.55)
  std::vector<double> strength;        // factor on eps_f (strength scatter; 1 without)
  std::vector<double> avg_strain;      // eq 4.42
  std::vector<double> avg_strain_prev;
  std::vector<std::uint8_t> failing;   // Lambda of eq 4.43
  // identity
  std::vector<std::int32_t> material, layer, yarn, body;
  std::vector<std::uint8_t> kind, fixed;

  std::size_t size() const { return x.size(); }
  std::size_t owned() const { return x.size(); }

  std::size_t add(const ParticleInit& p);
  void reserve(std::size_t n);
  // Reorder every field: new particle k is old particle order[k].
  void permute(const std::vector<std::int32_t>& order);
  // Visit every per-particle array (f receives std::vector<T>& for each), e.g. for reserve,
  // permutation and checkpoints; a new field must be added here.
  template <class F>
  void for_each_field(F&& f) {
    for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &fx, &fy, &fz, &x0, &y0, &z0, &grip_x, &grip_y, &qw, &qx, &qy, &qz, &lx, &ly,
                    &lz, &tx, &ty, &tz, &ax, &ay, &az, &inv_ix, &inv_iy, &inv_iz, &mass, &inv_mass, &vol_free,
                    &vol_ref, &vol, &internal_energy, &pressure, &temperature, &heat, &vol_prev, &stiffness,
                    &rot_stiffness, &damage, &failure_strain, &strength, &avg_strain, &avg_strain_prev})
      f(*v);
    for (auto* v : {&material, &layer, &yarn, &body}) f(*v);
    for (auto* v : {&kind, &fixed, &failing}) f(*v);
  }

  Vec3 position(std::size_t i) const { return {x[i], y[i], z[i]}; }
  Vec3 velocity(std::size_t i) const { return {vx[i], vy[i], vz[i]}; }
  Quat orientation(std::size_t i) const { return {qw[i], qx[i], qy[i], qz[i]}; }
  Vec3 semi_axes(std::size_t i) const { return {ax[i], ay[i], az[i]}; }
  bool is_fixed(std::size_t i) const { return fixed[i] != 0; }
  bool in_body(std::size_t i) const { return body[i] >= 0; }
  // Principal moments of inertia of a solid ellipsoid, m (b^2 + c^2) / 5 etc.
  static Vec3 ellipsoid_inertia(double m, const Vec3& semi);
  std::size_t bytes() const;
};

}  // namespace weft
