// Perforation probability against impact speed: see outcome_fit.hpp.
#include "analysis/outcome_fit.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "analysis/likelihood.hpp"

namespace weft::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double log1p_exp(double x) { return x > 35 ? x : std::log1p(std::exp(x)); }  // log(1 + e^x)

struct LinkFunction {
  bool probit = false;
  double quantile(double p) const { return probit ? normal_quantile(p) : std::log(p / (1.0 - p)); }
  double cdf(double x) const { return probit ? normal_cdf(x) : 1.0 / (1.0 + std::exp(-x)); }
  double log_cdf(double x) const { return probit ? log_normal_cdf(x) : -log1p_exp(-x); }
  double log_sf(double x) const { return probit ? log_normal_cdf(-x) : -log1p_exp(x); }
};

LinkFunction link_of(const std::string& link) {
  if (link == kLinkLogit) return {false};
  if (link == kLinkProbit) return {true};
  throw InputError(fmt::format("unknown link '{}' for the outcome fit (expected '{}' or '{}').", link, kLinkLogit,
                               kLinkProbit));
}

struct Data {
  std::vector<double> v;
  std::vector<bool> y;
  double spread = 1;  // scale of the speeds, for the ranges of b and of the searched speeds
};

// Log-likelihood with V_p = w and b = 1/s: predictor b (v - w) + z.
double log_likelihood(const Data& d, const LinkFunction& f, double z, double w, double b) {
  double l = 0;
  for (std::size_t i = 0; i < d.v.size(); ++i) {
    const double x = b * (d.v[i] - w) + z;
    l += d.y[i] ? f.log_cdf(x) : f.log_sf(x);
  }
  return l;
}

struct ProfileValue {
  double l = 0, b = 0;
};

// l_p(w) = max over b > 0: golden section over ln b (the likelihood is concave in b).
ProfileValue profile(const Data& d, const LinkFunction& f, double z, double w) {
  const double t_lo = std::log(1e-4 / d.spread), t_hi = std::log(1e6 / d.spread);
  double neg = 0;
  const double t = golden_section_min([&](double tt) { return -log_likelihood(d, f, z, w, std::exp(tt)); }, t_lo, t_hi,
                                      1e-9, neg);
  return {-neg, std::exp(t)};
}

double crossing(const Data& d, const LinkFunction& f, double z, double out, double in, double cut) {
  for (int i = 0; i < 50 && std::abs(out - in) > 1e-8 * std::max(1.0, std::abs(in)); ++i) {
    const double mid = 0.5 * (out + in);
    (profile(d, f, z, mid).l < cut ? out : in) = mid;
  }
  return 0.5 * (out + in);
}

std::string speed(double v) { return fmt::format("{:.1f} m/s", v); }

}  // namespace

double perforation_probability(double v, double location, double scale, const std::string& link) {
  return link_of(link).cdf((v - location) / scale);
}

