// Scenario validation: defaults, presets, overrides and clear errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "io/scenario.hpp"

using namespace weft;

namespace {
std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    Scenario::from_string(text, "s.toml", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Scenario, DefaultsAreTheReferenceCase) {
  const Scenario s = Scenario::from_string("", "s.toml");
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
  const Scenario s = Scenario::from_string("[projectile]\nvelocity_m_s = 250\n", "s.toml", {"fabric.layers=2"});
  const Scenario r = Scenario::from_string(s.resolved_toml(), "resolved.toml");
  EXPECT_EQ(r.fabric.layers, 2);
  EXPECT_DOUBLE_EQ(r.projectile.velocity_m_s, 250);
  EXPECT_EQ(r.resolved_toml(), s.resolved_toml());
}

TEST(Scenario, PresetsFillDimensions) {
  const Scenario s = Scenario::from_string("[projectile]\npreset = \"al_cylinder\"\n[target]\nfixture = \"strip_two_clamped_two_free\"\n", "s.toml");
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
  const Scenario s = Scenario::from_string("", "s.toml", {"projectile.velocity_m_s=420", "target.fixture=clamped_circle"});
  EXPECT_DOUBLE_EQ(s.projectile.velocity_m_s, 420);
  EXPECT_EQ(s.target.fixture, "clamped_circle");
}

TEST(ScenarioFile, AnEmptyFileIsRefused) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / "weft_empty_scenario.toml";
  for (const char* text : {"", "\n\n", "# only a comment\n   \n"}) {
    std::ofstream(p) << text;
    try {
      Scenario::from_file(p.string());
      ADD_FAILURE() << "an empty scenario file was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("the scenario file is empty"), std::string::npos) << e.what();
    }
  }
  std::ofstream(p) << "# a comment\n[run]\nend_time_us = 5\n";
  EXPECT_EQ(Scenario::from_file(p.string()).run.end_time_us, 5);
  std::filesystem::remove(p);
}
