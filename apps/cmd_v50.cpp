// weft v50: the ballistic limit of a scenario by runs (interface.md, docs/analysis.md).
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>

#include "analysis/ballistic_limit.hpp"
#include "analysis/run_jobs.hpp"
#include "analysis/sweep.hpp"
#include "commands.hpp"
#include "io/output_files.hpp"
#include "io/scenario.hpp"

namespace weft::cli {

using nlohmann::json;

namespace {
struct Opts {
  std::string path, out;
  std::vector<std::string> sets;
  double low = 0, high = 0, resolution = 10, v0 = -1;
  int max_runs = 30, threads = 0, replicas = 1;
  double extend_until_us = 0;
  bool json = false, quiet = false;
};

std::string fmt_or_dash(double x, const char* spec = "{:.1f}") {
  return std::isfinite(x) ? fmt::format(fmt::runtime(spec), x) : std::string("-");
}

// "[low, high]", "<= high", ">= low" or "open".
std::string interval_text(double low, double high) {
  if (std::isfinite(low) && std::isfinite(high)) return fmt::format("[{:.1f}, {:.1f}]", low, high);
  if (std::isfinite(high)) return fmt::format("<= {:.1f}", high);
  if (std::isfinite(low)) return fmt::format(">= {:.1f}", low);
  return "open";
}

// The text report: every run, the speeds' perforation fractions (replicas), how the search ended,
// and the three V50 estimates.
void print_report(const analysis::BallisticLimitResult& res, const std::vector<analysis::SweepRow>& rows,
                  int replicas, const std::string& out) {
  fmt::print("{:>4} {:<10} {:>9} {:>9} {:<18} {:>8}\n", "run", "phase", "Vi m/s", "Vr m/s", "outcome", "wall s");
  for (std::size_t i = 0; i < rows.size(); ++i)
    fmt::print("{:>4} {:<10} {:>9.2f} {:>9} {:<18} {:>8.1f}\n", i + 1, res.runs[i].phase, rows[i].vi_m_s,
               fmt_or_dash(rows[i].vr_m_s), rows[i].outcome, rows[i].wall_seconds);
  if (replicas > 1) {
    fmt::print("{:>9} {:>8} {:>12} {:>11}\n", "Vi m/s", "decided", "perforations", "P(perf)");
    for (const auto& sp : res.speeds)
      fmt::print("{:>9.2f} {:>8} {:>12} {:>11}\n", sp.vi_m_s, sp.decided, sp.perforations,
                 fmt_or_dash(sp.probability, "{:.2f}"));
  }
  fmt::print("search: {}\n", res.status);
  if (!rows.empty() && rows.back().outcome == "in_contact_at_end")
    fmt::print("hint: the last run was still in contact at its end time (see {}/history.csv); a longer "
               "--set run.end_time_us=... lets it decide\n", rows.back().run_dir);
  if (res.bracketed)
    fmt::print("V50 (bisection) = {:.1f} +/- {:.1f} m/s: stopped at {:.1f}, perforated at {:.1f} m/s "
               "(resolution {:.1f} m/s{})\n",
               res.v50_m_s, res.half_width_m_s, res.stopped_m_s, res.perforated_m_s, res.resolution_m_s,
               res.converged ? "" : ", NOT reached");
  else
    fmt::print("V50 (bisection): not bracketed\n");
  if (res.fit)
    fmt::print("V50 (eq 2.1 fit) = {} m/s, 95 % interval {} (V0 {:.1f}, alpha {:.2f} m/s, beta {:.3f}, rms {:.2f} "
               "m/s; {})\n",
               res.fit->interval.determined ? fmt_or_dash(res.fit->v50_m_s) : "-",
               interval_text(res.fit->interval.low, res.fit->interval.high), res.fit->v0_m_s, res.fit->alpha_m_s,
               res.fit->beta, res.fit->rms_m_s, res.fit_note);
  else
    fmt::print("V50 (eq 2.1 fit): none ({})\n", res.fit_note);
  if (res.outcome_fit) {
    const auto& of = *res.outcome_fit;
    std::string speeds;
    for (const auto& e : of.speeds)
      speeds += fmt::format("{}V{:.0f} = {} {}", speeds.empty() ? "" : ", ", 100 * e.probability,
                            fmt_or_dash(e.v_m_s), interval_text(e.low, e.high));
    fmt::print("perforation probability (logit, 95 % intervals): {} m/s ({})\n", speeds, of.note);
  }
  fmt::print("runs in {}/ (v50.json, v50_runs.csv)\n", out);
}

int cmd_v50(const Opts& o) {
  const Scenario base = scenario_from_file(o.path, o.sets);  // bad input: exit 2 before any run
  if (o.replicas > 1 && base.physics.strength_scatter == "none")
    throw InputError(fmt::format("--replicas {} needs strength scatter: every replica of a deterministic run is the "
                                 "same (--set physics.strength_scatter=weibull)", o.replicas));
  if (o.extend_until_us > 0 && !(o.extend_until_us > base.run.end_time_us))
    throw InputError(fmt::format("--extend-until-us {} must be later than the scenario's end time, {} us",
                                 o.extend_until_us, base.run.end_time_us));
  const std::string out = o.out.empty() ? "runs/" + base.name + "_v50" : o.out;
  const std::string exe = analysis::self_executable();
  // A speed's replicas side by side: as many as the cores hold at the threads each takes.
  const int cores = analysis::available_cores();
  const analysis::JobPlan plan =
      o.threads > 0 ? analysis::plan_jobs(o.replicas, cores, std::max(1, cores / o.threads), o.threads)
                    : analysis::plan_jobs(o.replicas, cores);
  const int threads = plan.threads;

  analysis::BallisticLimitOptions lo;
  if (o.low > 0) lo.low = o.low;
  if (o.high > 0) lo.high = o.high;
  lo.start_m_s = base.projectile.velocity_m_s;
  lo.resolution_m_s = o.resolution;
  lo.max_runs = o.max_runs;
  lo.replicas = o.replicas;
  if (o.v0 >= 0) lo.v0_m_s = o.v0;

  // One speed: its replicas side by side, replica k with strength seed (the scenario's) + k.
  std::vector<analysis::SweepRow> rows;
  const auto residuals = [&](double vi) -> std::vector<double> {
    std::vector<std::string> sets = o.sets;
    sets.push_back(fmt::format("projectile.velocity_m_s={:.17g}", vi));
    scenario_from_file(o.path, sets);  // the speed itself may be out of range: exit 2
    std::vector<analysis::RunJob> jobs(static_cast<std::size_t>(o.replicas));
    for (int k = 0; k < o.replicas; ++k) {
      auto& job = jobs[static_cast<std::size_t>(k)];
      job.out_dir = out + "/" + analysis::speed_label(vi) + (o.replicas > 1 ? fmt::format("_r{}", k) : "");
      job.args = {"run", o.path, "--out", job.out_dir, "--threads", std::to_string(threads)};
      for (const auto& s : sets) {
        job.args.push_back("--set");
        job.args.push_back(s);
      }
      if (o.replicas > 1) {
        job.args.push_back("--set");
        job.args.push_back(fmt::format("physics.strength_seed={}", static_cast<long long>(base.physics.strength_seed) + k));
      }
      if (o.extend_until_us > 0) {  // a checkpoint at each multiple of the end time, to carry the run on from
        job.args.push_back("--set");
        job.args.push_back(fmt::format("output.checkpoint_interval_us={:.17g}", base.run.end_time_us));
      }
    }
    if (!o.quiet)
      fmt::print(stderr, "weft v50: speed {} at {:.2f} m/s ({}{})\n", rows.size() / o.replicas + 1, vi,
                 jobs[0].out_dir, o.replicas > 1 ? fmt::format(", {} replicas", o.replicas) : "");
    analysis::run_jobs(exe, jobs, plan);
    if (o.extend_until_us > 0)  // one end time further at a time (each run checkpoints at its multiples)
      analysis::carry_on_undecided(exe, jobs, base.run.end_time_us, o.extend_until_us, plan,
                                   [&](std::size_t count, double end) {
                                     if (!o.quiet)
                                       fmt::print(stderr, "weft v50:   {} still in contact: carried on to {:.1f} us\n",
                                                  count, end);
                                   });
    std::vector<double> vr;
    for (const auto& job : jobs) {
      rows.push_back(analysis::sweep_row(job, vi, base.fabric.layers));
      const auto& r = rows.back();
      if (!o.quiet)
        fmt::print(stderr, "weft v50:   -> {} {} ({:.1f} s)\n", r.outcome,
                   r.failed() ? r.message : fmt::format("{:.1f} m/s", r.vr_m_s), r.wall_seconds);
      if (r.outcome == "stopped") vr.push_back(0.0);
      else if (r.outcome == "perforated") vr.push_back(std::max(r.vr_m_s, std::numeric_limits<double>::min()));
      else vr.push_back(std::numeric_limits<double>::quiet_NaN());  // failed or still in contact: undecided
    }
    return vr;
  };

  analysis::BallisticLimitResult res;
  try {
    res = analysis::find_ballistic_limit(residuals, lo);  // checks the options before any run
  } catch (const analysis::InputError& e) {
    throw InputError(e.what());
  }
  make_directories(out);
  analysis::write_sweep_csv(out + "/v50_runs.csv", rows);
  json j = analysis::to_json(res);
  j["scenario"] = o.path;
  j["out_dir"] = out;
  j["threads"] = threads;
  json runs = json::array();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    json r = analysis::to_json(rows[i]);
    r["phase"] = res.runs[i].phase;
    r["replica"] = res.runs[i].replica;
    runs.push_back(r);
  }
  j["runs"] = runs;
  write_file_atomic(out + "/v50.json", j.dump(2) + "\n");

