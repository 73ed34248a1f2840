#include "io/scenario.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "core/units.hpp"
#include "geometry/projectile.hpp"
#include "geometry/projectile_presets.hpp"

namespace weft {

namespace {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string suggestion(const std::string& key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t bd = 1000;
  for (const auto& k : known)  // a known key that contains the unknown one ("kappa" -> "rotational_kappa")
    if (key.size() >= 3 && k.find(key) != std::string::npos) return fmt::format(" (did you mean '{}'?)", k);
  for (const auto& k : known) {
    const std::size_t d = edit_distance(key, k);
    if (d < bd) { bd = d; best = k; }
  }
  if (!best.empty() && bd <= std::max<std::size_t>(2, key.size() / 3)) return fmt::format(" (did you mean '{}'?)", best);
  return fmt::format(" (valid keys: {})", fmt::join(known, ", "));
}

std::string where(const std::string& source, const toml::source_region& r) {
  if (r.begin.line == 0) return source;
  return fmt::format("{}:{}", source, r.begin.line);
}

// Reads one table, remembering which keys were used so unknown keys are errors.
class TableReader {
 public:
  TableReader(const toml::table* t, std::string source, std::string table)
      : t_(t), source_(std::move(source)), table_(std::move(table)) {}

  template <class T>
  void get(const char* key, T& value, std::optional<double> lo = {}, std::optional<double> hi = {},
           bool lo_exclusive = false) {
    known_.push_back(key);
    if (!t_) return;
    const toml::node* n = t_->get(key);
    if (!n) return;
    const std::string loc = where(source_, n->source());
    const std::string name = table_ + "." + key;
    if constexpr (std::is_same_v<T, bool>) {
      auto v = n->value<bool>();
      if (!n->is_boolean() || !v) throw InputError(fmt::format("{}: key '{}' must be true or false", loc, name));
      value = *v;
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (!n->is_string()) throw InputError(fmt::format("{}: key '{}' must be a string", loc, name));
      value = *n->value<std::string>();
    } else if constexpr (std::is_integral_v<T>) {
      if (!n->is_integer()) throw InputError(fmt::format("{}: key '{}' must be an integer", loc, name));
      const std::int64_t v = *n->value<std::int64_t>();
      check_range(loc, name, static_cast<double>(v), lo, hi, lo_exclusive);  // (before the cast can wrap)
      value = static_cast<T>(v);
    } else {
      if (!n->is_number()) throw InputError(fmt::format("{}: key '{}' must be a number", loc, name));
      value = *n->value<double>();
      if (!std::isfinite(value)) throw InputError(fmt::format("{}: key '{}' must be finite", loc, name));
      check_range(loc, name, value, lo, hi, lo_exclusive);
    }
  }
  void choice(const char* key, std::string& value, const std::vector<std::string>& allowed) {
    get(key, value);
    if (std::find(allowed.begin(), allowed.end(), value) == allowed.end()) {
      const toml::node* n = t_ ? t_->get(key) : nullptr;
      const std::string loc = n ? where(source_, n->source()) : source_;
      throw InputError(fmt::format("{}: key '{}.{}' is '{}', expected one of: {}", loc, table_, key, value,
                                   fmt::join(allowed, ", ")));
    }
  }
  void finish() const {
    if (!t_) return;
    for (const auto& [k, v] : *t_) {
      const std::string key(k.str());
      if (std::find(known_.begin(), known_.end(), key) == known_.end())
        throw InputError(fmt::format("{}: unknown key '{}.{}'{}", where(source_, v.source()), table_, key,
                                     suggestion(key, known_)));
    }
  }

