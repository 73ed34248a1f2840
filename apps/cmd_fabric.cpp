// weft fabric: see interface.md.
#include <fmt/format.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "core/units.hpp"
#include "geometry/woven_geometry.hpp"
#include "io/scenario.hpp"
#include "materials/material.hpp"

namespace weft::cli {

using nlohmann::json;

namespace {
int cmd_fabric(const std::string& scenario, const std::string& preset, bool as_json) {
  Scenario s;
  if (!scenario.empty()) s = scenario_from_file(scenario);
  else { s.fabric.spec = fabric_preset(preset.empty() ? "style706" : preset); s.fabric.preset = preset.empty() ? "style706" : preset; }
  const WovenGeometry g = WovenGeometry::derive(s.fabric.spec, s.fabric.multilayer_as_one, s.fabric.yarn_scale);
  const Material k = kevlar_km2();
  json j = {{"preset", s.fabric.preset},
            {"thickness_cm", s.fabric.spec.thickness_cm * s.fabric.multilayer_as_one},
            {"modelled_thickness_cm", s.fabric.spec.thickness_cm * s.fabric.multilayer_as_one * s.fabric.yarn_scale},
            {"crimp", s.fabric.spec.crimp},
            {"porosity", s.fabric.spec.porosity},
            {"multilayer_as_one", s.fabric.multilayer_as_one},
            {"yarn_scale", s.fabric.yarn_scale},
            {"phi", g.phi},
            {"l1_cm", g.l1}, {"l2_cm", g.l2}, {"l3_cm", g.l3},
            {"h1_cm", g.h1}, {"h2_cm", g.h2}, {"h3_cm", g.h3},
            {"yarn_pitch_cm", g.yarn_pitch},
            {"yarns_per_inch", g.yarns_per_inch},
            {"particles_per_cm2", g.particles_per_cm2},
            {"particle_mass_g", g.particle_mass},
            {"areal_density_g_cm2", g.areal_density},
            {"mass_model", s.fabric.spec.mass_model},
            {"particle_volume_cm3", g.particle_volume},
            {"solid_volume_cm3", g.solid_volume},
            {"flat_bar_length_cm", g.flat_bar_length},
            {"diagonal_bar_length_cm", g.diagonal_bar_length},
            {"layer_spacing_cm", g.layer_spacing},
            {"youngs_modulus_gpa", k.youngs_modulus * units::mbar_to_gpa},
            {"static_failure_strain", k.yield_stress / k.youngs_modulus},
            {"axial_wave_speed_m_s", std::sqrt(k.youngs_modulus / s.fabric.spec.fiber_density_g_cm3) * units::cm_us_to_m_s}};
  if (as_json) {
    std::cout << j.dump(2) << "\n";
  } else {
    fmt::print("fabric {} (plain weave, section 4.2)\n", s.fabric.preset);
    fmt::print("  Phi = l1/l2           {:.4f}\n", g.phi);
    fmt::print("  l1 = l3               {:.6f} cm\n  l2                    {:.6f} cm\n", g.l1, g.l2);
    fmt::print("  h1 = h3               {:.6f} cm\n  h2                    {:.6f} cm\n", g.h1, g.h2);
    fmt::print("  yarn pitch            {:.5f} cm  ({:.1f} yarns per inch)\n", g.yarn_pitch, g.yarns_per_inch);
    fmt::print("  particles             {:.1f} per cm^2 per layer\n", g.particles_per_cm2);
    fmt::print("  particle mass         {:.4e} g  ({}: areal density {:.4f} g/cm^2)\n", g.particle_mass,
               s.fabric.spec.mass_model, g.areal_density);
    fmt::print("  bars                  flat {:.6f} cm, diagonal {:.6f} cm\n", g.flat_bar_length, g.diagonal_bar_length);
    fmt::print("  yarn E                {:.1f} GPa, static failure strain {:.4f}\n", k.youngs_modulus * units::mbar_to_gpa,
               k.yield_stress / k.youngs_modulus);
  }
  return 0;
}
}  // namespace

Registered register_fabric(CLI::App& app) {
  auto* c = app.add_subcommand("fabric", "print the derived woven geometry");
  auto scenario = std::make_shared<std::string>();
  auto preset = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  c->add_option("scenario", *scenario, "scenario TOML file");
  c->add_option("--preset", *preset, "fabric preset (style706)");
  c->add_flag("--json", *as_json, "JSON output");
  return {c, [=] { return cmd_fabric(*scenario, *preset, *as_json); }};
}

}  // namespace weft::cli
