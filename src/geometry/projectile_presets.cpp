#include "geometry/projectile_presets.hpp"

#include "core/input_error.hpp"
#include "core/units.hpp"

namespace weft {

ProjectilePreset projectile_preset(const std::string& name) {
  if (name == "fsp_22")
    return {"fsp_22", "chisel_cylinder", "steel_4340", 1.1, 0.56, 0.0, "end", 35.0, 0.012 * units::inch_to_cm};
  if (name == "al_cylinder") return {"al_cylinder", "flat_cylinder", "al_6061_t6", 8.69, 1.27, 2.54, "end", 0, 0};
  if (name == "steel_disk") return {"steel_disk", "flat_cylinder", "steel_4340", 56.68, 3.81, 0.635, "edge", 0, 0};
  throw InputError("unknown projectile preset '" + name + "' (known: fsp_22, al_cylinder, steel_disk)");
}

std::vector<std::string> projectile_preset_names() { return {"fsp_22", "al_cylinder", "steel_disk"}; }

}  // namespace weft