OutcomeFit fit_outcomes(const std::vector<OutcomeShot>& shots, const std::string& link,
                        const std::vector<double>& probabilities) {
  const LinkFunction f = link_of(link);
  OutcomeFit fit;
  fit.link = link;
  if (!shots.empty()) {
    fit.layers = shots.front().layers;
    fit.group = shots.front().group;
  }
  Data d;
  for (const OutcomeShot& s : shots) {
    if (!s.decided) {
      ++fit.skipped;
      continue;
    }
    if (!(std::isfinite(s.vi_m_s) && s.vi_m_s > 0))
      throw InputError(fmt::format("outcome fit: impact speed {} is not finite and > 0.", s.vi_m_s));
    d.v.push_back(s.vi_m_s);
    d.y.push_back(s.perforated);
    if (s.perforated) {
      ++fit.perforations;
      fit.lowest_perforation_m_s =
          std::isfinite(fit.lowest_perforation_m_s) ? std::min(fit.lowest_perforation_m_s, s.vi_m_s) : s.vi_m_s;
    } else {
      ++fit.stops;
      fit.highest_stop_m_s = std::isfinite(fit.highest_stop_m_s) ? std::max(fit.highest_stop_m_s, s.vi_m_s) : s.vi_m_s;
    }
  }
  fit.shots = static_cast<int>(d.v.size());
  if (d.v.empty()) throw InputError("outcome fit: no shot with a decided outcome (stopped or perforated).");
  for (double p : probabilities)
    if (!(p > 0 && p < 1)) throw InputError(fmt::format("outcome fit: probability {} is not in (0, 1).", p));

  const double vmin = *std::min_element(d.v.begin(), d.v.end()), vmax = *std::max_element(d.v.begin(), d.v.end());
  d.spread = std::max({vmax - vmin, 0.01 * vmax, 1e-6});
  const bool both = fit.perforations > 0 && fit.stops > 0;
  fit.separated = !both || fit.highest_stop_m_s < fit.lowest_perforation_m_s;

  // The searched speeds: a uniform grid, every shot's speed and the midpoints between them.
  const double lo = std::max(0.0, vmin - 20 * d.spread), hi = vmax + 20 * d.spread;
  std::vector<double> ws;
  constexpr int kNodes = 120;
  for (int i = 0; i < kNodes; ++i) ws.push_back(lo + (hi - lo) * i / (kNodes - 1));
  std::vector<double> sorted = d.v;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    ws.push_back(sorted[i]);
    if (i + 1 < sorted.size()) ws.push_back(0.5 * (sorted[i] + sorted[i + 1]));
  }
  std::sort(ws.begin(), ws.end());

  // l_max: the same for every p (V_p and V50 map one to one for a given s); found with p = 0.5.
  const double z50 = f.quantile(0.5);
  std::vector<ProfileValue> prof50;
  for (double w : ws) prof50.push_back(profile(d, f, z50, w));
  std::size_t imax = 0;
  for (std::size_t i = 1; i < ws.size(); ++i)
    if (prof50[i].l > prof50[imax].l) imax = i;
  double l_max = prof50[imax].l;
  if (!fit.separated) {
    const double a = ws[imax == 0 ? 0 : imax - 1], b = ws[std::min(imax + 1, ws.size() - 1)];
    double neg = 0;
    const double w = golden_section_min([&](double ww) { return -profile(d, f, z50, ww).l; }, a, b, 1e-12, neg);
    if (-neg > l_max) {
      l_max = -neg;
      fit.location_m_s = w;
      fit.scale_m_s = 1.0 / profile(d, f, z50, w).b;
    } else {
      fit.location_m_s = ws[imax];
      fit.scale_m_s = 1.0 / prof50[imax].b;
    }
  }
  fit.log_likelihood = l_max;
  const double cut = l_max - 0.5 * kChi2One95;

  for (double p : probabilities) {
    SpeedEstimate e;
    e.probability = p;
    const double z = f.quantile(p);
    std::vector<double> l(ws.size());
    for (std::size_t i = 0; i < ws.size(); ++i) l[i] = (p == 0.5 ? prof50[i] : profile(d, f, z, ws[i])).l;
    if (!fit.separated) e.v_m_s = fit.location_m_s + fit.scale_m_s * z;
    else if (both) e.v_m_s = 0.5 * (fit.highest_stop_m_s + fit.lowest_perforation_m_s);
    std::size_t first = ws.size(), last = 0;
    for (std::size_t i = 0; i < ws.size(); ++i) {
      if (l[i] >= cut) {
        first = std::min(first, i);
        last = i;
      }
    }
    if (first < ws.size()) {
      if (first > 0) e.low = crossing(d, f, z, ws[first - 1], ws[first], cut);
      if (last + 1 < ws.size()) e.high = crossing(d, f, z, ws[last + 1], ws[last], cut);
    }
    fit.speeds.push_back(e);
  }

  if (!both) {
    fit.note = fit.stops == 0
                   ? fmt::format("no stop among {} shots (perforations from {}): the data bound the speeds from above "
                                 "only", fit.shots, speed(fit.lowest_perforation_m_s))
                   : fmt::format("no perforation among {} shots (stops up to {}): the data bound the speeds from below "
                                 "only", fit.shots, speed(fit.highest_stop_m_s));
  } else if (fit.separated) {
    fit.note = fmt::format("every stop (up to {}) lies below every perforation (from {}): the shots show no spread, "
                           "so each speed is put in the middle of that gap and its interval is where the likelihood "
                           "falls off", speed(fit.highest_stop_m_s), speed(fit.lowest_perforation_m_s));
  } else {
    fit.note = fmt::format("stops up to {} and perforations from {} overlap: V50 {}, scale {:.1f} m/s",
                           speed(fit.highest_stop_m_s), speed(fit.lowest_perforation_m_s), speed(fit.location_m_s),
                           fit.scale_m_s);
  }
  return fit;
}

std::vector<OutcomeFit> fit_outcomes_all(const std::vector<OutcomeShot>& shots, const std::string& link,
                                         const std::vector<double>& probabilities) {
  std::map<std::pair<int, std::string>, std::vector<OutcomeShot>> groups;
  for (const OutcomeShot& s : shots) groups[{s.layers, s.group}].push_back(s);
  std::vector<OutcomeFit> fits;
  for (const auto& [key, group] : groups) {
    bool decided = false;
    for (const OutcomeShot& s : group) decided |= s.decided;
    if (!decided) {  // a group of undecided runs only: nothing to fit, say so
      OutcomeFit fit;
      fit.layers = key.first;
      fit.group = key.second;
      fit.link = link;
      fit.skipped = static_cast<int>(group.size());
      for (double p : probabilities) fit.speeds.push_back({p, kNaN, kNaN, kNaN});
      fit.note = "no shot with a decided outcome";
      fits.push_back(fit);
      continue;
    }
    fits.push_back(fit_outcomes(group, link, probabilities));
  }
  return fits;
}

nlohmann::json to_json(const OutcomeFit& fit) {
  const auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  nlohmann::json j{{"layers", fit.layers},
                   {"group", fit.group},
                   {"link", fit.link},
                   {"shots", fit.shots},
                   {"perforations", fit.perforations},
                   {"stops", fit.stops},
                   {"skipped", fit.skipped},
                   {"highest_stop_m_s", num(fit.highest_stop_m_s)},
                   {"lowest_perforation_m_s", num(fit.lowest_perforation_m_s)},
                   {"separated", fit.separated},
                   {"location_m_s", num(fit.location_m_s)},
                   {"scale_m_s", num(fit.scale_m_s)},
                   {"log_likelihood", num(fit.log_likelihood)},
                   {"interval_method", "profile likelihood, chi-squared(1) cut, 95 %"},
                   {"note", fit.note}};
  for (const SpeedEstimate& e : fit.speeds) {
    const std::string key = fmt::format("v{}", static_cast<int>(std::lround(100 * e.probability)));
    j[key + "_m_s"] = num(e.v_m_s);
    j[key + "_ci95_m_s"] = {num(e.low), num(e.high)};
  }
  return j;
}

}  // namespace weft::analysis
