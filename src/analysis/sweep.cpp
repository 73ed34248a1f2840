// `weft sweep`: runs and table (see sweep.hpp).
#include "analysis/sweep.hpp"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "io/output_files.hpp"
#include "io/scenario.hpp"

namespace weft::analysis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}
}  // namespace

std::string speed_label(double v) {
  const double r = std::round(v);
  if (std::abs(v - r) < 1e-9) return fmt::format("v_{}", static_cast<long long>(r));
  return fmt::format("v_{}", fmt::format("{:.6g}", v));
}

std::string sweep_csv(const std::vector<SweepRow>& rows) {
  std::string out = "layers,vi_m_s,vr_m_s,outcome,wall_seconds\n";
  for (const SweepRow& r : rows) {
    if (r.failed()) {
      out += fmt::format("# failed: {},{:.6g},,failed,{:.3f}: {}\n", r.layers, r.vi_m_s, r.wall_seconds,
                         one_line(r.message));
    } else {
      out += fmt::format("{},{:.6g},{:.6g},{},{:.3f}\n", r.layers, r.vi_m_s, r.vr_m_s, r.outcome, r.wall_seconds);
    }
  }
  return out;
}

void write_sweep_csv(const std::string& path, const std::vector<SweepRow>& rows) {
  write_file_atomic(path, sweep_csv(rows));
}

SweepRow sweep_row(const RunJob& job, double vi_m_s, int layers) {
  SweepRow row;
  row.layers = layers;
  row.vi_m_s = vi_m_s;
  row.run_dir = job.out_dir;
  row.exit_code = job.exit_code;
  row.wall_seconds = job.wall_seconds;
  const nlohmann::json& s = job.summary;
  const bool have = s.is_object() && s.contains("residual_velocity_m_s") && s.contains("outcome");
  if (job.exit_code == 0 && have) {
    row.vr_m_s = s["residual_velocity_m_s"].get<double>();
    row.outcome = s["outcome"].get<std::string>();
    if (s.contains("wall_seconds")) row.wall_seconds = s["wall_seconds"].get<double>();
    if (s.contains("layers")) row.layers = s["layers"].get<int>();
  } else {
    row.vr_m_s = kNaN;
    row.outcome = "failed";
    row.message = job.message.empty() ? fmt::format("exit code {}", job.exit_code) : job.message;
    if (job.exit_code == 0) row.message = "the run wrote no readable summary.json";
  }
  return row;
}

nlohmann::json to_json(const SweepRow& r) {
  nlohmann::json j = {{"layers", r.layers},
                      {"vi_m_s", r.vi_m_s},
                      {"vr_m_s", std::isfinite(r.vr_m_s) ? nlohmann::json(r.vr_m_s) : nlohmann::json(nullptr)},
                      {"outcome", r.outcome},
                      {"wall_seconds", r.wall_seconds},
                      {"run_dir", r.run_dir},
                      {"exit_code", r.exit_code}};
  if (!r.message.empty()) j["message"] = r.message;
  return j;
}

std::vector<SweepRow> run_sweep(const std::string& exe, const SweepOptions& o) {
  if (o.velocities_m_s.empty()) throw weft::InputError("sweep: no impact speeds given (--velocities V1,V2,...)");
  if (exe.empty()) throw std::runtime_error("sweep: cannot find the weft executable to run");
  std::vector<int> layers;
  std::vector<RunJob> jobs;
  for (double v : o.velocities_m_s) {
    if (!(std::isfinite(v) && v > 0))
      throw weft::InputError(fmt::format("sweep: impact speed {} m/s must be a number > 0", v));
    std::vector<std::string> sets = o.overrides;
    sets.push_back(fmt::format("projectile.velocity_m_s={:.17g}", v));
    const Scenario s = scenario_from_file(o.scenario_path, sets);  // bad input: exit 2 now
    layers.push_back(s.fabric.layers);
    RunJob job;
    job.out_dir = o.out_dir + "/" + speed_label(v);
    job.args = {"run", o.scenario_path, "--out", job.out_dir, "--threads", std::to_string(o.plan.threads)};
    for (const auto& set : sets) {
      job.args.push_back("--set");
      job.args.push_back(set);
    }
    jobs.push_back(std::move(job));
  }
  make_directories(o.out_dir);

  std::size_t done = 0;
  const auto on_start = [&](const RunJob& j) {
    if (!o.quiet) fmt::print(stderr, "weft sweep: started {}\n", j.out_dir);
  };
  const auto on_done = [&](const RunJob& j) {
    ++done;
    if (o.quiet) return;
    if (j.exit_code == 0 && j.summary.is_object())
      fmt::print(stderr, "weft sweep: [{}/{}] {}: {} at {:.1f} m/s -> {:.1f} m/s, {:.1f} s\n", done, jobs.size(),
                 j.out_dir, j.summary.value("outcome", "?"), j.summary.value("impact_velocity_m_s", 0.0),
                 j.summary.value("residual_velocity_m_s", 0.0), j.wall_seconds);
    else
      fmt::print(stderr, "weft sweep: [{}/{}] {}: failed ({})\n", done, jobs.size(), j.out_dir, j.message);
  };
  run_jobs(exe, jobs, o.plan, on_start, on_done);

  std::vector<SweepRow> rows;
  for (std::size_t i = 0; i < jobs.size(); ++i) rows.push_back(sweep_row(jobs[i], o.velocities_m_s[i], layers[i]));
  write_sweep_csv(o.out_dir + "/sweep.csv", rows);
  return rows;
}

}  // namespace weft::analysis
