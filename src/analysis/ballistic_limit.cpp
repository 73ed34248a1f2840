// Ballistic-limit search: bracketing, bisection and the eq 2.1 fit (see ballistic_limit.hpp).
#include "analysis/ballistic_limit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

namespace weft::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json number_or_null(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

void check_options(const BallisticLimitOptions& o) {
  const auto finite_pos = [](double x) { return std::isfinite(x) && x > 0; };
  if (!finite_pos(o.resolution_m_s))
    throw InputError(fmt::format("ballistic limit: the resolution must be > 0 m/s, got {}.", o.resolution_m_s));
  if (!(std::isfinite(o.growth) && o.growth > 1))
    throw InputError(fmt::format("ballistic limit: the bracket growth factor must be > 1, got {}.", o.growth));
  if (!finite_pos(o.min_speed_m_s) || !(std::isfinite(o.max_speed_m_s) && o.max_speed_m_s > o.min_speed_m_s))
    throw InputError(fmt::format("ballistic limit: the speed range [{}, {}] m/s is not valid.", o.min_speed_m_s,
                                 o.max_speed_m_s));
  if (o.replicas < 1) throw InputError(fmt::format("ballistic limit: at least 1 replica is needed, got {}.", o.replicas));
  if (o.max_runs < 2) throw InputError(fmt::format("ballistic limit: at least 2 runs are needed, got {}.", o.max_runs));
  const auto in_range = [&](double v) { return std::isfinite(v) && v >= o.min_speed_m_s && v <= o.max_speed_m_s; };
  for (const auto& [name, v] : {std::pair{"low", o.low}, std::pair{"high", o.high}}) {
    if (v && !in_range(*v))
      throw InputError(fmt::format("ballistic limit: the {} speed {} m/s is outside [{}, {}] m/s.", name, *v,
                                   o.min_speed_m_s, o.max_speed_m_s));
  }
  if (o.low && o.high && !(*o.low < *o.high))
    throw InputError(fmt::format("ballistic limit: --low ({} m/s) must be below --high ({} m/s).", *o.low, *o.high));
  if (!o.low && !o.high && !in_range(o.start_m_s))
    throw InputError(fmt::format("ballistic limit: the start speed {} m/s is outside [{}, {}] m/s.", o.start_m_s,
                                 o.min_speed_m_s, o.max_speed_m_s));
  if (o.v0_m_s && !(std::isfinite(*o.v0_m_s) && *o.v0_m_s >= 0))
    throw InputError(fmt::format("ballistic limit: V0 must be >= 0 m/s, got {}.", *o.v0_m_s));
}

class Search {
 public:
  Search(const std::function<std::vector<double>(double)>& residuals, const BallisticLimitOptions& o)
      : residuals_(residuals), o_(o) {}

  BallisticLimitResult run() {
    BallisticLimitResult r;
    r.resolution_m_s = o_.resolution_m_s;
    r.status = search();
    r.runs = runs_;
    r.speeds = speeds_;
    r.bracketed = has_stop() && has_perforation();
    if (r.bracketed) {
      r.stopped_m_s = highest_stop_;
      r.perforated_m_s = lowest_perforation_;
      r.v50_m_s = 0.5 * (highest_stop_ + lowest_perforation_);
      r.half_width_m_s = 0.5 * (lowest_perforation_ - highest_stop_);
      r.converged = lowest_perforation_ - highest_stop_ <= o_.resolution_m_s && undecided_ == 0;
    } else {
      r.stopped_m_s = r.perforated_m_s = r.v50_m_s = r.half_width_m_s = kNaN;
    }
    r.fit = fit_limit_runs(runs_, o_.v0_m_s, r.fit_note);
    r.outcome_fit = fit_limit_outcomes(runs_);
    return r;
  }

 private:
  bool has_stop() const { return std::isfinite(highest_stop_); }
  bool has_perforation() const { return std::isfinite(lowest_perforation_); }
  // (max_runs counts speeds: each speed is one run, or one set of replicas)
  bool budget_left() const { return static_cast<int>(speeds_.size()) < o_.max_runs; }

  // Runs one speed (all its replicas); returns false if any of them gave no decision.
  bool evaluate(double vi, const char* phase) {
    const std::vector<double> vr = residuals_(vi);
    if (static_cast<int>(vr.size()) != o_.replicas)
      throw std::logic_error(fmt::format("ballistic limit: {} residuals for {} replicas", vr.size(), o_.replicas));
    LimitSpeed speed;
    speed.vi_m_s = vi;
    speed.replicas = o_.replicas;
    for (int k = 0; k < o_.replicas; ++k) {
      LimitRun run;
      run.index = static_cast<int>(runs_.size());
      run.phase = phase;
      run.replica = k;
      run.vi_m_s = vi;
      run.decided = std::isfinite(vr[k]) && vr[k] >= 0;
      run.vr_m_s = run.decided ? vr[k] : kNaN;
      run.perforated = run.decided && vr[k] > 0;
      runs_.push_back(run);
      speed.decided += run.decided;
      speed.perforations += run.perforated;
    }
    speed.probability = speed.decided ? static_cast<double>(speed.perforations) / speed.decided : kNaN;
    speed.perforated = speed.decided == speed.replicas && 2 * speed.perforations >= speed.replicas;
    speeds_.push_back(speed);
    if (speed.decided < speed.replicas) {
      ++undecided_;
      return false;
    }
    if (speed.perforated) lowest_perforation_ = std::isfinite(lowest_perforation_) ? std::min(lowest_perforation_, vi) : vi;
    else highest_stop_ = std::isfinite(highest_stop_) ? std::max(highest_stop_, vi) : vi;
    return true;
  }

  std::string undecided_message(double vi) const {
    return fmt::format("{} at {:.1f} m/s gave no decision (failed, or still in contact at the end time); "
                       "the search stopped there", o_.replicas > 1 ? "a replica" : "the run", vi);
  }

  std::string search() {
    // 1. Initial runs.
    std::vector<double> first;
    if (o_.low) first.push_back(*o_.low);
    if (o_.high) first.push_back(*o_.high);
    if (first.empty()) first.push_back(o_.start_m_s);
    for (double v : first)
      if (!evaluate(v, "bracket")) return undecided_message(v);

    // 2. Expand until both a stop and a perforation are known. A non-monotonic model could
    // have a perforation below a stop; the bracket is then taken as [highest stop, lowest
    // perforation above it] by the bisection below, which keeps the invariant stop < perf.
    while (!has_stop() || !has_perforation()) {
      if (!budget_left())
        return fmt::format("no bracket within {} runs (all runs {})", o_.max_runs, has_stop() ? "stopped" : "perforated");
      double next;
      if (!has_stop()) {
        next = lowest_perforation_ / o_.growth;
        if (next < o_.min_speed_m_s) {
          if (lowest_perforation_ <= o_.min_speed_m_s)
            return fmt::format("the projectile perforates even at the lowest speed allowed, {:.1f} m/s", o_.min_speed_m_s);
          next = o_.min_speed_m_s;
        }
      } else {
        next = highest_stop_ * o_.growth;
        if (next > o_.max_speed_m_s) {
          if (highest_stop_ >= o_.max_speed_m_s)
            return fmt::format("the projectile is stopped even at the highest speed allowed, {:.1f} m/s", o_.max_speed_m_s);
          next = o_.max_speed_m_s;
        }
      }
      if (!evaluate(next, "bracket")) return undecided_message(next);
    }

    // 3. Bisection on [highest stop, lowest perforation].
    if (lowest_perforation_ < highest_stop_) {
      // Non-monotonic response: bisect between the highest stop and the lowest perforation
      // above it, if there is one.
      double above = kNaN;
      for (const LimitRun& r : runs_)
        if (r.perforated && r.vi_m_s > highest_stop_ && !(r.vi_m_s >= above)) above = r.vi_m_s;
      if (!std::isfinite(above))
        return fmt::format("the response is not monotonic: a perforation at {:.1f} m/s lies below a stop at {:.1f} m/s",
                           lowest_perforation_, highest_stop_);
      lowest_perforation_ = above;
    }
    while (lowest_perforation_ - highest_stop_ > o_.resolution_m_s) {
      if (!budget_left())
        return fmt::format("run budget ({} runs) spent with the bracket {:.1f} m/s wide, above the resolution {:.1f} m/s",
                           o_.max_runs, lowest_perforation_ - highest_stop_, o_.resolution_m_s);
      const double mid = 0.5 * (highest_stop_ + lowest_perforation_);
      if (!evaluate(mid, "bisection")) return undecided_message(mid);
    }
    return fmt::format("bracket [{:.1f}, {:.1f}] m/s is within the resolution {:.1f} m/s after {} runs", highest_stop_,
                       lowest_perforation_, o_.resolution_m_s, speeds_.size());
  }

  const std::function<std::vector<double>(double)>& residuals_;
  const BallisticLimitOptions& o_;
  std::vector<LimitRun> runs_;
  std::vector<LimitSpeed> speeds_;
  double highest_stop_ = kNaN;
  double lowest_perforation_ = kNaN;
  int undecided_ = 0;
};

}  // namespace