 private:
  static void check_range(const std::string& loc, const std::string& name, double v, std::optional<double> lo,
                          std::optional<double> hi, bool lo_exclusive) {
    if (lo && (lo_exclusive ? !(v > *lo) : !(v >= *lo)))
      throw InputError(fmt::format("{}: key '{}' = {} must be {} {}", loc, name, v, lo_exclusive ? ">" : ">=", *lo));
    if (hi && !(v <= *hi)) throw InputError(fmt::format("{}: key '{}' = {} must be <= {}", loc, name, v, *hi));
  }
  const toml::table* t_;
  std::string source_, table_;
  std::vector<std::string> known_;
};

void apply_override(toml::table& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(fmt::format("--set '{}': expected table.key=value", assignment));
  const std::string path = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  const auto dot = path.find('.');
  if (dot == std::string::npos || path.find('.', dot + 1) != std::string::npos)
    throw InputError(fmt::format("--set '{}': the key must be table.key (e.g. projectile.velocity_m_s)", assignment));
  const std::string table = path.substr(0, dot), key = path.substr(dot + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + text);
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"v", text}};  // a bare word is a string
  }
  if (!root.contains(table)) root.insert(table, toml::table{});
  toml::table* t = root[table].as_table();
  if (!t) throw InputError(fmt::format("--set '{}': '{}' is not a table", assignment, table));
  t->insert_or_assign(key, *parsed.get("v"));
}

}  // namespace

namespace {
// "table.key" -> the value as TOML text, for every key of a resolved scenario.
std::map<std::string, std::string> flat_values(const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}: {}", source, e.source().begin.line, e.description()));
  }
  std::map<std::string, std::string> out;
  const auto put = [&](const std::string& key, const toml::node& n) {
    std::ostringstream os;
    n.visit([&](const auto& v) { os << v; });
    out[key] = os.str();
  };
  for (const auto& [k, v] : root) {
    if (const toml::table* t = v.as_table()) {
      for (const auto& [k2, v2] : *t) put(std::string(k.str()) + "." + std::string(k2.str()), v2);
    } else {
      put(std::string(k.str()), v);
    }
  }
  return out;
}
}  // namespace

ScenarioDifference resolved_difference(const std::string& first, const std::string& first_source,
                                       const std::string& second, const std::string& second_source,
                                       const std::vector<std::string>& ignore) {
  if (first == second) return {};
  const auto a = flat_values(first, first_source), b = flat_values(second, second_source);
  std::set<std::string> keys;
  for (const auto& [k, v] : a) keys.insert(k);
  for (const auto& [k, v] : b) keys.insert(k);
  for (const std::string& k : keys) {
    if (std::find(ignore.begin(), ignore.end(), k) != ignore.end()) continue;
    const auto ia = a.find(k), ib = b.find(k);
    const std::string va = ia == a.end() ? "absent" : ia->second, vb = ib == b.end() ? "absent" : ib->second;
    if (va != vb) return {k, va, vb};
  }
  return {};
}

FabricSpec fabric_preset(const std::string& name) {
  if (name == "style706") return FabricSpec{};
  throw InputError(fmt::format("unknown fabric preset '{}' (known: style706)", name));
}

Scenario scenario_from_file(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open the scenario file", path));
  std::stringstream ss;
  ss << in.rdbuf();
  // A file with nothing in it (or only comments) would silently run every default: refuse it.
  bool has_content = false;
  for (std::string line; !has_content && std::getline(ss, line);) {
    const auto first = line.find_first_not_of(" \t\r");
    has_content = first != std::string::npos && line[first] != '#';
  }
  if (!has_content)
    throw InputError(fmt::format("{}: the scenario file is empty (no table or key in it); give at least the values "
                                 "that differ from the defaults, e.g. [projectile] velocity_m_s = 300, or start "
                                 "from examples/quick.toml", path));
  ss.clear();
  ss.seekg(0);
  Scenario s = scenario_from_string(ss.str(), path, overrides);
  if (s.name == "scenario") {
    std::string stem = path.substr(path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1);
    if (auto d = stem.rfind('.'); d != std::string::npos) stem = stem.substr(0, d);
    s.name = stem;
  }
  return s;
}

