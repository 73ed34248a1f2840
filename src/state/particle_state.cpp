#include "state/particle_state.hpp"

#include "core/units.hpp"

namespace weft {

Vec3 ParticleState::ellipsoid_inertia(double m, const Vec3& s) {
  return {m * (s.y * s.y + s.z * s.z) / 5.0, m * (s.x * s.x + s.z * s.z) / 5.0,
          m * (s.x * s.x + s.y * s.y) / 5.0};
}

void ParticleState::reserve(std::size_t n) {
  for_each_field([n](auto& v) { v.reserve(n); });
}

void ParticleState::permute(const std::vector<std::int32_t>& order) {
  for_each_field([&order](auto& v) {
    auto copy = v;
    for (std::size_t k = 0; k < order.size(); ++k) v[k] = copy[order[k]];
  });
}

std::size_t ParticleState::add(const ParticleInit& p) {
  const std::size_t i = x.size();
  x.push_back(p.position.x); y.push_back(p.position.y); z.push_back(p.position.z);
  x0.push_back(p.position.x); y0.push_back(p.position.y); z0.push_back(p.position.z);
  grip_x.push_back(p.position.x); grip_y.push_back(p.position.y);
  vx.push_back(p.velocity.x); vy.push_back(p.velocity.y); vz.push_back(p.velocity.z);
  fx.push_back(0); fy.push_back(0); fz.push_back(0);
  const Quat q = p.orientation.normalized();
  qw.push_back(q.w); qx.push_back(q.x); qy.push_back(q.y); qz.push_back(q.z);
  lx.push_back(0); ly.push_back(0); lz.push_back(0);
  tx.push_back(0); ty.push_back(0); tz.push_back(0);
  ax.push_back(p.semi_axes.x); ay.push_back(p.semi_axes.y); az.push_back(p.semi_axes.z);
  const Vec3 I = ellipsoid_inertia(p.mass, p.semi_axes);
  inv_ix.push_back(1.0 / I.x); inv_iy.push_back(1.0 / I.y); inv_iz.push_back(1.0 / I.z);
  mass.push_back(p.mass);
  inv_mass.push_back(p.fixed ? 0.0 : 1.0 / p.mass);
  const double v = 4.0 / 3.0 * units::pi * p.semi_axes.x * p.semi_axes.y * p.semi_axes.z;
  vol_free.push_back(v); vol_ref.push_back(v); vol.push_back(v); vol_prev.push_back(v); heat.push_back(0);
  internal_energy.push_back(0); pressure.push_back(0); temperature.push_back(0);
  stiffness.push_back(0); rot_stiffness.push_back(0);
  damage.push_back(0); failure_strain.push_back(0); strength.push_back(1); avg_strain.push_back(0); avg_strain_prev.push_back(0);
  failing.push_back(0);
  material.push_back(p.material); layer.push_back(p.layer); yarn.push_back(p.yarn); body.push_back(p.body);
  kind.push_back(static_cast<std::uint8_t>(p.kind)); fixed.push_back(p.fixed ? 1 : 0);
  return i;
}

std::size_t ParticleState::bytes() const {
  return size() * (46 * sizeof(double) + 4 * sizeof(std::int32_t) + 3);
}

}  // namespace weft
