// The checkpoint's checksum (io/checkpoint.hpp) and the comparison of resolved scenarios that
// weft resume uses to refuse an edited record.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "io/checkpoint.hpp"
#include "io/scenario.hpp"

namespace {

std::string sealed_sample() {
  weft::BinaryWriter w;
  w.put(weft::checkpoint_magic);
  w.put_str("name = \"x\"\n");
  for (int i = 0; i < 50; ++i) w.put(1.5 * i);
  return w.sealed(sizeof weft::checkpoint_magic);
}

// Reads the sample back as read_checkpoint does: signature, seal, then the fields.
void read_sample(const std::string& bytes) {
  weft::BinaryReader r(bytes, "sample.bin");
  r.get<std::array<char, 8>>();
  r.check_seal();
  r.get_str();
  for (int i = 0; i < 50; ++i) r.get<double>();
  if (!r.at_end()) r.fail("trailing data");
}

}  // namespace

TEST(CheckpointSeal, EveryFlippedByteIsRefused) {
  const std::string good = sealed_sample();
  EXPECT_NO_THROW(read_sample(good));
  for (std::size_t i = sizeof weft::checkpoint_magic; i < good.size(); ++i) {
    for (unsigned char bit : {0x01, 0x80}) {
      std::string bad = good;
      bad[i] = static_cast<char>(bad[i] ^ bit);
      EXPECT_THROW(read_sample(bad), weft::InputError) << "byte " << i;
    }
  }
  EXPECT_THROW(read_sample(good.substr(0, good.size() - 3)), weft::InputError);
  EXPECT_THROW(read_sample(good.substr(0, 12)), weft::InputError);
  try {
    std::string bad = good;
    bad[20] ^= 0x10;
    read_sample(bad);
  } catch (const weft::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("checksum does not match"), std::string::npos) << e.what();
  }
}

TEST(CheckpointSeal, TheScenarioIsReadOnItsOwn) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / "weft_seal_test.bin";
  std::ofstream(p, std::ios::binary) << sealed_sample();
  EXPECT_EQ(weft::read_checkpoint_scenario(p.string()), "name = \"x\"\n");
  std::string old = sealed_sample();
  old[7] = '4';
  std::ofstream(p, std::ios::binary) << old;
  try {
    weft::read_checkpoint_scenario(p.string());
    ADD_FAILURE() << "a format-4 checkpoint was read";
  } catch (const weft::InputError& e) {
    const std::string expected = std::string("another weft version (format 4, this one reads ") +
                                 weft::checkpoint_magic[7] + ")";
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos)
        << e.what();
  }
  std::filesystem::remove(p);
}

TEST(ResolvedScenario, TheFirstDifferingValueIsNamed) {
  const std::string a = weft::resolved_toml(weft::Scenario{});
  EXPECT_TRUE(weft::resolved_difference(a, "a", a, "b").key.empty());
  weft::Scenario s;
  s.physics.friction_coefficient = 0.4;
  s.run.end_time_us = 250;
  const std::string b = resolved_toml(s);
  const weft::ScenarioDifference d = weft::resolved_difference(b, "b", a, "a", {"run.end_time_us"});
  EXPECT_EQ(d.key, "physics.friction_coefficient");
  EXPECT_EQ(d.second.substr(0, 4), "0.23");
  EXPECT_EQ(weft::resolved_difference(b, "b", a, "a").key, "physics.friction_coefficient");  // sorted keys
  s.physics.friction_coefficient = 0.23;
  EXPECT_TRUE(weft::resolved_difference(resolved_toml(s), "s", a, "a", {"run.end_time_us"}).key.empty());
  EXPECT_EQ(weft::resolved_difference(resolved_toml(s), "s", a, "a").key, "run.end_time_us");
  EXPECT_THROW(weft::resolved_difference("[physics", "x.toml", a, "a"), weft::InputError);
}
