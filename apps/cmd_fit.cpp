// weft fit: see interface.md and docs/analysis.md "weft fit".
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "analysis/outcome_fit.hpp"
#include "analysis/residual_velocity_fit.hpp"
#include "commands.hpp"
#include "core/input_error.hpp"

namespace weft::cli {

using nlohmann::json;

namespace {
struct Opts {
  std::string csv, method = "least_squares", model = "eq21", table, vr_column = "vr_m_s", link = "logit";
  double v0 = 0, v50 = 0;
  bool joint = false, outcomes = false, json = false;
};

std::string num(double x, const char* spec = "{:.1f}") {
  return std::isfinite(x) ? fmt::format(fmt::runtime(spec), x) : std::string("-");
}

// "[low, high]", "<= high", ">= low" or "none".
std::string interval_text(double low, double high) {
  if (std::isfinite(low) && std::isfinite(high)) return fmt::format("[{:.1f}, {:.1f}]", low, high);
  if (std::isfinite(high)) return fmt::format("<= {:.1f}", high);
  if (std::isfinite(low)) return fmt::format(">= {:.1f}", low);
  return "none";
}

std::string target(int layers, const std::string& group) {
  return group.empty() ? fmt::format("{} layer{}", layers, layers == 1 ? "" : "s")
                       : fmt::format("{} layer{} ({})", layers, layers == 1 ? "" : "s", group);
}

void print_correlation(const std::vector<analysis::CorrelationFit>& fits) {
  if (!fits.empty() && !fits.front().interval.computed) {  // the reference procedure: V50 prescribed
    fmt::print("{:>6} {:>8} {:>8} {:>10} {:>8} {:>9} {:>8}  method\n", "layers", "group", "V0 m/s", "alpha m/s", "beta",
               "V50 m/s", "rms m/s");
    for (const auto& f : fits)
      fmt::print("{:>6} {:>8} {:>8.1f} {:>10.2f} {:>8.3f} {:>9.1f} {:>8.2f}  {}\n", f.layers, f.group, f.v0_m_s,
                 f.alpha_m_s, f.beta, f.v50_m_s, f.rms_m_s, f.method);
    return;
  }
  const bool lj = !fits.empty() && fits.front().model == analysis::kModelLambertJonas;
  fmt::print("{} fit{}, 95 % profile-likelihood intervals of V50\n",
             lj ? "Lambert-Jonas Vr = a (Vi^p - V50^p)^(1/p)" : "eq 2.1",
             !fits.empty() && fits.front().joint
                 ? fmt::format(" across layer counts (velocities scale as L^{:.3f})", fits.front().joint_exponent)
                 : "");
  fmt::print("{:>6} {:>8} {:>9} {:>20} {:>8}  {}\n", "layers", "group", "V50 m/s", "95 % interval m/s", "rms m/s",
             "parameters");
  for (const auto& f : fits) {
    const auto& iv = f.interval;
    const bool reported = iv.determined && iv.bounds != "none";
    const std::string params =
        lj ? fmt::format("a {}, p {}", num(f.lj_a, "{:.3f}"), num(f.lj_p, "{:.3f}"))
           : fmt::format("V0 {}, alpha {}, beta {}", num(f.v0_m_s), num(f.alpha_m_s, "{:.2f}"), num(f.beta, "{:.3f}"));
    fmt::print("{:>6} {:>8} {:>9} {:>20} {:>8}  {}\n", f.layers, f.group, reported ? num(f.v50_m_s) : "-",
               interval_text(iv.low, iv.high), num(f.rms_m_s, "{:.2f}"), params);
  }
  for (const auto& f : fits) fmt::print("{}: {}\n", target(f.layers, f.group), f.interval.note);
}

void print_outcomes(const std::vector<analysis::OutcomeFit>& fits) {
  if (fits.empty()) return;
  fmt::print("perforation probability P = F((v - V50) / s), F {}, 95 % profile-likelihood intervals\n",
             fits.front().link == analysis::kLinkProbit ? "normal (probit)" : "logistic (logit)");
  fmt::print("{:>6} {:>8} {:>5} {:>5} {:>9} {:>20} {:>9} {:>20} {:>9} {:>20}\n", "layers", "group", "shots", "perf",
             "V10 m/s", "95 % interval", "V50 m/s", "95 % interval", "V90 m/s", "95 % interval");
  for (const auto& f : fits) {
    fmt::print("{:>6} {:>8} {:>5} {:>5}", f.layers, f.group, f.shots, f.perforations);
    for (const auto& e : f.speeds) fmt::print(" {:>9} {:>20}", num(e.v_m_s), interval_text(e.low, e.high));
    fmt::print("\n");
  }
  for (const auto& f : fits)
    fmt::print("{}: {}{}\n", target(f.layers, f.group), f.note,
               f.skipped > 0 ? fmt::format(" ({} undecided row{} skipped)", f.skipped, f.skipped == 1 ? "" : "s") : "");
}

int cmd_fit(const Opts& o) {
  try {
    if (o.outcomes) {
      if (o.joint || o.model != analysis::kModelEq21 || o.method != analysis::kMethodLeastSquares || o.v0 > 0 ||
          o.v50 > 0 || !o.table.empty())
        throw analysis::InputError("--outcomes fits the perforation probability alone; --method, --model, --joint, "
                                   "--v0, --v50 and --v0-v50 belong to the residual-velocity fits.");
      const auto shots = analysis::read_outcome_csv(o.csv, o.vr_column);
      const auto fits = analysis::fit_outcomes_all(shots, o.link);
      if (o.json) {
        json arr = json::array();
        for (const auto& f : fits) arr.push_back(analysis::to_json(f));
        std::cout << arr.dump(2) << "\n";
      } else {
        print_outcomes(fits);
      }
      return 0;
    }
    const auto points = analysis::read_impact_csv(o.csv, o.vr_column);
    std::vector<analysis::CorrelationFit> fits;
    if (o.method == analysis::kMethodReference || !o.table.empty()) {
      if (o.joint || o.model != analysis::kModelEq21)
        throw analysis::InputError("--joint and --model belong to the least-squares fit; the reference procedure and "
                                   "--v0-v50 take eq 2.1 per layer count.");
      if (!o.table.empty()) fits = analysis::fit_all(points, o.method, o.table);
      else fits = analysis::fit_all(points, o.method, o.v0 > 0 ? std::optional<double>(o.v0) : std::nullopt,
                                    o.v50 > 0 ? std::optional<double>(o.v50) : std::nullopt);
    } else {
      analysis::ConstrainedFitOptions fo;
      fo.model = o.model;
      fo.joint = o.joint;
      if (o.v0 > 0) fo.v0 = o.v0;
      fits = analysis::fit_constrained_all(points, fo);
    }
    if (o.json) {
      json arr = json::array();
      for (const auto& f : fits) arr.push_back(analysis::to_json(f));
      std::cout << arr.dump(2) << "\n";
    } else {
      print_correlation(fits);
    }
  } catch (const analysis::InputError& e) {
    throw InputError(e.what());
  }
  return 0;
}
}  // namespace

Registered register_fit(CLI::App& app) {
  auto* c = app.add_subcommand("fit", "fit eq 2.1 (or Lambert-Jonas) to impact data, or a perforation-probability "
                                      "curve to outcomes, with 95 % intervals of V50");
  auto o = std::make_shared<Opts>();
  c->add_option("data", o->csv, "CSV with columns layers,vi_m_s,vr_m_s (or vi_m_s and outcome for --outcomes)")
      ->required();
  c->add_option("--method", o->method, "least_squares (constrained, with intervals) or reference (eqs 2.2-2.6)")
      ->check(CLI::IsMember({"least_squares", "reference"}));
  c->add_option("--model", o->model, "eq21 (default) or lambert_jonas: Vr = a (Vi^p - V50^p)^(1/p)")
      ->check(CLI::IsMember({"eq21", "lambert_jonas"}));
  c->add_flag("--joint", o->joint, "one fit across layer counts: velocities scale as (L/L_min)^n");
  c->add_option("--vr-column", o->vr_column, "the residual-velocity column (default vr_m_s; e.g. vr_exp_m_s)");
  c->add_flag("--outcomes", o->outcomes, "fit the perforation probability against speed (V10, V50, V90)");
  c->add_option("--link", o->link, "with --outcomes: logit (default) or probit")
      ->check(CLI::IsMember({"logit", "probit"}));
  c->add_option("--v0-v50", o->table, "CSV of layers,v0_m_s,v50_m_s (for the reference method)");
  c->add_option("--v0", o->v0, "V0 in m/s (held fixed)")->check(CLI::NonNegativeNumber);
  c->add_option("--v50", o->v50, "V50 in m/s (reference method)")->check(CLI::NonNegativeNumber);
  c->add_flag("--json", o->json, "JSON output");
  return {c, [=] { return cmd_fit(*o); }};
}

}  // namespace weft::cli
