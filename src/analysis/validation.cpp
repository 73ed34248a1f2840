// `weft validate`: cases, runs, error table, plots and report (see validation.hpp).
#include "analysis/validation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <tuple>

#include <fmt/format.h>

#include "io/output_files.hpp"
#include "io/scenario.hpp"

#ifndef WEFT_SOURCE_DIR
#define WEFT_SOURCE_DIR "."
#endif

namespace weft::analysis {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------------
// A small CSV reader: '#' comments and blank lines skipped, first other line is the header.
// ---------------------------------------------------------------------------------------------

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

struct Csv {
  std::string path;
  std::vector<std::string> header;
  std::vector<std::pair<int, std::vector<std::string>>> rows;  // line number, fields

  static Csv read(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw InputError(fmt::format("cannot open the reference data file '{}'.", path));
    Csv c;
    c.path = path;
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      const std::string t = trim(line);
      if (t.empty() || t.front() == '#') continue;
      std::vector<std::string> f;
      std::stringstream ss(t);
      std::string cell;
      while (std::getline(ss, cell, ',')) f.push_back(trim(cell));
      if (t.back() == ',') f.push_back("");
      if (c.header.empty()) {
        for (auto& h : f) std::transform(h.begin(), h.end(), h.begin(), ::tolower);
        c.header = f;
      } else {
        c.rows.emplace_back(n, f);
      }
    }
    return c;
  }
  std::size_t col(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw InputError(fmt::format("reference data file '{}' has no column '{}'.", path, name));
    return static_cast<std::size_t>(it - header.begin());
  }
  const std::string& str(const std::pair<int, std::vector<std::string>>& row, const std::string& name) const {
    const std::size_t c = col(name);
    if (c >= row.second.size())
      throw InputError(fmt::format("reference data file '{}' line {} has no field '{}'.", path, row.first, name));
    return row.second[c];
  }
  double num(const std::pair<int, std::vector<std::string>>& row, const std::string& name) const {
    const std::string& s = str(row, name);
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
      throw InputError(fmt::format("reference data file '{}' line {}: '{}' in column '{}' is not a number.", path,
                                   row.first, s, name));
    return v;
  }
};