namespace {
// [fabric]
void read_fabric(const toml::table& root, const std::string& source, Scenario& s, bool reference_model) {
  const toml::table* ft = root["fabric"].as_table();
  TableReader r(ft, source, "fabric");
  r.choice("preset", s.fabric.preset, {"style706"});
  s.fabric.spec = fabric_preset(s.fabric.preset);
  if (reference_model) s.fabric.spec.mass_model = "ellipsoid";  // the reference's particle mass (model.md)
  r.get("layers", s.fabric.layers, 1, 64);
  r.choice("treatment", s.fabric.treatment, {"neat", "stf"});
  r.get("multilayer_as_one", s.fabric.multilayer_as_one, 1, 36);
  r.get("yarn_scale", s.fabric.yarn_scale, 1, 8);
  r.get("pair_bars", s.fabric.pair_bars);
  r.get("thickness_cm", s.fabric.spec.thickness_cm, 0.0, 1.0, true);
  r.get("crimp", s.fabric.spec.crimp, 0.0, 0.5, true);
  r.get("porosity", s.fabric.spec.porosity, 0.0, 0.95);
  r.get("areal_density_g_cm2", s.fabric.spec.areal_density_g_cm2, 0.0, 10.0, true);
  r.get("fiber_density_g_cm3", s.fabric.spec.fiber_density_g_cm3, 0.0, 30.0, true);
  r.choice("mass_model", s.fabric.spec.mass_model, {"areal_density", "ellipsoid"});
  r.finish();
  if (s.fabric.yarn_scale > 1 && s.fabric.spec.mass_model == "ellipsoid") {
    const bool given = ft && ft->contains("mass_model");
    throw InputError(fmt::format(
        "{}: fabric.yarn_scale = {} needs fabric.mass_model = \"areal_density\", and {} (the ellipsoid's mass "
        "would grow with the scale)",
        source, s.fabric.yarn_scale,
        given ? "fabric.mass_model is \"ellipsoid\""
              : "physics.model = \"reference\" makes it \"ellipsoid\" unless it is set"));
  }
}

// [target]
void read_target(const toml::table& root, const std::string& source, Scenario& s) {
  TableReader r(root["target"].as_table(), source, "target");
  r.choice("fixture", s.target.fixture,
           {"strip_two_fixed_two_free", "strip_two_clamped_two_free", "clamped_circle", "strip_across_circle"});
  if (s.target.fixture == "strip_two_clamped_two_free") { s.target.width_cm = 10.16; s.target.span_cm = 20.32; }
  if (s.target.fixture == "clamped_circle") s.target.width_cm = 0;  // the circle plus the clamp band
  if (s.target.fixture == "strip_across_circle") { s.target.width_cm = 10.16; s.target.diameter_cm = 20.32; }
  r.get("width_cm", s.target.width_cm, 0.0, 100.0);
  r.get("span_cm", s.target.span_cm, 0.0, 100.0, true);
  r.get("diameter_cm", s.target.diameter_cm, 0.0, 100.0, true);
  r.get("clamp_width_cm", s.target.clamp_width_cm, 0.0, 10.0, true);
  r.choice("clamp", s.target.clamp, {"fixed", "friction"});
  r.get("clamp_pressure_mpa", s.target.clamp_pressure_mpa, 0.0, 1e4);
  r.get("clamp_friction_coefficient", s.target.clamp_friction_coefficient, 0.0, 5.0);
  r.finish();
  if (s.target.clamp == "friction" && !(s.target.clamp_pressure_mpa > 0))
    throw InputError(fmt::format("{}: target.clamp = \"friction\" needs target.clamp_pressure_mpa > 0 (the plates' "
                                 "pressure on the fabric)", source));
  if (s.target.fixture != "clamped_circle" && !(s.target.width_cm > 0))
    throw InputError(fmt::format("{}: target.width_cm must be > 0", source));
  if (s.target.fixture == "strip_across_circle" && !(s.target.width_cm < s.target.diameter_cm))
    throw InputError(fmt::format("{}: target.width_cm ({} cm) must be less than target.diameter_cm ({} cm) for a "
                                 "strip_across_circle (a wider strip is a clamped_circle)",
                                 source, s.target.width_cm, s.target.diameter_cm));
}

// [projectile]
void read_projectile(const toml::table& root, const std::string& source, Scenario& s) {
  const toml::table* pt = root["projectile"].as_table();
  TableReader r(pt, source, "projectile");
  r.choice("preset", s.projectile.preset, projectile_preset_names());
  const ProjectilePreset pp = projectile_preset(s.projectile.preset);
  s.projectile.shape = pp.shape; s.projectile.material = pp.material; s.projectile.mass_g = pp.mass_g;
  s.projectile.diameter_cm = pp.diameter_cm; s.projectile.length_cm = pp.length_cm;
  s.projectile.strike = pp.strike;
  if (pp.chisel_angle_deg > 0) {
    s.projectile.chisel_angle_deg = pp.chisel_angle_deg;
    s.projectile.chisel_flat_cm = pp.chisel_flat_cm;
  }
  r.choice("shape", s.projectile.shape, {"flat_cylinder", "chisel_cylinder"});
  r.choice("material", s.projectile.material, {"steel_4340", "al_6061_t6"});
  r.get("mass_g", s.projectile.mass_g, 0.0, 1e4, true);
  r.get("diameter_cm", s.projectile.diameter_cm, 0.0, 100.0, true);
  r.get("length_cm", s.projectile.length_cm, 0.0, 100.0);
  r.choice("strike", s.projectile.strike, {"end", "edge"});
  r.get("chisel_angle_deg", s.projectile.chisel_angle_deg, 0.0, 85.0, true);
  r.get("chisel_flat_cm", s.projectile.chisel_flat_cm, 0.0, 100.0);
  r.get("velocity_m_s", s.projectile.velocity_m_s, 0.0, 5000.0, true);
  r.get("obliquity_deg", s.projectile.obliquity_deg, 0.0, 80.0);
  r.get("yaw_deg", s.projectile.yaw_deg, -90.0, 90.0);
  r.get("roll_deg", s.projectile.roll_deg, -360.0, 360.0);
  r.get("spin", s.projectile.spin);
  r.get("spin_turns_per_cm", s.projectile.spin_turns_per_cm, 0.0, 10.0);
  r.get("surface_spacing_cm", s.projectile.surface_spacing_cm, 0.0, 1.0);
  r.get("standoff_cm", s.projectile.standoff_cm, 0.0, 10.0);
  r.finish();
  // Spin: spin = true alone takes the FSP barrel's 1:16 in twist (seed 2.3); a twist alone
  // switches spin on; spin = false with a twist is a contradiction.
  const bool spin_given = pt && pt->contains("spin"), twist_given = pt && pt->contains("spin_turns_per_cm");
  if (twist_given && s.projectile.spin_turns_per_cm > 0) {
    if (spin_given && !s.projectile.spin)
      throw InputError(fmt::format("{}: projectile.spin_turns_per_cm = {} contradicts projectile.spin = false", source,
                                   s.projectile.spin_turns_per_cm));
    s.projectile.spin = true;
  } else if (twist_given && s.projectile.spin) {
    throw InputError(fmt::format("{}: projectile.spin_turns_per_cm must be > 0 when projectile.spin = true", source));
  }
  if (s.projectile.spin && !twist_given) s.projectile.spin_turns_per_cm = 1.0 / (16.0 * units::inch_to_cm);
  if (!s.projectile.spin) s.projectile.spin_turns_per_cm = 0;
  if (s.projectile.shape == "chisel_cylinder" && !(s.projectile.chisel_flat_cm < s.projectile.diameter_cm))
    throw InputError(fmt::format("{}: projectile.chisel_flat_cm ({} cm) must be less than the diameter ({} cm)", source,
                                 s.projectile.chisel_flat_cm, s.projectile.diameter_cm));
}

// [physics]
void read_physics(const toml::table& root, const std::string& source, Scenario& s, bool reference_model,
                  const std::vector<std::string>& models) {
  const toml::table* pt = root["physics"].as_table();
  TableReader r(pt, source, "physics");
  r.choice("model", s.physics.model, models);  // (read first, above)
  r.get("rotational_kappa", s.physics.rotational_kappa, 0.0, 100.0);
  r.get("contact_damping_ratio", s.physics.contact_damping_ratio, 0.0, 2.0);
  r.get("overlap_share", s.physics.overlap_share, 0.0, 1.0, true);
  r.get("damage_steps", s.physics.damage_steps, 1, 100000);
  r.get("rate_dependent_failure", s.physics.rate_dependent_failure);
  r.get("failure_strain", s.physics.failure_strain, 0.0, 1.0);
  r.get("failure_strain_max", s.physics.failure_strain_max, 0.0, 1.0);
  r.get("strain_rate_gamma_us", s.physics.strain_rate_gamma_us, 0.0, 1e6);
  r.get("threshold_strain_rate_per_s", s.physics.threshold_strain_rate_per_s, 0.0, 1e12);
  r.get("melt_failure", s.physics.melt_failure);
  r.choice("strength_scatter", s.physics.strength_scatter, {"none", "weibull"});
  r.get("strength_weibull_modulus", s.physics.strength_weibull_modulus, 1.0, 1000.0);
  r.get("strength_gauge_length_cm", s.physics.strength_gauge_length_cm, 0.0, 1e4);
  r.get("strength_seed", s.physics.strength_seed, 0, 2147483647);
  r.get("initial_temperature_k", s.physics.initial_temperature_k, 0.0, 5000.0, true);
  if (reference_model) s.physics.friction_law = "reference";  // eqs 5.30-5.40 as printed
  r.choice("friction_law", s.physics.friction_law, {"coulomb", "reference"});
  // The law's own defaults: the reference law has no coefficient, and its stick mass is
  // min(m_i, m_j) (eq 5.35).
  const bool reference_law = s.physics.friction_law == "reference";
  if (reference_law) {
    s.physics.friction_coefficient = 0;
    s.physics.friction_stick_mass = "minimum";
  }
  r.get("friction_coefficient", s.physics.friction_coefficient, 0.0, 5.0);
  if (reference_law && s.physics.friction_coefficient > 0)
    throw InputError(fmt::format("{}: key 'physics.friction_coefficient' = {} is the Coulomb law's, and "
                                 "physics.friction_law = \"reference\"{} has none (set it to 0 or remove it)",
                                 where(source, pt->get("friction_coefficient")->source()),
                                 s.physics.friction_coefficient,
                                 pt->contains("friction_law") ? "" : " (from physics.model = \"reference\")"));
  r.get("friction_stress_mpa", s.physics.friction_stress_mpa, 0.0, 1e5);
  r.get("thermal_conductivity_w_mk", s.physics.thermal_conductivity_w_mk, 0.0, 1e6);
  r.get("bingham_yield_stress_mpa", s.physics.bingham_yield_stress_mpa, 0.0, 1e5);
  r.choice("friction_stick_mass", s.physics.friction_stick_mass, {"effective", "minimum"});
  r.finish();
}

// [run]
void read_run(const toml::table& root, const std::string& source, Scenario& s) {
  TableReader r(root["run"].as_table(), source, "run");
  r.get("end_time_us", s.run.end_time_us, 0.0, 1e6, true);
  r.get("threads", s.run.threads, 0, kMaxThreads);
  r.get("time_step_safety", s.run.time_step_safety, 0.0, 1.0, true);
  r.get("skin_cm", s.run.skin_cm, 0.0, 1.0, true);
  r.get("skin_speed_steps", s.run.skin_speed_steps, 0.0, 1000.0);
  r.get("stop_when_decided", s.run.stop_when_decided);
  r.get("energy_tolerance", s.run.energy_tolerance, 0.0, 10.0, true);
  r.finish();
}

// [output]
void read_output(const toml::table& root, const std::string& source, Scenario& s) {
  TableReader r(root["output"].as_table(), source, "output");
  r.get("snapshot_interval_us", s.output.snapshot_interval_us, 0.0, 1e6);
  r.get("history_interval_us", s.output.history_interval_us, 0.0, 1e6, true);
  r.get("checkpoint_interval_us", s.output.checkpoint_interval_us, 0.0, 1e6);
  r.finish();
}

// A projectile must fit through the free fabric (its silhouette on the fabric plane, with yaw
// and obliquity, about its centre, which is over the centre of the target).
void check_projectile_fits(const std::string& source, const Scenario& s) {
  try {
    (void)projectile_surface_points(projectile_spec_of(s));
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: {} (projectile.surface_spacing_cm = {:.4g} cm)", source, e.what(),
                                 s.projectile.surface_spacing_cm));
  }
  const ProjectileFootprint fp = projectile_footprint(projectile_spec_of(s));
  const std::string& fx = s.target.fixture;
  const bool circle = fx == "clamped_circle" || fx == "strip_across_circle";
  if (circle && 2.0 * fp.radius >= s.target.diameter_cm)
    throw InputError(fmt::format("{}: the projectile (silhouette {:.4g} cm across) is larger than the aperture "
                                 "(target.diameter_cm = {} cm)", source, 2.0 * fp.radius, s.target.diameter_cm));
  if (fx != "clamped_circle" && 2.0 * fp.half_y >= s.target.width_cm)
    throw InputError(fmt::format("{}: the projectile (silhouette {:.4g} cm across the strip) is wider than the strip "
                                 "(target.width_cm = {} cm)", source, 2.0 * fp.half_y, s.target.width_cm));
  if (!circle && 2.0 * fp.half_x >= s.target.span_cm)
    throw InputError(fmt::format("{}: the projectile (silhouette {:.4g} cm along the strip) is larger than the free span "
                                 "(target.span_cm = {} cm)", source, 2.0 * fp.half_x, s.target.span_cm));
}
}  // namespace

