#include "geometry/weave.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace weft {

int weave_height(int n) {
  static constexpr int seq[6] = {1, 1, 0, -1, -1, 0};
  return seq[((n % 6) + 6) % 6];
}

WeaveStats generate_weave(const WovenGeometry& g, const Fixture& fixture, int layers, bool pair_bars,
                          const Material& yarn, int material_index, ParticleState& p, BondTable& bonds) {
  const double pitch = g.yarn_pitch;
  // Whole yarns within the bounding rectangle, or, along a direction the fixture trims (the
  // circle's), whole yarns covering it, trimmed to the modelled fabric below.
  auto yarns = [&](double half, bool cover) {
    const double n = 2.0 * half / pitch;
    return std::max(1, static_cast<int>(cover ? std::ceil(n - 1e-9) : std::floor(n)));
  };
  const int Ky = yarns(fixture.half_y(), fixture.trims_y());  // warp yarns
  const int Mx = yarns(fixture.half_x(), fixture.trims_x());  // fill yarns
  const int nwarp = 3 * Mx;  // particles per warp chain
  const int nfill = 3 * Ky;  // particles per fill chain
  const double step = 2.0 * g.l1;
  const double x_shift = -0.5 * step * (nwarp - 1);
  const double y_shift = -0.5 * step * (nfill - 1);
  const std::size_t per_layer_max = 2ull * Ky * nwarp + 2ull * Mx * nfill;
  if (per_layer_max * layers > 200'000'000ull) throw std::invalid_argument("target too large: over 2e8 particles");
  p.reserve(p.size() + per_layer_max * layers);

  WeaveStats st;
  st.warp_yarns = Ky;
  st.fill_yarns = Mx;
  st.lattice_hx = 0.5 * Mx * pitch;
  st.lattice_hy = 0.5 * Ky * pitch;
  const std::size_t first = p.size();
  const Quat warp_q{};                                                    // body x along world x
  const Quat fill_q = Quat::from_axis_angle({0, 0, 1}, 0.5 * 3.14159265358979323846);  // body x along y
  const Vec3 semi{g.h1, g.h3, g.h2};
  const double E = yarn.youngs_modulus, G = yarn.shear_modulus, V0 = g.solid_volume;

  // One chain; ids[n] = -1 where the fixture does not model the fabric.
  auto add_chain = [&](int layer, int yarn_id, bool warp, int k, int c, int count, double zoff) {
    std::vector<std::int32_t> ids(count, -1);
    for (int n = 0; n < count; ++n) {
      ParticleInit pi;
      double x, y, z;
      if (warp) {  // warp yarn k, chain c: along x, at y = 6 l1 k + 2 l1 c
        x = x_shift + step * n;
        y = y_shift + 6.0 * g.l1 * k + 2.0 * g.l3 * c;
        z = g.l2 * weave_height(n + 3 * k);
      } else {     // fill yarn k, chain c: along y, at x = 6 l1 k + 2 l1 c
        x = x_shift + 6.0 * g.l1 * k + 2.0 * g.l3 * c;
        y = y_shift + step * n;
        z = -g.l2 * weave_height(n + 3 * k);
      }
      if (!fixture.modelled(x, y)) continue;
      pi.position = {x, y, z + zoff};
      pi.orientation = warp ? warp_q : fill_q;
      pi.semi_axes = semi;
      pi.mass = g.particle_mass;
      pi.material = material_index;
      pi.kind = ParticleKind::fabric;
      pi.fixed = fixture.clamped(x, y) && !fixture.clamp_slips;
      pi.layer = layer;
      pi.yarn = yarn_id;
      const std::int32_t id = static_cast<std::int32_t>(p.add(pi));
      st.fixed += pi.fixed ? 1 : 0;
      if (n > 0 && ids[n - 1] >= 0) {
        const double l0 = norm(p.position(id) - p.position(ids[n - 1]));
        bonds.add(ids[n - 1], id, l0, V0, E, G);
      }
      ids[n] = id;
    }
    return ids;
  };
  auto pair = [&](const std::vector<std::int32_t>& a, const std::vector<std::int32_t>& b) {
    if (!pair_bars) return;
    for (std::size_t n = 0; n < a.size(); ++n)
      if (a[n] >= 0 && b[n] >= 0)  // (a pair bar: not along a chain, so not in eq 4.42's average)
        bonds.add(a[n], b[n], norm(p.position(b[n]) - p.position(a[n])), V0, E, G, false);
  };

  for (int layer = 0; layer < layers; ++layer) {
    const double zoff = -layer * g.layer_spacing;
    const int base = layer * (Ky + Mx);
    for (int k = 0; k < Ky; ++k) {
      auto a = add_chain(layer, base + k, true, k, 0, nwarp, zoff);
      auto b = add_chain(layer, base + k, true, k, 1, nwarp, zoff);
      pair(a, b);
    }
    for (int m = 0; m < Mx; ++m) {
      auto a = add_chain(layer, base + Ky + m, false, m, 0, nfill, zoff);
      auto b = add_chain(layer, base + Ky + m, false, m, 1, nfill, zoff);
      pair(a, b);
    }
    if (layer == 0) st.per_layer = p.size() - first;
  }
  st.particles = p.size() - first;
  st.bars = bonds.bars();
  st.top_z = g.l2 + g.h2;
  st.bottom_z = -(layers - 1) * g.layer_spacing - g.l2 - g.h2;
  return st;
}

}  // namespace weft