std::optional<CorrelationFit> fit_limit_runs(const std::vector<LimitRun>& runs, std::optional<double> v0_m_s,
                                             std::string& note) {
  std::vector<ImpactPoint> points;
  int perforations = 0;
  for (const LimitRun& r : runs) {
    if (!r.decided) continue;
    points.push_back({0, r.vi_m_s, r.perforated ? r.vr_m_s : 0.0, "", ""});
    perforations += r.perforated ? 1 : 0;
  }
  if (perforations == 0) {
    note = "no run perforated, so eq 2.1 cannot be fitted";
    return std::nullopt;
  }
  try {
    ConstrainedFitOptions o;
    if (v0_m_s) {
      o.v0 = *v0_m_s;
      note = fmt::format("least squares with V0 = {:.1f} m/s held fixed", *v0_m_s);
    } else if (perforations >= 4) {
      note = "least squares with V0 free";
    } else {
      o.v0 = 0.0;
      note = fmt::format("least squares with V0 = 0 held fixed (only {} perforation{}; V0 is fitted from 4)",
                         perforations, perforations == 1 ? "" : "s");
    }
    const CorrelationFit fit = fit_constrained(points, o);
    note += "; " + fit.interval.note;
    return fit;
  } catch (const InputError& e) {
    note = e.what();
    return std::nullopt;
  }
}

