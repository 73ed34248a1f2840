#include "spec/scenario.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "core/input_error.hpp"
#include "core/units.hpp"
#include "geometry/projectile.hpp"
#include "geometry/projectile_solid.hpp"
#include "materials/material.hpp"

namespace weft {

void Scenario::resolve_derived() {
  const Material kevlar = kevlar_km2();
  if (physics.failure_strain == 0) physics.failure_strain = kevlar.yield_stress / kevlar.youngs_modulus;
  // Cap of the rate law: KM-2 fibre strength 3.41 GPa (Table 4.2, ref [57]) over E.
  if (physics.failure_strain_max == 0) physics.failure_strain_max = 3.41 * units::gpa_to_mbar / kevlar.youngs_modulus;
  if (physics.failure_strain_max < physics.failure_strain)
    throw InputError(fmt::format("{}: physics.failure_strain_max ({}) is below physics.failure_strain ({})", source,
                                 physics.failure_strain_max, physics.failure_strain));
  ProjectileSolid solid;
  solid.shape = projectile.shape;
  solid.radius = 0.5 * projectile.diameter_cm;
  solid.length = projectile.length_cm;
  solid.chisel_angle = projectile.chisel_angle_deg * units::pi / 180.0;
  solid.chisel_flat = projectile.chisel_flat_cm;
  try {
    if (projectile.length_cm == 0) {
      // The length whose solid, at the material's density, has the projectile's mass.
      projectile.length_cm = length_for_volume(solid, projectile.mass_g / material_by_name(projectile.material).density);
    } else {
      solid.check();
    }
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: {}", source, e.what()));
  }
  if (projectile.surface_spacing_cm == 0)
    projectile.surface_spacing_cm = WovenGeometry::derive(fabric.spec, fabric.multilayer_as_one, fabric.yarn_scale).h1;
}

ProjectileSpec projectile_spec_of(const Scenario& s) {
  ProjectileSpec ps;
  ps.shape = s.projectile.shape;
  ps.mass = s.projectile.mass_g;
  ps.diameter = s.projectile.diameter_cm;
  ps.length = s.projectile.length_cm;
  ps.chisel_angle_rad = s.projectile.chisel_angle_deg * units::pi / 180.0;
  ps.chisel_flat = s.projectile.chisel_flat_cm;
  ps.strike = s.projectile.strike;
  ps.spacing = s.projectile.surface_spacing_cm;
  ps.obliquity_rad = s.projectile.obliquity_deg * units::pi / 180.0;
  ps.yaw_rad = s.projectile.yaw_deg * units::pi / 180.0;
  ps.roll_rad = s.projectile.roll_deg * units::pi / 180.0;
  ps.spin_turns_per_cm = s.projectile.spin ? s.projectile.spin_turns_per_cm : 0.0;
  ps.speed = s.projectile.velocity_m_s * units::m_s_to_cm_us;
  return ps;
}

}  // namespace weft
