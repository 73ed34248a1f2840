// Scenario validation: defaults, presets, overrides and clear errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "io/scenario.hpp"

using namespace weft;

namespace {
std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    scenario_from_string(text, "s.toml", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Scenario, DefaultsAreTheReferenceCase) {
  const Scenario s = scenario_from_string("", "s.toml");
  EXPECT_EQ(s.fabric.layers, 1);
  EXPECT_EQ(s.target.fixture, "strip_two_fixed_two_free");
  EXPECT_DOUBLE_EQ(s.projectile.velocity_m_s, 300);
  EXPECT_NEAR(s.physics.failure_strain, 0.045, 5e-4);
  EXPECT_NEAR(s.physics.failure_strain_max, 0.0341 / 0.640, 1e-3);
  // the FSP's chisel solid at 4340's density weighs 1.1 g (tests/test_projectiles.cpp)
  EXPECT_EQ(s.projectile.shape, "chisel_cylinder");
  EXPECT_NEAR(s.projectile.length_cm, 0.6424, 1e-3);
}

TEST(Scenario, ResolvedScenarioRoundTrips) {
  const Scenario s = scenario_from_string("[projectile]\nvelocity_m_s = 250\n", "s.toml", {"fabric.layers=2"});
  const Scenario r = scenario_from_string(resolved_toml(s), "resolved.toml");
  EXPECT_EQ(r.fabric.layers, 2);
  EXPECT_DOUBLE_EQ(r.projectile.velocity_m_s, 250);
  EXPECT_EQ(resolved_toml(r), resolved_toml(s));
}

TEST(Scenario, PresetsFillDimensions) {
  const Scenario s = scenario_from_string("[projectile]\npreset = \"al_cylinder\"\n[target]\nfixture = \"strip_two_clamped_two_free\"\n", "s.toml");
  EXPECT_DOUBLE_EQ(s.projectile.mass_g, 8.69);
  EXPECT_DOUBLE_EQ(s.projectile.length_cm, 2.54);
  EXPECT_EQ(s.projectile.material, "al_6061_t6");
  EXPECT_DOUBLE_EQ(s.target.span_cm, 20.32);
}

TEST(Scenario, BadInputNamesFileLineAndKey) {
  std::string e = error_of("[fabric]\nlayers = 1\nlayerz = 2\n");
  EXPECT_NE(e.find("s.toml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'layers'"), std::string::npos) << e;
  e = error_of("[projectile]\nvelocity_m_s = -5\n");
  EXPECT_NE(e.find("projectile.velocity_m_s"), std::string::npos) << e;
  EXPECT_NE(e.find("s.toml:2"), std::string::npos) << e;
  e = error_of("[fabric]\nlayers = 0\n");
  EXPECT_NE(e.find("fabric.layers"), std::string::npos) << e;
  e = error_of("[fabric]\nlayers = \"two\"\n");
  EXPECT_NE(e.find("must be an integer"), std::string::npos) << e;
  e = error_of("[fabric]\ncrimp = 0.9\n");
  EXPECT_NE(e.find("fabric.crimp"), std::string::npos) << e;
  e = error_of("[fabric]\nporosity = 1.5\n");
  EXPECT_NE(e.find("fabric.porosity"), std::string::npos) << e;
  e = error_of("[projektile]\n");
  EXPECT_NE(e.find("did you mean 'projectile'"), std::string::npos) << e;
  e = error_of("[target]\nfixture = \"clamped_circle\"\ndiameter_cm = 0.4\n");
  EXPECT_NE(e.find("larger than the aperture"), std::string::npos) << e;
  e = error_of("[fabric\n");
  EXPECT_NE(e.find("s.toml:1"), std::string::npos) << e;
  e = error_of("", {"projectile.velocity=3"});
  EXPECT_NE(e.find("projectile.velocity"), std::string::npos) << e;
  e = error_of("", {"novalue"});
  EXPECT_NE(e.find("table.key=value"), std::string::npos) << e;
}

TEST(Scenario, OverridesApply) {
  const Scenario s = scenario_from_string("", "s.toml", {"projectile.velocity_m_s=420", "target.fixture=clamped_circle"});
  EXPECT_DOUBLE_EQ(s.projectile.velocity_m_s, 420);
  EXPECT_EQ(s.target.fixture, "clamped_circle");
}

TEST(Scenario, TheFrictionLawBringsItsOwnDefaultsAndExplicitKeysWin) {
  const Scenario c = scenario_from_string("", "s.toml");
  EXPECT_EQ(c.physics.friction_law, "coulomb");
  EXPECT_DOUBLE_EQ(c.physics.friction_coefficient, 0.23);
  EXPECT_EQ(c.physics.friction_stick_mass, "effective");
  EXPECT_EQ(c.physics.friction_stress_mpa, 0.0);
  // the reference law: no coefficient, eq 5.35's stick mass
  const Scenario r = scenario_from_string("[physics]\nfriction_law = \"reference\"\n", "s.toml");
  EXPECT_EQ(r.physics.friction_coefficient, 0.0);
  EXPECT_EQ(r.physics.friction_stick_mass, "minimum");
  const Scenario e = scenario_from_string("", "s.toml", {"physics.friction_law=reference",
      "physics.friction_stick_mass=effective", "physics.friction_stress_mpa=20", "physics.friction_coefficient=0"});
  EXPECT_EQ(e.physics.friction_stick_mass, "effective");
  EXPECT_DOUBLE_EQ(e.physics.friction_stress_mpa, 20.0);
  // each resolved value is in scenario.resolved.toml, which reads back to the same scenario
  const std::string t = resolved_toml(e);
  for (const char* key : {"friction_law = 'reference'", "friction_stress_mpa = 20", "friction_coefficient = 0",
                          "friction_stick_mass = 'effective'"})
    EXPECT_NE(t.find(key), std::string::npos) << key << "\n" << t;
  EXPECT_EQ(resolved_toml(scenario_from_string(t, "resolved.toml")), t);
  // a coefficient with the reference law is a contradiction; bad values name their key
  std::string err = error_of("[physics]\nfriction_law = \"reference\"\nfriction_coefficient = 0.2\n");
  EXPECT_NE(err.find("s.toml:3"), std::string::npos) << err;
  EXPECT_NE(err.find("has none"), std::string::npos) << err;
  EXPECT_NE(error_of("[physics]\nfriction_law = \"viscous\"\n").find("physics.friction_law"), std::string::npos);
  EXPECT_NE(error_of("[physics]\nfriction_stress_mpa = -1\n").find("physics.friction_stress_mpa"), std::string::npos);
}

// physics.model: "weft" is weft's own choices; "reference" every choice as the reference printed
// it (docs/physics.md "Model presets"); keys given explicitly win, and scenario.resolved.toml
// shows each resolved value.
TEST(Scenario, TheModelPresetSetsTheReferencesChoicesAndExplicitKeysWin) {
  const Scenario w = scenario_from_string("", "s.toml");
  EXPECT_EQ(w.physics.model, "weft");
  EXPECT_EQ(w.fabric.spec.mass_model, "areal_density");
  EXPECT_EQ(w.physics.friction_law, "coulomb");
  const Scenario r = scenario_from_string("[physics]\nmodel = \"reference\"\n", "s.toml");
  EXPECT_EQ(r.fabric.spec.mass_model, "ellipsoid");
  EXPECT_EQ(r.physics.friction_law, "reference");
  EXPECT_EQ(r.physics.friction_coefficient, 0.0);
  EXPECT_EQ(r.physics.friction_stick_mass, "minimum");
  EXPECT_EQ(r.physics.friction_stress_mpa, 0.0);  // no friction on neat fabric
  const std::string t = resolved_toml(r);
  for (const char* key : {"model = 'reference'", "mass_model = 'ellipsoid'", "friction_law = 'reference'",
                          "friction_coefficient = 0", "friction_stick_mass = 'minimum'", "friction_stress_mpa = 0"})
    EXPECT_NE(t.find(key), std::string::npos) << key << "\n" << t;
  EXPECT_EQ(resolved_toml(scenario_from_string(t, "resolved.toml")), t);
  // explicit keys win, in either table and from the command line
  const Scenario o = scenario_from_string("[fabric]\nmass_model = \"areal_density\"\n[physics]\nmodel = \"reference\"\n",
                                           "s.toml", {"physics.friction_law=coulomb", "fabric.yarn_scale=2"});
  EXPECT_EQ(o.fabric.spec.mass_model, "areal_density");
  EXPECT_EQ(o.physics.friction_law, "coulomb");
  EXPECT_DOUBLE_EQ(o.physics.friction_coefficient, 0.23);  // the Coulomb law's own default
  EXPECT_EQ(o.physics.friction_stick_mass, "effective");
  // and the model's mass cannot have coarse yarns unless the mass model is set
  std::string err = error_of("[physics]\nmodel = \"reference\"\n", {"fabric.yarn_scale=2"});
  EXPECT_NE(err.find("physics.model = \"reference\""), std::string::npos) << err;
  EXPECT_NE(err.find("fabric.mass_model = \"areal_density\""), std::string::npos) << err;
  err = error_of("[physics]\nmodel = \"paper\"\n");
  EXPECT_NE(err.find("physics.model"), std::string::npos) << err;
  EXPECT_NE(err.find("s.toml:2"), std::string::npos) << err;
}

TEST(ScenarioFile, AnEmptyFileIsRefused) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / "weft_empty_scenario.toml";
  for (const char* text : {"", "\n\n", "# only a comment\n   \n"}) {
    std::ofstream(p) << text;
    try {
      scenario_from_file(p.string());
      ADD_FAILURE() << "an empty scenario file was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("the scenario file is empty"), std::string::npos) << e.what();
    }
  }
  std::ofstream(p) << "# a comment\n[run]\nend_time_us = 5\n";
  EXPECT_EQ(scenario_from_file(p.string()).run.end_time_us, 5);
  std::filesystem::remove(p);
}