std::optional<OutcomeFit> fit_limit_outcomes(const std::vector<LimitRun>& runs, const std::string& link) {
  std::vector<OutcomeShot> shots;
  for (const LimitRun& r : runs) shots.push_back({0, r.vi_m_s, r.decided && r.perforated, r.decided, ""});
  for (const OutcomeShot& s : shots)
    if (s.decided) return fit_outcomes(shots, link);
  return std::nullopt;
}

BallisticLimitResult find_ballistic_limit(const std::function<std::vector<double>(double)>& residuals,
                                          const BallisticLimitOptions& options) {
  check_options(options);
  return Search(residuals, options).run();
}

BallisticLimitResult find_ballistic_limit(const std::function<double(double)>& residual,
                                          const BallisticLimitOptions& options) {
  if (options.replicas != 1)
    throw InputError("ballistic limit: a single-run model takes 1 replica per speed.");
  const std::function<std::vector<double>(double)> one = [&](double vi) { return std::vector<double>{residual(vi)}; };
  return find_ballistic_limit(one, options);
}

nlohmann::json to_json(const BallisticLimitResult& r) {
  nlohmann::json runs = nlohmann::json::array();
  for (const LimitRun& run : r.runs) {
    runs.push_back({{"index", run.index},
                    {"phase", run.phase},
                    {"replica", run.replica},
                    {"vi_m_s", run.vi_m_s},
                    {"vr_m_s", number_or_null(run.vr_m_s)},
                    {"decided", run.decided},
                    {"perforated", run.perforated}});
  }
  nlohmann::json speeds = nlohmann::json::array();
  for (const LimitSpeed& sp : r.speeds)
    speeds.push_back({{"vi_m_s", sp.vi_m_s},
                      {"replicas", sp.replicas},
                      {"decided", sp.decided},
                      {"perforations", sp.perforations},
                      {"probability", number_or_null(sp.probability)},
                      {"perforated", sp.perforated}});
  return {
      {"resolution_m_s", r.resolution_m_s},
      {"replicas", r.speeds.empty() ? 1 : r.speeds.front().replicas},
      {"speeds", speeds},
      {"bracketed", r.bracketed},
      {"converged", r.converged},
      {"stopped_m_s", number_or_null(r.stopped_m_s)},
      {"perforated_m_s", number_or_null(r.perforated_m_s)},
      {"bracket_width_m_s", number_or_null(r.perforated_m_s - r.stopped_m_s)},
      {"v50_bisection_m_s", number_or_null(r.v50_m_s)},
      {"v50_bisection_half_width_m_s", number_or_null(r.half_width_m_s)},
      {"status", r.status},
      {"runs", runs},
      {"fit", r.fit ? to_json(*r.fit) : nlohmann::json(nullptr)},
      {"fit_note", r.fit_note},
      {"outcome_fit", r.outcome_fit ? to_json(*r.outcome_fit) : nlohmann::json(nullptr)},
  };
}

}  // namespace weft::analysis