Scenario scenario_from_string(const std::string& text, const std::string& source,
                              const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}: {}", source, e.source().begin.line, e.description()));
  }
  for (const auto& o : overrides) apply_override(root, o);

  Scenario s;
  s.source = source;
  static const std::vector<std::string> tables = {"name", "fabric", "target", "projectile", "physics", "run", "output"};
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (std::find(tables.begin(), tables.end(), key) == tables.end())
      throw InputError(fmt::format("{}: unknown table '{}'{}", where(source, v.source()), key, suggestion(key, tables)));
    if (key != "name" && !v.is_table())
      throw InputError(fmt::format("{}: '{}' must be a table ([{}])", where(source, v.source()), key, key));
  }
  if (const toml::node* n = root.get("name")) {
    if (!n->is_string()) throw InputError(fmt::format("{}: 'name' must be a string", where(source, n->source())));
    s.name = *n->value<std::string>();
    if (s.name.empty() || s.name.find('/') != std::string::npos)
      throw InputError(fmt::format("{}: 'name' must be non-empty and contain no '/'", where(source, n->source())));
  }

  // The model preset first (physics.model): it fills the defaults of keys in [fabric] and
  // [physics]; a key given explicitly wins over it.
  const std::vector<std::string> models = {"weft", "reference"};
  TableReader(root["physics"].as_table(), source, "physics").choice("model", s.physics.model, models);
  const bool reference_model = s.physics.model == "reference";
  read_fabric(root, source, s, reference_model);
  read_target(root, source, s);
  read_projectile(root, source, s);
  read_physics(root, source, s, reference_model, models);
  read_run(root, source, s);
  read_output(root, source, s);
  s.resolve_derived();
  check_projectile_fits(source, s);
  return s;
}

