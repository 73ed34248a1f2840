#pragma once
// The small end-to-end target the impact, VTK, render and sweep tests share: a 1 cm x 1 cm patch of
// Style 706 fixed on two edges, struck by a 0.1 g, 3 mm FSP-steel projectile. The text ends inside
// [projectile], so a test appends its own projectile keys and then any further tables.
#include <string>

namespace weft::test {

inline std::string test_patch_toml(const std::string& name) {
  return "name = \"" + name + "\"\n"
         "[target]\n"
         "width_cm = 1.0\n"
         "span_cm = 1.0\n"
         "[projectile]\n"
         "preset = \"fsp_22\"\n"
         "mass_g = 0.1\n"
         "diameter_cm = 0.3\n";
}

}  // namespace weft::test