nlohmann::json num_or_null(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

std::string f1(double x) { return std::isfinite(x) ? fmt::format("{:.1f}", x) : std::string("-"); }
std::string f0(double x) { return std::isfinite(x) ? fmt::format("{:.0f}", x) : std::string("-"); }

std::string hms(double s) {
  if (!(s > 0)) return "-";
  if (s < 120) return fmt::format("{:.1f} s", s);
  if (s < 7200) return fmt::format("{:.1f} min", s / 60);
  return fmt::format("{:.2f} h", s / 3600);
}

std::string fsp_scenario(const std::string& id, int layers, double vi, double end_us) {
  return fmt::format(R"(# weft validate: reference Table 4.4 case (FSP on two fixed, two free edges)
name = "{}"

[fabric]
preset = "style706"
layers = {}
treatment = "neat"

[target]
fixture = "strip_two_fixed_two_free"
width_cm = 5.08
span_cm = 10.16

[projectile]
preset = "fsp_22"
velocity_m_s = {}

[run]
end_time_us = {}
)", id, layers, vi, end_us);
}

std::string al_scenario(const std::string& id, int layers, const std::string& treatment, double vi, double end_us) {
  return fmt::format(R"(# weft validate: reference Table 5.3 case (Al cylinder on two clamped, two free edges)
name = "{}"

[fabric]
preset = "style706"
layers = {}
treatment = "{}"

[target]
fixture = "strip_two_clamped_two_free"
width_cm = 10.16
span_cm = 20.32

[projectile]
preset = "al_cylinder"
velocity_m_s = {}

[run]
end_time_us = {}
)", id, layers, treatment, vi, end_us);
}

// The reduced FSP speed set of the coarse resolution, in run order per layer count.
const std::map<int, std::vector<double>>& coarse_fsp_speeds() {
  static const std::map<int, std::vector<double>> m = {
      {1, {300, 200, 400}}, {2, {300, 250, 400}}, {4, {400, 350, 500}}};
  return m;
}

bool contains(const std::vector<double>& v, double x) {
  return std::any_of(v.begin(), v.end(), [&](double y) { return std::abs(x - y) < 1e-9; });
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return {};
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void fill_result(ValidationCase& c, const nlohmann::json& s) {
  c.outcome = s.value("outcome", "");
  c.vr_weft_m_s = s.value("residual_velocity_m_s", kNaN);
  c.wall_seconds = s.value("wall_seconds", 0.0);
  c.simulated_us = s.value("end_time_us", 0.0);
  c.particles = s.value("particles", 0L);
  c.steps = s.value("steps", 0L);
  c.failed_particles = s.value("failed_particles", 0L);
  c.threads = s.value("threads", 0);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Reference data
// ---------------------------------------------------------------------------------------------

std::string default_reference_data_dir() {
  if (const char* e = std::getenv("WEFT_REFERENCE_DATA"); e && *e) return e;
  return (fs::path(WEFT_SOURCE_DIR) / ".." / "shared" / "reference" / "data").lexically_normal().string();
}

ReferenceData load_reference_data(const std::string& dir) {
  ReferenceData d;
  d.dir = dir;
  const auto file = [&](const char* name) { return (fs::path(dir) / name).string(); };
  d.fsp_experiments = read_impact_csv(file("fsp_two_fixed_two_free.csv"));
  {
    const Csv c = Csv::read(file("fsp_two_fixed_two_free_fit.csv"));
    for (const auto& r : c.rows)
      d.fsp_correlation[static_cast<int>(c.num(r, "layers"))] = {c.num(r, "v0_m_s"), c.num(r, "alpha_m_s"),
                                                                 c.num(r, "beta"), c.num(r, "v50_m_s")};
  }
  {
    const Csv c = Csv::read(file("fsp_paper_simulation.csv"));
    for (const auto& r : c.rows)
      d.fsp_paper.push_back({static_cast<int>(c.num(r, "layers")), c.num(r, "vi_m_s"), c.num(r, "vr_correlation_m_s"),
                             c.num(r, "vr_paper_sim_m_s")});
  }
  {
    const Csv c = Csv::read(file("al_cylinder_two_clamped_two_free.csv"));
    for (const auto& r : c.rows)
      d.al_cylinder.push_back({c.str(r, "test"), c.str(r, "type"), static_cast<int>(c.num(r, "layers")),
                               c.num(r, "vi_m_s"), c.num(r, "vr_exp_m_s"), c.num(r, "vr_paper_sim_m_s")});
  }
  for (const auto& r : d.fsp_paper)
    if (!d.fsp_correlation.count(r.layers))
      throw InputError(fmt::format("'{}' has no correlation parameters for {} layers.",
                                   file("fsp_two_fixed_two_free_fit.csv"), r.layers));
  return d;
}

// ---------------------------------------------------------------------------------------------
// Cases
// ---------------------------------------------------------------------------------------------

ValidationResolution validation_resolution(const std::string& name) {
  if (name == "coarse") return {"coarse", false, 100.0, 160.0};
  if (name == "full") return {"full", true, 150.0, 300.0};
  throw InputError(fmt::format("unknown validation resolution '{}' (expected coarse or full).", name));
}

std::vector<ValidationCase> validation_cases(const ReferenceData& data, const std::string& suite,
                                             const ValidationResolution& res, const CaseFilter& filter) {
  if (suite != "all" && suite != "fsp" && suite != "al_cylinder")
    throw InputError(fmt::format("unknown validation suite '{}' (expected fsp, al_cylinder or all).", suite));
  const auto layer_ok = [&](int l) {
    return filter.layers.empty() || std::find(filter.layers.begin(), filter.layers.end(), l) != filter.layers.end();
  };
  const auto speed_ok = [&](double v) { return filter.speeds_m_s.empty() || contains(filter.speeds_m_s, v); };
  const auto treat_ok = [&](const std::string& t) { return filter.treatment.empty() || filter.treatment == t; };

  std::vector<ValidationCase> cases;
  if (suite == "all" || suite == "fsp") {
    std::set<int> layer_counts;
    for (const auto& r : data.fsp_paper) layer_counts.insert(r.layers);
    for (int layers : layer_counts) {
      std::vector<const PaperFspRow*> rows;
      if (res.all_fsp_speeds) {
        for (const auto& r : data.fsp_paper)
          if (r.layers == layers) rows.push_back(&r);
      } else if (auto it = coarse_fsp_speeds().find(layers); it != coarse_fsp_speeds().end()) {
        for (double v : it->second)
          for (const auto& r : data.fsp_paper)
            if (r.layers == layers && std::abs(r.vi_m_s - v) < 1e-9) rows.push_back(&r);
      }
      for (const PaperFspRow* r : rows) {
        if (!layer_ok(layers) || !speed_ok(r->vi_m_s) || !treat_ok("neat")) continue;
        ValidationCase c;
        c.suite = "fsp";
        c.id = fmt::format("fsp_L{}_v{:.0f}", layers, r->vi_m_s);
        c.layers = layers;
        c.vi_m_s = r->vi_m_s;
        const CorrelationParams& p = data.fsp_correlation.at(layers);
        c.vr_correlation_m_s = correlation_vr(r->vi_m_s, p.v0_m_s, p.alpha_m_s, p.beta);
        c.vr_correlation_table_m_s = r->vr_correlation_m_s;
        c.vr_paper_sim_m_s = r->vr_paper_sim_m_s;
        c.end_time_us = filter.end_time_us.value_or(res.fsp_end_time_us);
        c.scenario_toml = fsp_scenario(c.id, layers, c.vi_m_s, c.end_time_us);
        cases.push_back(std::move(c));
      }
    }
  }
  if (suite == "all" || suite == "al_cylinder") {
    std::vector<const AlCylinderRow*> rows;
    for (const char* t : {"neat", "stf"})
      for (const auto& r : data.al_cylinder)
        if (r.treatment == t) rows.push_back(&r);
    for (const AlCylinderRow* r : rows) {
      if (!layer_ok(r->layers) || !speed_ok(r->vi_m_s) || !treat_ok(r->treatment)) continue;
      ValidationCase c;
      c.suite = "al_cylinder";
      c.id = fmt::format("al_{}_L{}_v{:.0f}", r->treatment, r->layers, r->vi_m_s);
      c.layers = r->layers;
      c.treatment = r->treatment;
      c.vi_m_s = r->vi_m_s;
      c.test = r->test;
      c.vr_exp_m_s = r->vr_exp_m_s;
      c.vr_paper_sim_m_s = r->vr_paper_sim_m_s;
      c.end_time_us = filter.end_time_us.value_or(res.al_end_time_us);
      c.scenario_toml = al_scenario(c.id, c.layers, c.treatment, c.vi_m_s, c.end_time_us);
      cases.push_back(std::move(c));
    }
  }
  if (filter.max_cases > 0 && static_cast<int>(cases.size()) > filter.max_cases) cases.resize(filter.max_cases);
  if (!filter.overrides.empty()) {
    // The overrides become part of the case's scenario (so --reuse tells the runs apart); a bad
    // override is bad input before anything runs.
    for (auto& c : cases) {
      try {
        c.scenario_toml = resolved_toml(scenario_from_string(c.scenario_toml, c.id + ".toml", filter.overrides));
      } catch (const weft::InputError& e) {
        throw InputError(e.what());
      }
    }
  }
  return cases;
}

bool case_available(const ValidationCase& c, std::string* why) {
  try {
    scenario_from_string(c.scenario_toml, c.run_dir.empty() ? c.id + ".toml" : c.run_dir + "/scenario.toml");
    return true;
  } catch (const weft::InputError& e) {
    if (why) *why = e.what();
    return false;
  }
}

void run_validation_cases(const std::string& exe, std::vector<ValidationCase>& cases, const std::string& out_dir,
                          const JobPlan& plan, bool reuse, bool quiet, double extend_until_us) {
  std::vector<RunJob> jobs;
  std::vector<std::size_t> job_case;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    ValidationCase& c = cases[i];
    c.run_dir = (fs::path(out_dir) / c.suite / c.id).string();
    const std::string scenario_path = (fs::path(c.run_dir) / "scenario.toml").string();
    if (!case_available(c, &c.message)) {
      c.status = "not_available";
      continue;
    }
    make_directories(c.run_dir);
    if (reuse && read_text(scenario_path) == c.scenario_toml) {
      const std::string text = read_text(fs::path(c.run_dir) / "summary.json");
      if (!text.empty()) {
        try {
          const auto s = nlohmann::json::parse(text);
          if (s.value("complete", false)) {
            c.status = "reused";
            fill_result(c, s);
            continue;
          }
        } catch (const nlohmann::json::exception&) {
        }
      }
    }
    write_file_atomic(scenario_path, c.scenario_toml);
    RunJob job;
    job.out_dir = c.run_dir;
    // Every case writes a checkpoint (not part of scenario.toml, so --reuse still matches): a case
    // still in contact at its end time can be carried on with `weft resume DIR --end-time-us T`,
    // and a later --reuse takes the extended result.
    job.args = {"run", scenario_path, "--out", c.run_dir, "--threads", std::to_string(plan.threads),
                "--set", fmt::format("output.checkpoint_interval_us={}", kValidationCheckpointUs)};
    jobs.push_back(std::move(job));
    job_case.push_back(i);
  }
  if (!quiet) {
    for (const auto& c : cases) {
      if (c.status == "not_available")
        fmt::print(stderr, "weft validate: {} not available: {}\n", c.id, c.message);
      if (c.status == "reused") fmt::print(stderr, "weft validate: {} reused from {}\n", c.id, c.run_dir);
    }
    if (!jobs.empty())
      fmt::print(stderr, "weft validate: running {} case{}, {} at a time with {} thread{} each\n", jobs.size(),
                 jobs.size() == 1 ? "" : "s", plan.jobs, plan.threads, plan.threads == 1 ? "" : "s");
  }
  std::size_t done = 0;
  const auto on_start = [&](const RunJob& j) {
    if (!quiet) fmt::print(stderr, "weft validate: started {}\n", j.out_dir);
  };
  const auto on_done = [&](const RunJob& j) {
    ++done;
    if (quiet) return;
    if (j.exit_code == 0 && j.summary.is_object())
      fmt::print(stderr, "weft validate: [{}/{}] {}: {} at {:.0f} m/s -> {:.1f} m/s ({} particles, {:.1f} s)\n", done,
                 jobs.size(), j.out_dir, j.summary.value("outcome", "?"), j.summary.value("impact_velocity_m_s", 0.0),
                 j.summary.value("residual_velocity_m_s", 0.0), j.summary.value("particles", 0L), j.wall_seconds);
    else
      fmt::print(stderr, "weft validate: [{}/{}] {}: failed ({})\n", done, jobs.size(), j.out_dir, j.message);
  };
  run_jobs(exe, jobs, plan, on_start, on_done);
  if (extend_until_us > 0) {
    // Cases still in contact, run now or reused, are carried on until decided (or the limit).
    for (std::size_t i = 0; i < cases.size(); ++i) {
      if (cases[i].status != "reused" || cases[i].outcome != "in_contact_at_end") continue;
      RunJob j;
      j.out_dir = cases[i].run_dir;
      j.exit_code = 0;
      j.summary = nlohmann::json::parse(read_text(fs::path(j.out_dir) / "summary.json"));
      j.wall_seconds = cases[i].wall_seconds;
      jobs.push_back(std::move(j));
      job_case.push_back(i);
    }
    carry_on_undecided(exe, jobs, kValidationExtendUs, extend_until_us, plan, [&](std::size_t count, double end) {
      if (!quiet) fmt::print(stderr, "weft validate: {} case{} still in contact: carried on to {:.0f} us\n", count,
                             count == 1 ? "" : "s", end);
    });
  }
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    ValidationCase& c = cases[job_case[k]];
    const RunJob& j = jobs[k];
    if (j.exit_code == 0 && j.summary.is_object()) {
      c.status = "done";
      fill_result(c, j.summary);
    } else {
      c.status = "failed";
      c.message = j.message;
      c.wall_seconds = j.summary.is_object() ? j.summary.value("wall_seconds", j.wall_seconds) : j.wall_seconds;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Errors, plot data, plots
// ---------------------------------------------------------------------------------------------

std::vector<SuiteErrors> suite_errors(const ReferenceData& data, const std::vector<ValidationCase>& cases) {
  std::vector<SuiteErrors> out;
  for (const char* suite : {"fsp", "al_cylinder"}) {
    SuiteErrors e;
    e.suite = suite;
    e.versus = std::string(suite) == "fsp" ? "correlation" : "experiment";
    double sw = 0, sp = 0, swp = 0;
    for (const auto& c : cases) {
      if (c.suite != suite) continue;
      ++e.cases;
      if (c.has_weft_result() || c.status == "failed") ++e.run;
      if (!c.decided() || !std::isfinite(c.vr_target_m_s())) continue;
      ++e.decided;
      sw += std::abs(c.vr_weft_m_s - c.vr_target_m_s());
      sp += std::abs(c.vr_paper_sim_m_s - c.vr_target_m_s());
      swp += std::abs(c.vr_weft_m_s - c.vr_paper_sim_m_s);
    }
    if (e.cases == 0) continue;
    if (e.decided > 0) {
      e.weft_mae_m_s = sw / e.decided;
      e.paper_mae_m_s = sp / e.decided;
      e.weft_vs_paper_mae_m_s = swp / e.decided;
    }
    double sa = 0;
    if (e.suite == "fsp") {
      for (const auto& r : data.fsp_paper) {
        const auto& p = data.fsp_correlation.at(r.layers);
        sa += std::abs(r.vr_paper_sim_m_s - correlation_vr(r.vi_m_s, p.v0_m_s, p.alpha_m_s, p.beta));
        ++e.paper_all;
      }
    } else {
      for (const auto& r : data.al_cylinder) {
        sa += std::abs(r.vr_paper_sim_m_s - r.vr_exp_m_s);
        ++e.paper_all;
      }
    }
    if (e.paper_all > 0) e.paper_mae_all_m_s = sa / e.paper_all;
    out.push_back(e);
  }
  return out;
}

nlohmann::json plot_data(const ReferenceData& data, const std::vector<ValidationCase>& cases) {
  using nlohmann::json;
  const auto weft_point = [](const ValidationCase& c) {
    return json{{"layers", c.layers}, {"vi_m_s", c.vi_m_s}, {"vr_m_s", num_or_null(c.vr_weft_m_s)},
                {"outcome", c.outcome}, {"id", c.id}};
  };
  json fsp = json::object();
  std::set<int> fsp_layers;
  for (const auto& c : cases)
    if (c.suite == "fsp") fsp_layers.insert(c.layers);
  for (int layers : fsp_layers) {
    json g;
    g["layers"] = layers;
    g["experiment"] = json::array();
    for (const auto& p : data.fsp_experiments)
      if (p.layers == layers) g["experiment"].push_back({p.vi_m_s, p.vr_m_s});
    g["reference_simulation"] = json::array();
    double vmax = 0;
    for (const auto& r : data.fsp_paper)
      if (r.layers == layers) {
        g["reference_simulation"].push_back({r.vi_m_s, r.vr_paper_sim_m_s});
        vmax = std::max(vmax, r.vi_m_s);
      }
    for (const auto& p : data.fsp_experiments)
      if (p.layers == layers) vmax = std::max(vmax, p.vi_m_s);
    if (auto it = data.fsp_correlation.find(layers); it != data.fsp_correlation.end()) {
      const auto& p = it->second;
      json curve = json::array();
      const double hi = 1.1 * vmax;
      for (int k = 0; k <= 200; ++k) {
        const double v = hi * k / 200.0;
        curve.push_back({v, correlation_vr(v, p.v0_m_s, p.alpha_m_s, p.beta)});
      }
      g["correlation"] = {{"v0_m_s", p.v0_m_s}, {"alpha_m_s", p.alpha_m_s}, {"beta", p.beta},
                          {"v50_m_s", p.v50_m_s}, {"curve", curve}};
    }
    g["weft"] = json::array();
    for (const auto& c : cases)
      if (c.suite == "fsp" && c.layers == layers && c.has_weft_result()) g["weft"].push_back(weft_point(c));
    fsp[std::to_string(layers)] = g;
  }
  json al = json::object();
  std::set<std::string> treatments;
  for (const auto& c : cases)
    if (c.suite == "al_cylinder") treatments.insert(c.treatment);
  for (const auto& t : treatments) {
    json g;
    g["treatment"] = t;
    g["experiment"] = json::array();
    g["reference_simulation"] = json::array();
    for (const auto& r : data.al_cylinder)
      if (r.treatment == t) {
        g["experiment"].push_back({r.layers, r.vi_m_s, r.vr_exp_m_s});
        g["reference_simulation"].push_back({r.layers, r.vi_m_s, r.vr_paper_sim_m_s});
      }
    g["weft"] = json::array();
    g["not_available"] = json::array();
    for (const auto& c : cases) {
      if (c.suite != "al_cylinder" || c.treatment != t) continue;
      if (c.has_weft_result()) g["weft"].push_back(weft_point(c));
      else if (c.status == "not_available") g["not_available"].push_back(c.layers);
    }
    al[t] = g;
  }
  return {{"fsp", fsp}, {"al_cylinder", al}};
}

std::string validation_script_dir() {
  if (const char* e = std::getenv("WEFT_VALIDATION_DIR"); e && *e) return e;
  return (fs::path(WEFT_SOURCE_DIR) / "validation").string();
}

std::string find_python_with_matplotlib() {
  std::vector<std::string> candidates;
  if (const char* e = std::getenv("WEFT_PYTHON"); e && *e) candidates.push_back(e);
  else candidates = {"python3", "/usr/bin/python3"};
  for (const auto& py : candidates)
    if (run_process({py, "-c", "import matplotlib"}, "/dev/null") == 0) return py;
  return "";
}

PlotResult make_plots(const nlohmann::json& data, const std::string& out_dir) {
  PlotResult r;
  make_directories(out_dir);
  const std::string data_path = (fs::path(out_dir) / "plot_data.json").string();
  write_file_atomic(data_path, data.dump(1) + "\n");
  const fs::path script = fs::path(validation_script_dir()) / "plot_validation.py";
  if (!fs::exists(script)) {
    r.message = fmt::format("the plot script {} is missing (set WEFT_VALIDATION_DIR to its folder)", script.string());
    return r;
  }
  const std::string py = find_python_with_matplotlib();
  if (py.empty()) {
    r.message = "python3-matplotlib is not installed (no python3 that imports matplotlib; on Debian: "
                "apt-get install python3-matplotlib, or set WEFT_PYTHON), so no plots were made";
    return r;
  }
  const std::string log = (fs::path(out_dir) / "plots.log").string();
  std::error_code ec;
  fs::remove(log, ec);
  const std::string list = (fs::path(out_dir) / "plots.txt").string();
  fs::remove(list, ec);
  const int rc = run_process({py, script.string(), data_path, out_dir, "--list", list}, log);
  std::ifstream in(list);
  std::string line;
  while (std::getline(in, line))
    if (!trim(line).empty()) r.files.push_back(trim(line));
  if (rc != 0) {
    r.message = fmt::format("the plot script failed (exit {}); see {}", rc, log);
    return r;
  }
  r.made = !r.files.empty();
  if (!r.made) r.message = "the plot script made no plots (no case to plot)";
  return r;
}

// ---------------------------------------------------------------------------------------------
// Report
// ---------------------------------------------------------------------------------------------

namespace {
// The report's sections, in order.
std::string report_header(const ReferenceData& data, const std::vector<ValidationCase>& cases,
                          const ReportInfo& info) {
  std::string md;
  const auto add = [&](const std::string& s) { md += s; };
  add("# weft validation report\n\n");
  add(fmt::format("Command: `{}`  \n", info.command));
  add(fmt::format("Reference data: `{}`  \n", data.dir));
  add(fmt::format("Total wall time: {} on {} core{} ({} simulation{} at a time, {} thread{} each)",
                  hms(info.total_wall_seconds), info.cores, info.cores == 1 ? "" : "s", info.plan.jobs,
                  info.plan.jobs == 1 ? "" : "s", info.plan.threads, info.plan.threads == 1 ? "" : "s"));
  {  // runs taken from an earlier invocation (--reuse) cost nothing now: say what they cost then
    int reused = 0;
    double reused_wall = 0;
    for (const auto& c : cases)
      if (c.status == "reused") { ++reused; reused_wall += c.wall_seconds; }
    if (reused > 0)
      add(fmt::format("; {} case{} reused from earlier runs (`--reuse`), whose own wall times add up to {}",
                      reused, reused == 1 ? "" : "s", hms(reused_wall)));
  }
  add("\n\n");

  return md;
}

std::string report_resolution(const std::vector<ValidationCase>& cases, const ReportInfo& info) {
  std::string md;
  const auto add = [&](const std::string& s) { md += s; };
  add("## Resolution\n\n");
  add(fmt::format("Resolution **{}**. ", info.resolution.name));
  // fabric.yarn_scale changes the resolution, not the physics: stated as such.
  std::string yarn_scale;
  std::vector<std::string> physics_overrides;
  for (const auto& o : info.overrides) {
    const auto eq = o.find('=');
    const std::string key = o.substr(0, eq);
    if (key == "fabric.yarn_scale" && eq != std::string::npos) yarn_scale = o.substr(eq + 1);
    else physics_overrides.push_back(o);
  }
  if (yarn_scale.empty() || yarn_scale == "1") {
    add("Every case runs the fabric at the reference resolution of section 4.2 (particles 2 l1 apart along each "
        "chain, two chains per yarn, every layer modelled; `multilayer_as_one` = 1) on the full fixture of the "
        "experiment (FSP: 5.08 cm wide strip, 10.16 cm free span; Al cylinder: 10.16 cm wide strip, 20.32 cm free "
        "span), with the default physics. Nothing of the model is coarsened or tuned to these data. ");
  } else {
    add(fmt::format(
        "**Coarse yarns:** every case ran with `--set fabric.yarn_scale={0}`: each yarn is {0} times wider, "
        "thicker and longer between crossings than the reference's (section 4.2), with the same areal density and "
        "the same material laws, so the fabric has about {0}^2 times fewer particles and a {0} times longer time "
        "step (docs/physics.md \"Yarn scale\"). This is a cheaper, lower-fidelity model: measured on the 1-layer "
        "FSP case, coarse yarns fail later and take more of the projectile's energy (docs/analysis.md). Every "
        "layer is modelled on the full fixture of the experiment (FSP: 5.08 cm wide strip, 10.16 cm free span; "
        "Al cylinder: 10.16 cm wide strip, 20.32 cm free span); nothing is tuned to these data. ",
        yarn_scale));
  }
  if (!physics_overrides.empty())
    add(fmt::format("**Not the default physics:** every case ran with `--set {}` (a sensitivity study). ",
                    fmt::join(physics_overrides, "`, `--set ")));
  if (info.resolution.all_fsp_speeds) {
    add("All impact speeds of Table 4.4 are run. ");
  } else {
    std::string sp;
    for (const auto& [l, v] : coarse_fsp_speeds()) {
      std::vector<std::string> s;
      for (double x : v) s.push_back(fmt::format("{:.0f}", x));
      sp += fmt::format("{}{} layer{}: {}", sp.empty() ? "" : "; ", l, l == 1 ? "" : "s", fmt::join(s, ", "));
    }
    add(fmt::format("The coarse resolution runs 3 of Table 4.4's speeds per layer count ({} m/s) instead of all 19, "
                    "and every Al cylinder case (one speed each). ", sp));
  }
  // End times as run (an --end-time-us override replaces the resolution's).
  std::string ends;
  for (const auto& [suite, label, nominal] :
       {std::tuple{"fsp", "FSP", info.resolution.fsp_end_time_us},
        std::tuple{"al_cylinder", "Al cylinder", info.resolution.al_end_time_us}}) {
    std::set<double> used;
    for (const auto& c : cases)
      if (c.suite == suite) used.insert(c.end_time_us);
    if (used.empty()) continue;
    std::vector<std::string> u;
    for (double t : used) u.push_back(fmt::format("{:g}", t));
    ends += fmt::format("{}{} us ({}{})", ends.empty() ? "" : " and ", fmt::join(u, ", "), label,
                        used.size() == 1 && *used.begin() == nominal
                            ? ""
                            : fmt::format("; overridden, the resolution's is {:g} us", nominal));
  }
  add(fmt::format("Runs end at {} unless decided earlier: a run stops once "
                  "the projectile has stopped, or has been clear of the fabric for 5 us after passing it. A run "
                  "still in contact at the end time is listed as `in_contact_at_end` with its velocity then (an "
                  "upper bound of its residual velocity) and left out of the mean errors.\n\n",
                  ends.empty() ? std::string("their end time") : ends));

  return md;
}

std::string report_errors(const std::vector<SuiteErrors>& errors) {
  std::string md;
  const auto add = [&](const std::string& s) { md += s; };
  add("## Errors\n\n");
  if (errors.empty()) add("No case was selected.\n\n");
  else {
    add("Mean absolute residual-velocity error over the cases weft decided (m/s). FSP is compared with the "
        "experimental correlation (eq 2.1 with the parameters of fsp_two_fixed_two_free_fit.csv) at the simulated "
        "speeds, as the reference validated its own simulations; the Al cylinder with the experiment at the same "
        "speed. \"Reference sim\" is the dissertation's own simulation on the same cases, and over its whole table "
        "for context.\n\n");
    add("| suite | compared with | cases selected | run | decided | weft MAE | reference sim MAE (same cases) | weft vs "
        "reference sim | reference sim MAE (whole table) |\n|---|---|---|---|---|---|---|---|---|\n");
    for (const auto& e : errors)
      add(fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} ({} cases) |\n", e.suite, e.versus, e.cases, e.run, e.decided,
                      f1(e.weft_mae_m_s), f1(e.paper_mae_m_s), f1(e.weft_vs_paper_mae_m_s), f1(e.paper_mae_all_m_s),
                      e.paper_all));
    add("\n");
  }

  return md;
}

std::string report_cases(const std::vector<ValidationCase>& cases) {
  std::string md;
  const auto add = [&](const std::string& s) { md += s; };
  add("## Cases\n\n");
  add("Velocities in m/s. `target` is the correlation (FSP) or the experiment (Al cylinder); wall time is the run's "
      "own.\n\n");
  add("| case | layers | fabric | Vi | target | reference sim | weft Vr | weft - target | outcome | particles | "
      "simulated | wall time | threads |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& c : cases) {
    std::string outcome = c.outcome, vr = f1(c.vr_weft_m_s), diff = "-";
    if (c.status == "not_available") { outcome = "not available"; vr = "-"; }
    else if (c.status == "failed") { outcome = "failed"; vr = "-"; }
    else if (c.status == "pending") { outcome = "not run"; vr = "-"; }
    if (c.decided() && std::isfinite(c.vr_target_m_s())) diff = fmt::format("{:+.1f}", c.vr_weft_m_s - c.vr_target_m_s());
    if (c.has_weft_result() && c.outcome == "in_contact_at_end") vr = "<= " + vr;
    if (c.status == "reused") outcome += " (reused)";
    add(fmt::format("| {} | {} | {} | {:.0f} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", c.id, c.layers,
                    c.treatment, c.vi_m_s, f0(c.vr_target_m_s()), f0(c.vr_paper_sim_m_s), vr, diff, outcome,
                    c.particles > 0 ? std::to_string(c.particles) : "-",
                    c.simulated_us > 0 ? fmt::format("{:.1f} us", c.simulated_us) : "-",
                    c.has_weft_result() || c.status == "failed" ? hms(c.wall_seconds) : "-",
                    c.threads > 0 ? std::to_string(c.threads) : "-"));
  }
  add("\n");
  std::vector<std::string> notes;
  for (const auto& c : cases) {
    if (c.status == "not_available") notes.push_back(fmt::format("`{}` not available: {}", c.id, c.message));
    if (c.has_weft_result() && c.outcome == "in_contact_at_end")
      notes.push_back(fmt::format("`{}` was still in contact at {:.1f} us, at {:.1f} m/s, with {} fabric particle{} "
                                  "failed; a longer end time (`--end-time-us`, or `--extend-until-us` to carry it "
                                  "on) would decide it",
                                  c.id, c.simulated_us, c.vr_weft_m_s, c.failed_particles,
                                  c.failed_particles == 1 ? "" : "s"));
    if (c.status == "failed") notes.push_back(fmt::format("`{}` failed: {} (see `{}/run.log`)", c.id, c.message, c.run_dir));
  }
  double max_table_diff = 0;
  bool any_fsp = false;
  for (const auto& c : cases)
    if (c.suite == "fsp") {
      any_fsp = true;
      max_table_diff = std::max(max_table_diff, std::abs(c.vr_correlation_m_s - c.vr_correlation_table_m_s));
    }
  if (any_fsp)
    notes.push_back(fmt::format("The correlation values used are eq 2.1 evaluated with the fitted parameters; they "
                                "differ from the values printed in Table 4.4 by at most {:.1f} m/s on these cases.",
                                max_table_diff));
  if (!notes.empty()) {
    add("Notes:\n\n");
    for (const auto& n : notes) add("- " + n + "\n");
    add("\n");
  }

  return md;
}

std::string report_plots(const PlotResult& plots) {
  std::string md;
  const auto add = [&](const std::string& s) { md += s; };
  add("## Plots\n\n");
  if (plots.made) {
    add("Residual vs impact velocity per FSP layer count (as the reference's Figures 4.5-4.7: experiments, "
        "correlation curve, reference simulation, weft) and residual velocity and energy fraction vs layers for "
        "the Al cylinder (as Figures 5.2-5.3):\n\n");
    for (const auto& f : plots.files) {
      const std::string name = fs::path(f).filename().string();
      add(fmt::format("![{}]({})\n\n", name, name));
    }
  } else {
    add(fmt::format("**No plots:** {}.\n\n", plots.message));
  }
  return md;
}

}  // namespace

std::string report_markdown(const ReferenceData& data, const std::vector<ValidationCase>& cases,
                            const std::vector<SuiteErrors>& errors, const PlotResult& plots, const ReportInfo& info) {
  return report_header(data, cases, info) + report_resolution(cases, info) + report_errors(errors) +
         report_cases(cases) + report_plots(plots);
}

nlohmann::json to_json(const ValidationCase& c) {
  return {{"suite", c.suite},
          {"id", c.id},
          {"layers", c.layers},
          {"treatment", c.treatment},
          {"vi_m_s", c.vi_m_s},
          {"test", c.test},
          {"vr_exp_m_s", num_or_null(c.vr_exp_m_s)},
          {"vr_correlation_m_s", num_or_null(c.vr_correlation_m_s)},
          {"vr_paper_sim_m_s", num_or_null(c.vr_paper_sim_m_s)},
          {"end_time_us", c.end_time_us},
          {"status", c.status},
          {"outcome", c.outcome},
          {"vr_weft_m_s", num_or_null(c.vr_weft_m_s)},
          {"wall_seconds", c.wall_seconds},
          {"simulated_us", c.simulated_us},
          {"particles", c.particles},
          {"steps", c.steps},
          {"failed_particles", c.failed_particles},
          {"threads", c.threads},
          {"run_dir", c.run_dir},
          {"message", c.message}};
}

}  // namespace weft::analysis
