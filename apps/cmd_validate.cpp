// weft validate: the reference's validation cases, compared and reported (interface.md, docs/analysis.md).
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "analysis/run_jobs.hpp"
#include "analysis/validation.hpp"
#include "commands.hpp"
#include "core/input_error.hpp"
#include "io/output_files.hpp"

namespace weft::cli {

using nlohmann::json;

namespace {
struct Opts {
  std::string suite = "all", out = "runs/validate", resolution = "coarse", treatment, data;
  std::vector<int> layers;
  std::vector<double> speeds;
  std::vector<std::string> overrides;
  int max_cases = 0, jobs = 0, threads = 0;
  double end_time_us = 0, extend_until_us = 0;
  bool reuse = false, dry_run = false, quiet = false, json = false, allow_coarse_yarns = false;
  std::string command;
};

std::string f1(double x) { return std::isfinite(x) ? fmt::format("{:.1f}", x) : std::string("-"); }

// Coarse yarns (fabric.yarn_scale > 1) are a cheaper, lower-fidelity model, not the reference's
// resolution: they shift the FSP residual velocities by more than the errors a validation judges
// (docs/analysis.md "Yarn scale, measured"), so a validation runs them only when asked to.
void refuse_coarse_yarns(const Opts& o) {
  if (o.allow_coarse_yarns) return;
  for (const auto& s : o.overrides) {
    const auto eq = s.find('=');
    if (s.substr(0, eq) != "fabric.yarn_scale" || eq == std::string::npos) continue;
    const std::string k = s.substr(eq + 1);
    if (k != "1")
      throw weft::InputError(fmt::format(
          "weft validate: --set fabric.yarn_scale={} runs coarse yarns, which lower the FSP residual velocities "
          "by 7-30 m/s and are not validation (docs/analysis.md \"Yarn scale, measured\"); add "
          "--allow-coarse-yarns to run them anyway",
          k));
  }
}

int cmd_validate(const Opts& o) {
  using namespace analysis;
  std::vector<ValidationCase> cases;
  ReferenceData data;
  ValidationResolution res;
  refuse_coarse_yarns(o);
  try {
    data = load_reference_data(o.data.empty() ? default_reference_data_dir() : o.data);
    res = validation_resolution(o.resolution);
    CaseFilter filter;
    filter.layers = o.layers;
    filter.speeds_m_s = o.speeds;
    filter.treatment = o.treatment;
    filter.max_cases = o.max_cases;
    if (o.end_time_us > 0) filter.end_time_us = o.end_time_us;
    filter.overrides = o.overrides;
    cases = validation_cases(data, o.suite, res, filter);
  } catch (const analysis::InputError& e) {
    throw weft::InputError(e.what());
  }
  if (cases.empty()) throw weft::InputError("weft validate: the filters select no case");

  if (o.dry_run) {
    fmt::print("{:<20} {:>6} {:>6} {:>7} {:>8} {:>9}  resolution {}\n", "case", "layers", "fabric", "Vi m/s",
               "target", "end us", res.name);
    for (const auto& c : cases)
      fmt::print("{:<20} {:>6} {:>6} {:>7.0f} {:>8} {:>9.0f}\n", c.id, c.layers, c.treatment, c.vi_m_s,
                 f1(c.vr_target_m_s()), c.end_time_us);
    return 0;
  }

  const int cores = available_cores();
  int runnable = 0;
  for (const auto& c : cases) runnable += case_available(c) ? 1 : 0;
  const JobPlan plan = plan_jobs(std::max(runnable, 1), cores,
                                 o.jobs > 0 ? std::optional<int>(o.jobs) : std::nullopt,
                                 o.threads > 0 ? std::optional<int>(o.threads) : std::nullopt);
  make_directories(o.out);
  const auto t0 = std::chrono::steady_clock::now();
  run_validation_cases(self_executable(), cases, o.out, plan, o.reuse, o.quiet, o.extend_until_us);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const auto errors = suite_errors(data, cases);
  const PlotResult plots = make_plots(plot_data(data, cases), o.out);
  if (!plots.made && !o.quiet) fmt::print(stderr, "weft validate: no plots: {}\n", plots.message);
  ReportInfo info;
  info.command = o.command;
  info.overrides = o.overrides;
  info.resolution = res;
  info.data_dir = data.dir;
  info.total_wall_seconds = wall;
  info.plan = plan;
  info.cores = cores;
  write_file_atomic(o.out + "/report.md", report_markdown(data, cases, errors, plots, info));
  json jc = json::array();
  for (const auto& c : cases) jc.push_back(to_json(c));
  json je = json::array();
  for (const auto& e : errors)
    je.push_back({{"suite", e.suite}, {"versus", e.versus}, {"cases", e.cases}, {"decided", e.decided},
                  {"weft_mae_m_s", std::isfinite(e.weft_mae_m_s) ? json(e.weft_mae_m_s) : json(nullptr)},
                  {"paper_mae_m_s", std::isfinite(e.paper_mae_m_s) ? json(e.paper_mae_m_s) : json(nullptr)},
                  {"weft_vs_paper_mae_m_s",
                   std::isfinite(e.weft_vs_paper_mae_m_s) ? json(e.weft_vs_paper_mae_m_s) : json(nullptr)},
                  {"paper_mae_all_m_s", std::isfinite(e.paper_mae_all_m_s) ? json(e.paper_mae_all_m_s) : json(nullptr)}});
  json out = {{"resolution", res.name}, {"out_dir", o.out},     {"report", o.out + "/report.md"},
              {"wall_seconds", wall},   {"errors", je},         {"cases", jc},
              {"plots", plots.files},   {"plots_made", plots.made}};
  if (!plots.made) out["plots_message"] = plots.message;
  write_file_atomic(o.out + "/validation.json", out.dump(2) + "\n");

  int failed = 0;
  for (const auto& c : cases) failed += c.status == "failed" ? 1 : 0;
  if (o.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    fmt::print("{:<20} {:>7} {:>7} {:>7} {:>9} {:<20} {:>9}\n", "case", "Vi m/s", "target", "ref sim", "weft Vr",
               "outcome", "wall s");
    for (const auto& c : cases) {
      const std::string outcome = c.status == "done" ? c.outcome
                                  : c.status == "reused" ? c.outcome + " (reused)"
                                                         : c.status;
      fmt::print("{:<20} {:>7.0f} {:>7} {:>7} {:>9} {:<20} {:>9.1f}\n", c.id, c.vi_m_s, f1(c.vr_target_m_s()),
                 f1(c.vr_paper_sim_m_s), c.has_weft_result() ? f1(c.vr_weft_m_s) : "-", outcome, c.wall_seconds);
    }
    for (const auto& e : errors)
      fmt::print("{}: MAE vs {} over {} decided of {} cases: weft {} m/s, reference sim {} m/s (same cases)\n", e.suite,
                 e.versus, e.decided, e.cases, f1(e.weft_mae_m_s), f1(e.paper_mae_m_s));
    fmt::print("report in {}/report.md ({} resolution, {:.1f} s)\n", o.out, res.name, wall);
  }
  return failed > 0 ? 1 : 0;
}
}  // namespace

Registered register_validate(CLI::App& app) {
  auto* c = app.add_subcommand("validate",
                               "run the reference's validation cases and report errors against experiment and the "
                               "reference's simulations");
  auto o = std::make_shared<Opts>();
  c->add_option("suite", o->suite, "fsp, al_cylinder or all (default all)")
      ->check(CLI::IsMember({"fsp", "al_cylinder", "all"}));
  c->add_option("--out", o->out, "output folder (default runs/validate)");
  c->add_option("--resolution", o->resolution, "coarse (default: fewer FSP speeds, shorter end time) or full")
      ->check(CLI::IsMember({"coarse", "full"}));
  c->add_option("--layers", o->layers, "only these layer counts, comma separated")->delimiter(',');
  c->add_option("--speeds", o->speeds, "only these impact speeds (m/s), comma separated")->delimiter(',');
  c->add_option("--treatment", o->treatment, "only neat or stf fabric")->check(CLI::IsMember({"neat", "stf"}));
  c->add_option("--max-cases", o->max_cases, "at most N cases (the first in order)")->check(CLI::PositiveNumber);
  c->add_option("--extend-until-us", o->extend_until_us,
                 "carry cases still in contact at their end time on (weft resume), 50 us at a time, until decided or "
                 "this time (us; default: not carried on)")
      ->check(CLI::PositiveNumber);
  c->add_option("--end-time-us", o->end_time_us, "end time of every run (overrides the resolution's)")
      ->check(CLI::PositiveNumber);
  c->add_option("--jobs", o->jobs, "simulations at once (default: min(cases, cores))")->check(CLI::PositiveNumber);
  c->add_option("--threads", o->threads, "OpenMP threads per simulation (default: cores / jobs)")
      ->check(thread_count(1));
  c->add_option("--data", o->data, "reference data folder (default ../shared/reference/data of the source tree)");
  c->add_option("--set", o->overrides, "override a scenario value in every case (table.key=value; repeatable)");
  c->add_flag("--reuse", o->reuse, "reuse finished runs of the same case and scenario in DIR");
  c->add_flag("--allow-coarse-yarns", o->allow_coarse_yarns,
              "run with --set fabric.yarn_scale=k > 1 (coarse yarns: not validation; the report says so)");
  c->add_flag("--dry-run", o->dry_run, "list the selected cases and exit");
  c->add_flag("--quiet", o->quiet, "no progress on stderr");
  c->add_flag("--json", o->json, "print the results as JSON");
  return {c, [=] {
            // The invocation, for the report (from the parsed options).
            std::string cmd = fmt::format("weft validate {} --out {} --resolution {}", o->suite, o->out, o->resolution);
            if (!o->layers.empty()) cmd += fmt::format(" --layers {}", fmt::join(o->layers, ","));
            if (!o->speeds.empty()) cmd += fmt::format(" --speeds {}", fmt::join(o->speeds, ","));
            if (!o->treatment.empty()) cmd += " --treatment " + o->treatment;
            if (o->max_cases > 0) cmd += fmt::format(" --max-cases {}", o->max_cases);
            if (o->end_time_us > 0) cmd += fmt::format(" --end-time-us {}", o->end_time_us);
            if (o->extend_until_us > 0) cmd += fmt::format(" --extend-until-us {}", o->extend_until_us);
            if (o->jobs > 0) cmd += fmt::format(" --jobs {}", o->jobs);
            if (o->threads > 0) cmd += fmt::format(" --threads {}", o->threads);
            for (const auto& s : o->overrides) cmd += " --set " + s;
            if (o->reuse) cmd += " --reuse";
            o->command = cmd;
            return cmd_validate(*o);
          }};
}

}  // namespace weft::cli