  if (o.json) std::cout << j.dump(2) << "\n";
  else print_report(res, rows, o.replicas, out);
  return res.converged ? 0 : 1;
}
}  // namespace

Registered register_v50(CLI::App& app) {
  auto* c = app.add_subcommand("v50", "find the ballistic limit by runs: bracket, bisection, and an eq 2.1 fit");
  auto o = std::make_shared<Opts>();
  c->add_option("scenario", o->path, "scenario TOML file (its projectile.velocity_m_s is the first speed tried)")
      ->required();
  c->add_option("--low", o->low, "first speed to try, expected to stop (m/s)")->check(CLI::PositiveNumber);
  c->add_option("--high", o->high, "first speed to try, expected to perforate (m/s)")->check(CLI::PositiveNumber);
  c->add_option("--resolution", o->resolution, "stop when the bracket is at most this wide (m/s, default 10)")
      ->check(CLI::PositiveNumber);
  c->add_option("--max-runs", o->max_runs, "most speeds tried (default 30; each speed is --replicas runs)")
      ->check(CLI::Range(2, 1000));
  c->add_option("--extend-until-us", o->extend_until_us,
                 "carry runs still in contact at their end time on (weft resume), one end time more at a time, "
                 "until decided or this time (us; default: not carried on)")
      ->check(CLI::PositiveNumber);
  c->add_option("--replicas", o->replicas, "runs per speed, each with its own strength draw (strength seed + k; "
                                           "needs physics.strength_scatter = \"weibull\"; default 1)")
      ->check(CLI::Range(1, 1000));
  c->add_option("--v0", o->v0, "hold V0 of eq 2.1 at this value in the fit (m/s; default: fitted with >= 4 "
                               "perforations, else 0)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--out", o->out, "output folder (default runs/<scenario name>_v50); runs go in DIR/v_<speed>");
  c->add_option("--threads", o->threads, "OpenMP threads per run (default all cores)")->check(thread_count(1));
  c->add_option("--set", o->sets, "override a scenario value, table.key=value")->take_all();
  c->add_flag("--json", o->json, "print the result as JSON");
  c->add_flag("--quiet", o->quiet, "no progress on stderr");
  return {c, [=] { return cmd_v50(*o); }};
}

}  // namespace weft::cli
