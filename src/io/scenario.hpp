#pragma once
// Scenarios in TOML: reading one (validated: unknown keys, values out of range and contradictions
// are InputErrors naming the file, line and key), writing one back resolved, and comparing two
// resolved ones. The Scenario itself is plain data (spec/scenario.hpp).
#include <string>
#include <vector>

#include "core/input_error.hpp"
#include "geometry/woven_geometry.hpp"
#include "spec/scenario.hpp"

namespace weft {

// Parse a TOML file (throws InputError with file, line and key).
Scenario scenario_from_file(const std::string& path, const std::vector<std::string>& overrides = {});
Scenario scenario_from_string(const std::string& text, const std::string& source,
                              const std::vector<std::string>& overrides = {});
// Every value, defaults included, as TOML text.
std::string resolved_toml(const Scenario& s);

// The first value ("table.key") in which two resolved scenarios (TOML text as resolved_toml()
// writes it) differ, with its value in each ("absent" where a side lacks the key); key "" when
// they agree. Keys listed in `ignore` are not compared. Throws InputError, naming the source and
// the line, where a text does not parse.
struct ScenarioDifference {
  std::string key, first, second;
};
ScenarioDifference resolved_difference(const std::string& first, const std::string& first_source,
                                       const std::string& second, const std::string& second_source,
                                       const std::vector<std::string>& ignore = {});

// Apply a named preset to a fabric spec ("style706"); throws InputError.
FabricSpec fabric_preset(const std::string& name);

}  // namespace weft
