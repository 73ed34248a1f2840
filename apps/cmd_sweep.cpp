// weft sweep: one scenario at several impact speeds (interface.md, docs/analysis.md).
#include <fmt/format.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "analysis/run_jobs.hpp"
#include "analysis/sweep.hpp"
#include "commands.hpp"
#include "io/scenario.hpp"

namespace weft::cli {

using nlohmann::json;

namespace {
struct Opts {
  std::string path, out;
  std::vector<double> velocities;
  std::vector<std::string> sets;
  int jobs = 0, threads = 0;
  bool json = false, quiet = false;
};

int cmd_sweep(const Opts& o) {
  analysis::SweepOptions so;
  so.scenario_path = o.path;
  so.velocities_m_s = o.velocities;
  so.overrides = o.sets;
  so.quiet = o.quiet;
  if (o.out.empty()) {
    const Scenario s = scenario_from_file(o.path, o.sets);
    so.out_dir = "runs/" + s.name + "_sweep";
  } else {
    so.out_dir = o.out;
  }
  so.plan = analysis::plan_jobs(static_cast<int>(o.velocities.size()), analysis::available_cores(),
                                o.jobs > 0 ? std::optional<int>(o.jobs) : std::nullopt,
                                o.threads > 0 ? std::optional<int>(o.threads) : std::nullopt);
  if (!o.quiet)
    fmt::print(stderr, "weft sweep: {} speeds, {} at a time with {} thread{} each\n", o.velocities.size(),
               so.plan.jobs, so.plan.threads, so.plan.threads == 1 ? "" : "s");
  const auto rows = analysis::run_sweep(analysis::self_executable(), so);

  int failed = 0;
  for (const auto& r : rows) failed += r.failed() ? 1 : 0;
  if (o.json) {
    json arr = json::array();
    for (const auto& r : rows) arr.push_back(analysis::to_json(r));
    std::cout << json{{"scenario", o.path}, {"out_dir", so.out_dir}, {"csv", so.out_dir + "/sweep.csv"},
                      {"jobs", so.plan.jobs}, {"threads_per_job", so.plan.threads}, {"failed", failed},
                      {"runs", arr}}
                     .dump(2)
              << "\n";
  } else {
    fmt::print("{:>6} {:>9} {:>9} {:<18} {:>9}  run\n", "layers", "Vi m/s", "Vr m/s", "outcome", "wall s");
    for (const auto& r : rows) {
      fmt::print("{:>6} {:>9.1f} {:>9} {:<18} {:>9.1f}  {}{}\n", r.layers, r.vi_m_s,
                 r.failed() ? std::string("-") : fmt::format("{:.1f}", r.vr_m_s), r.outcome, r.wall_seconds, r.run_dir,
                 r.failed() ? ": " + r.message : std::string());
    }
    int in_contact = 0;
    for (const auto& r : rows) in_contact += r.outcome == "in_contact_at_end" ? 1 : 0;
    if (in_contact > 0)
      fmt::print("note: {} run{} still in contact at the end time; their Vr is the velocity then, not a residual "
                 "velocity (raise run.end_time_us)\n", in_contact, in_contact == 1 ? " was" : "s were");
    fmt::print("table in {}/sweep.csv\n", so.out_dir);
  }
  // A failed run is recorded, not fatal; the sweep itself failed only if nothing ran.
  return failed == static_cast<int>(rows.size()) ? 1 : 0;
}
}  // namespace

Registered register_sweep(CLI::App& app) {
  auto* c = app.add_subcommand("sweep", "run a scenario at several impact speeds and tabulate the residual velocities");
  auto o = std::make_shared<Opts>();
  c->add_option("scenario", o->path, "scenario TOML file")->required();
  c->add_option("--velocities", o->velocities, "impact speeds in m/s, comma separated")
      ->required()
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  c->add_option("--out", o->out, "output folder (default runs/<scenario name>_sweep); runs go in DIR/v_<speed>");
  c->add_option("--jobs", o->jobs, "simulations at once (default: min(speeds, cores))")->check(CLI::PositiveNumber);
  c->add_option("--threads", o->threads, "OpenMP threads per simulation (default: cores / jobs)")
      ->check(thread_count(1));
  c->add_option("--set", o->sets, "override a scenario value, table.key=value")->take_all();
  c->add_flag("--json", o->json, "print the table as JSON");
  c->add_flag("--quiet", o->quiet, "no progress on stderr");
  return {c, [=] { return cmd_sweep(*o); }};
}

}  // namespace weft::cli
