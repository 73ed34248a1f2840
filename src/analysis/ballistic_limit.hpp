#pragma once
// Ballistic limit (V50) by runs: bracket, then bisection, plus a least-squares fit of the
// residual-velocity correlation (eq 2.1) to every decided run.
//
// The simulation is abstracted as a callable `double residual(double vi)`:
//   * a value > 0 is the residual velocity of a perforation (m/s),
//   * 0 means the projectile was stopped (or rebounded),
//   * NaN means the run gave no decision (it failed, or the projectile was still in contact
//     at the end time); the search then stops and reports how far it got.
// So the search can be tested on a fast synthetic model (eq 2.1 with known parameters, a step)
// and driven by real runs in `weft v50` (apps/cmd_v50.cpp).
//
// Method (docs/analysis.md):
//  1. Bracket. Run the start speed(s). While no run has stopped, try the lowest perforating speed
//     divided by `growth`; while no run has perforated, try the highest stopping speed times
//     `growth`. With both `low` and `high` given both are run first.
//  2. Bisection. While (lowest perforating speed) - (highest stopping speed) > resolution, run the
//     midpoint. The ballistic limit lies in that bracket; its midpoint is reported as V50 with
//     half the bracket as its resolution. (For a deterministic model the limit is a sharp
//     threshold; the "50 %" of V50 refers to the experimental scatter that a simulation lacks.)
//  3. Fit. Eq 2.1 by constrained least squares (fit_constrained) to all decided runs,
//     perforations with their Vr and stops as Vr = 0, V50 held in the bracket. Its V50 (eq 2.6)
//     comes with a 95 % profile-likelihood interval (and a standard error where the data
//     determine one). Runs concentrated near the limit determine alpha and beta poorly; the
//     bisection bracket is the primary answer.
//  4. Outcomes. The perforation probability against speed (fit_outcomes) from the runs'
//     outcomes: V10, V50 and V90 with 95 % intervals. A deterministic simulation separates its
//     outcomes (every stop below every perforation), so the three share the bracket's middle
//     and their intervals say how far the runs rule a spread out.
//
// Replicas. With strength scatter (physics.strength_scatter) the outcome at a speed is a chance:
// `replicas` = N runs it N times (N seeds), and the speed counts, for steps 1-2, as a perforation
// where at least half of them perforated, as a stop where fewer did. Its perforation fraction is
// reported per speed, and the outcome fit of step 4 takes every replica as one shot, so V10, V50
// and V90 then come from overlapping outcomes with finite intervals.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/outcome_fit.hpp"
#include "analysis/residual_velocity_fit.hpp"

namespace weft::analysis {

struct BallisticLimitOptions {
  std::optional<double> low;   // m/s: first speed to try (expected to stop), if given
  std::optional<double> high;  // m/s: first speed to try (expected to perforate), if given
  double start_m_s = 300;      // used when neither low nor high is given
  double resolution_m_s = 10;  // bisection stops when the bracket is at most this wide
  double growth = 1.5;         // factor by which the bracketing phase expands (> 1)
  double min_speed_m_s = 1;    // the bracketing phase gives up below this speed ...
  double max_speed_m_s = 5000; // ... or above this one
  int max_runs = 30;           // total runs allowed (bracketing and bisection together)
  std::optional<double> v0_m_s;  // V0 of eq 2.1 held fixed in the fit; unset: free V0 with >= 4
                                 // decided runs (and >= 2 perforations), else V0 = 0
  int replicas = 1;              // runs per speed (each with its own strength draw), >= 1
};

struct LimitRun {
  int index = 0;            // order in which the run was made (0-based)
  std::string phase;        // "bracket" or "bisection"
  int replica = 0;          // which of the speed's replicas (0-based)
  double vi_m_s = 0;
  double vr_m_s = 0;        // NaN when undecided
  bool decided = false;
  bool perforated = false;  // decided && vr > 0
};

// One speed's replicas together.
struct LimitSpeed {
  double vi_m_s = 0;
  int replicas = 0, decided = 0, perforations = 0;
  double probability = 0;   // perforations / decided (NaN when none decided)
  bool perforated = false;  // the speed's side in the search: probability >= 1/2
};

struct BallisticLimitResult {
  std::vector<LimitRun> runs;
  std::vector<LimitSpeed> speeds;  // in the order tried
  bool bracketed = false;   // a stop and a perforation were found
  bool converged = false;   // bracketed and the bracket is at most the resolution wide
  double stopped_m_s = 0;     // highest impact speed that stopped (valid when bracketed)
  double perforated_m_s = 0;  // lowest impact speed that perforated (valid when bracketed)
  double resolution_m_s = 0;  // as requested
  double v50_m_s = 0;         // midpoint of the bracket
  double half_width_m_s = 0;  // half the bracket width: the bisection's uncertainty
  std::string status;         // one sentence: how the search ended
  std::optional<CorrelationFit> fit;  // eq 2.1 fit of all decided runs, when one was possible
  std::string fit_note;               // why there is no fit, or caveats on it
  std::optional<OutcomeFit> outcome_fit;  // perforation probability (logit) of the decided runs
};

// Runs the search. Throws InputError for inconsistent options (resolution <= 0, growth <= 1,
// low >= high, speeds outside [min, max], max_runs < 2). Exceptions thrown by `residual`
// propagate.
BallisticLimitResult find_ballistic_limit(const std::function<double(double)>& residual,
                                          const BallisticLimitOptions& options);
// The same with replicas: `residuals(vi)` runs options.replicas runs at vi and returns their
// residual velocities (each as above), in replica order.
BallisticLimitResult find_ballistic_limit(const std::function<std::vector<double>(double)>& residuals,
                                          const BallisticLimitOptions& options);

// Fits eq 2.1 to decided runs (perforations with their Vr, stops as 0), as step 3 above. Returns
// nullopt, with the reason in `note`, when there is nothing to fit (no decided run, or no
// perforation).
std::optional<CorrelationFit> fit_limit_runs(const std::vector<LimitRun>& runs,
                                             std::optional<double> v0_m_s, std::string& note);

// The logit (or probit) outcome fit of the decided runs (undecided ones counted as skipped);
// nullopt when no run was decided.
std::optional<OutcomeFit> fit_limit_outcomes(const std::vector<LimitRun>& runs,
                                             const std::string& link = std::string(kLinkLogit));

// JSON: resolution_m_s, bracketed, converged, stopped_m_s, perforated_m_s, bracket_width_m_s,
// v50_bisection_m_s, v50_bisection_half_width_m_s, status, replicas, runs [{index, phase, replica,
// vi_m_s, vr_m_s, decided, perforated}], speeds [{vi_m_s, replicas, decided, perforations,
// probability, perforated}], fit (to_json of the fit, or null), fit_note, outcome_fit (to_json of the
// OutcomeFit, or null). Non-finite numbers are null.
nlohmann::json to_json(const BallisticLimitResult& result);

}  // namespace weft::analysis
