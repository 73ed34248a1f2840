#pragma once
// The ballistic limit from outcomes: shots recorded as stopped or perforated, as armour
// standards take them (MIL-STD-662F, NIJ 0101.06, STANAG 2920), fitted with a perforation
// probability curve
//
//   P(perforation | v) = F((v - mu) / s),   F the logistic (logit) or standard normal (probit) CDF,
//
// by maximum likelihood. The speed with perforation probability p is V_p = mu + s F^-1(p), so
// V50 = mu; V10 and V90 follow. Each V_p has a 95 % profile-likelihood interval: the
// log-likelihood maximised over s with V_p held, l_p(V), and the V where
// 2 (l_max - l_p(V)) <= 3.84 (chi-squared, 1 degree of freedom). With V_p held the linear
// predictor b (v - V_p) + F^-1(p), b = 1/s, is affine in b, so l_p is a maximum of a concave
// function of b: found by golden section over ln b.
//
// Separated outcomes (every stop below every perforation, as a deterministic simulation gives,
// or only one kind of outcome) have no finite maximum: the likelihood grows as s -> 0 for any
// V_p between the highest stop and the lowest perforation. The profile is then flat there;
// the estimate of every V_p is the middle of that gap (none with one kind of outcome only), the
// scale is not determined, and the interval still comes from where the profile falls by 1.92.
// A side where the profile stays within the cut to the end of the searched range (0 below,
// the highest shot plus 20 times the spread of the shots above) is open: NaN, null in JSON.
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/residual_velocity_fit.hpp"

namespace weft::analysis {

inline constexpr std::string_view kLinkLogit = "logit";
inline constexpr std::string_view kLinkProbit = "probit";

// V_p: the speed with perforation probability p, and its 95 % interval.
struct SpeedEstimate {
  double probability = 0.5;
  double v_m_s = std::numeric_limits<double>::quiet_NaN();  // NaN where the data give no estimate
  double low = std::numeric_limits<double>::quiet_NaN();    // NaN: open side
  double high = std::numeric_limits<double>::quiet_NaN();
};

struct OutcomeFit {
  int layers = 0;
  std::string group;
  std::string link;
  int shots = 0, perforations = 0, stops = 0, skipped = 0;  // skipped: undecided or invalid rows
  double highest_stop_m_s = std::numeric_limits<double>::quiet_NaN();
  double lowest_perforation_m_s = std::numeric_limits<double>::quiet_NaN();
  bool separated = false;  // no overlap of stops and perforations: no finite maximum (see above)
  double location_m_s = std::numeric_limits<double>::quiet_NaN();  // mu of the maximum (NaN if separated)
  double scale_m_s = std::numeric_limits<double>::quiet_NaN();     // s of the maximum (NaN if separated)
  double log_likelihood = 0;                                       // l_max (its supremum if separated)
  std::vector<SpeedEstimate> speeds;                               // as requested, e.g. V10, V50, V90
  std::string note;                                                // one sentence on what the data say
};

// Fits one target's shots (undecided shots are skipped and counted; the layer count and group
// are those of the first shot). `link` is "logit" or "probit"; probabilities in (0, 1).
// Throws InputError for an unknown link, no decided shot, or a speed that is not finite and > 0.
OutcomeFit fit_outcomes(const std::vector<OutcomeShot>& shots, const std::string& link = std::string(kLinkLogit),
                        const std::vector<double>& probabilities = {0.1, 0.5, 0.9});

// Groups by (layers, group) and fits each, sorted by layers, then group.
std::vector<OutcomeFit> fit_outcomes_all(const std::vector<OutcomeShot>& shots,
                                         const std::string& link = std::string(kLinkLogit),
                                         const std::vector<double>& probabilities = {0.1, 0.5, 0.9});

// The probability of perforation at v for the fitted (or any) location and scale.
double perforation_probability(double v, double location, double scale, const std::string& link);

// JSON: layers, group, link, shots, perforations, stops, skipped, highest_stop_m_s,
// lowest_perforation_m_s, separated, location_m_s, scale_m_s, log_likelihood, and per
// probability p (in percent, e.g. 10): v<p>_m_s and v<p>_ci95_m_s [low, high]; note. NaN is null.
nlohmann::json to_json(const OutcomeFit& fit);

}  // namespace weft::analysis
