#include "geometry/woven_geometry.hpp"

#include <cmath>
#include <stdexcept>

#include "core/units.hpp"

namespace weft {

WovenGeometry WovenGeometry::derive(const FabricSpec& spec, int layers_as_one, int yarn_scale) {
  if (layers_as_one < 1) throw std::invalid_argument("multilayer_as_one must be at least 1");
  if (yarn_scale < 1) throw std::invalid_argument("yarn_scale must be at least 1");
  if (yarn_scale > 1 && spec.mass_model != "areal_density")
    throw std::invalid_argument("yarn_scale > 1 needs mass_model = \"areal_density\" (the ellipsoid mass would grow with the scale)");
  const double n = layers_as_one;
  // Every length of the weave scales with n (section 5.7.3) and with the yarn scale k.
  const double t = spec.thickness_cm * n * yarn_scale;
  WovenGeometry g;
  // eq 4.2: 2 l2 = t/2.
  g.l2 = t / 4.0;
  // eq 4.7: (l2/l1)^2 = [6(1+C) - 2]^2 / 4 - 4.
  const double a = 6.0 * (1.0 + spec.crimp) - 2.0;
  const double ratio_sq = 0.25 * a * a - 4.0;
  if (!(ratio_sq > 0)) throw std::invalid_argument("crimp too small: the weave has no thickness (eq 4.7)");
  g.phi = 1.0 / std::sqrt(ratio_sq);  // eq 4.8
  g.l1 = g.phi * g.l2;
  g.l3 = g.l1;
  // eq 4.13 and 4.20.
  g.h2 = std::cbrt(6.0 / units::pi) * g.l2;
  g.h1 = std::sqrt(1.0 - spec.porosity) * g.phi * g.h2;
  g.h3 = g.h1;
  g.yarn_pitch = 6.0 * g.l1;
  g.yarns_per_inch = units::inch_to_cm / g.yarn_pitch;
  g.particles_per_cm2 = 12.0 / (g.yarn_pitch * g.yarn_pitch);
  g.particle_volume = 4.0 / 3.0 * units::pi * g.h1 * g.h2 * g.h3;
  if (!(spec.added_mass_ratio >= 1.0)) throw std::invalid_argument("added_mass_ratio must be at least 1");
  const double alpha = spec.added_mass_ratio;
  if (spec.mass_model == "areal_density") {
    g.areal_density = spec.areal_density_g_cm2 * n * alpha;  // treated fabric: the fluid's mass too
    g.particle_mass = g.areal_density / g.particles_per_cm2;
  } else if (spec.mass_model == "ellipsoid") {
    g.particle_mass = g.particle_volume * spec.fiber_density_g_cm3 * alpha;
    g.areal_density = g.particle_mass * g.particles_per_cm2;
  } else {
    throw std::invalid_argument("unknown mass_model '" + spec.mass_model + "'");
  }
  g.solid_volume = g.particle_mass / alpha / spec.fiber_density_g_cm3;  // the Kevlar's volume only
  g.flat_bar_length = 2.0 * g.l1;
  // The transition bar joins a particle at height +-l2 to one at mid-plane, 2 l1 apart in plan.
  g.diagonal_bar_length = std::sqrt(4.0 * g.l1 * g.l1 + g.l2 * g.l2);
  g.layer_spacing = 2.0 * (g.l2 + g.h2) * 1.001;
  return g;
}

}  // namespace weft