std::string resolved_toml(const Scenario& s) {
  toml::table t;
  t.insert("name", s.name);
  t.insert("fabric", toml::table{{"preset", s.fabric.preset}, {"layers", s.fabric.layers},
                                 {"treatment", s.fabric.treatment},
                                 {"multilayer_as_one", s.fabric.multilayer_as_one}, {"yarn_scale", s.fabric.yarn_scale},
                                 {"pair_bars", s.fabric.pair_bars},
                                 {"thickness_cm", s.fabric.spec.thickness_cm}, {"crimp", s.fabric.spec.crimp},
                                 {"porosity", s.fabric.spec.porosity},
                                 {"areal_density_g_cm2", s.fabric.spec.areal_density_g_cm2},
                                 {"fiber_density_g_cm3", s.fabric.spec.fiber_density_g_cm3},
                                 {"mass_model", s.fabric.spec.mass_model}});
  t.insert("target", toml::table{{"fixture", s.target.fixture}, {"width_cm", s.target.width_cm},
                                 {"span_cm", s.target.span_cm},
                                 {"diameter_cm", s.target.diameter_cm}, {"clamp_width_cm", s.target.clamp_width_cm},
                                 {"clamp", s.target.clamp}, {"clamp_pressure_mpa", s.target.clamp_pressure_mpa},
                                 {"clamp_friction_coefficient", s.target.clamp_friction_coefficient}});
  t.insert("projectile", toml::table{{"preset", s.projectile.preset}, {"shape", s.projectile.shape},
                                     {"material", s.projectile.material}, {"mass_g", s.projectile.mass_g},
                                     {"diameter_cm", s.projectile.diameter_cm}, {"length_cm", s.projectile.length_cm},
                                     {"strike", s.projectile.strike},
                                     {"chisel_angle_deg", s.projectile.chisel_angle_deg},
                                     {"chisel_flat_cm", s.projectile.chisel_flat_cm},
                                     {"velocity_m_s", s.projectile.velocity_m_s},
                                     {"obliquity_deg", s.projectile.obliquity_deg},
                                     {"yaw_deg", s.projectile.yaw_deg}, {"roll_deg", s.projectile.roll_deg},
                                     {"spin", s.projectile.spin}, {"spin_turns_per_cm", s.projectile.spin_turns_per_cm},
                                     {"surface_spacing_cm", s.projectile.surface_spacing_cm},
                                     {"standoff_cm", s.projectile.standoff_cm}});
  t.insert("physics", toml::table{{"model", s.physics.model}, {"rotational_kappa", s.physics.rotational_kappa},
                                  {"contact_damping_ratio", s.physics.contact_damping_ratio},
                                  {"overlap_share", s.physics.overlap_share}, {"damage_steps", s.physics.damage_steps},
                                  {"rate_dependent_failure", s.physics.rate_dependent_failure},
                                  {"failure_strain", s.physics.failure_strain},
                                  {"failure_strain_max", s.physics.failure_strain_max},
                                  {"strain_rate_gamma_us", s.physics.strain_rate_gamma_us},
                                  {"threshold_strain_rate_per_s", s.physics.threshold_strain_rate_per_s},
                                  {"melt_failure", s.physics.melt_failure},
                                  {"strength_scatter", s.physics.strength_scatter},
                                  {"strength_weibull_modulus", s.physics.strength_weibull_modulus},
                                  {"strength_gauge_length_cm", s.physics.strength_gauge_length_cm},
                                  {"strength_seed", s.physics.strength_seed},
                                  {"initial_temperature_k", s.physics.initial_temperature_k},
                                  {"friction_law", s.physics.friction_law},
                                  {"friction_coefficient", s.physics.friction_coefficient},
                                  {"friction_stress_mpa", s.physics.friction_stress_mpa},
                                  {"thermal_conductivity_w_mk", s.physics.thermal_conductivity_w_mk},
                                  {"bingham_yield_stress_mpa", s.physics.bingham_yield_stress_mpa},
                                  {"friction_stick_mass", s.physics.friction_stick_mass}});
  t.insert("run", toml::table{{"end_time_us", s.run.end_time_us}, {"threads", s.run.threads},
                              {"time_step_safety", s.run.time_step_safety}, {"skin_cm", s.run.skin_cm},
                              {"skin_speed_steps", s.run.skin_speed_steps},
                              {"stop_when_decided", s.run.stop_when_decided},
                              {"energy_tolerance", s.run.energy_tolerance}});
  t.insert("output", toml::table{{"snapshot_interval_us", s.output.snapshot_interval_us},
                                 {"history_interval_us", s.output.history_interval_us},
                                 {"checkpoint_interval_us", s.output.checkpoint_interval_us}});
  std::stringstream ss;
  ss << "# Resolved scenario: every value weft used, defaults included.\n" << t << "\n";
  return ss.str();
}

}  // namespace weft
