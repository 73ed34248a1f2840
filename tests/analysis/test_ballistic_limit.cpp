// The ballistic-limit search of `weft v50` (src/analysis/ballistic_limit.hpp) on fast synthetic
// models with a known limit: eq 2.1 with known parameters, and a step.
#include "analysis/ballistic_limit.hpp"
#include "materials/strength_scatter.hpp"

#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

namespace wa = weft::analysis;

namespace {

// The reference's 1-layer FSP correlation (fsp_two_fixed_two_free_fit.csv): V50 about 120 m/s.
constexpr double kV0 = 36, kAlpha = 99.8, kBeta = 1.77;

double eq21(double vi) { return wa::correlation_vr(vi, kV0, kAlpha, kBeta); }

// A sharp limit with a large jump: stops below 237.3 m/s, leaves at 80 % of the speed above.
constexpr double kStep = 237.3;
double step(double vi) { return vi > kStep ? 0.8 * vi : 0.0; }

void expect_brackets(const wa::BallisticLimitResult& r, double truth, double resolution) {
  ASSERT_TRUE(r.bracketed) << r.status;
  EXPECT_TRUE(r.converged) << r.status;
  EXPECT_LE(r.stopped_m_s, truth);
  EXPECT_GE(r.perforated_m_s, truth);
  EXPECT_LE(r.perforated_m_s - r.stopped_m_s, resolution);
  EXPECT_LE(std::abs(r.v50_m_s - truth), 0.5 * resolution);
  EXPECT_DOUBLE_EQ(r.half_width_m_s, 0.5 * (r.perforated_m_s - r.stopped_m_s));
}

}  // namespace

TEST(BallisticLimit, FindsTheLimitOfEq21WithinTheResolution) {
  const double truth = wa::correlation_v50(kV0, kAlpha, kBeta);
  ASSERT_NEAR(truth, 120, 1.0);
  for (double resolution : {10.0, 2.0, 0.5}) {
    wa::BallisticLimitOptions o;
    o.start_m_s = 300;
    o.resolution_m_s = resolution;
    const auto r = wa::find_ballistic_limit(eq21, o);
    expect_brackets(r, truth, resolution);
    EXPECT_EQ(r.resolution_m_s, resolution);
    // Bracketing from 300 m/s by factors of 1.5 takes 4 runs down to 88.9 m/s; bisection of
    // that bracket (44.4 m/s wide) halves it each run.
    const int bisections = static_cast<int>(std::ceil(std::log2(44.45 / resolution)));
    EXPECT_LE(static_cast<int>(r.runs.size()), 4 + bisections + 1);
    for (const auto& run : r.runs) {
      EXPECT_TRUE(run.decided);
      EXPECT_EQ(run.perforated, run.vi_m_s > truth);
    }
  }
}

TEST(BallisticLimit, FitOfTheRunsRecoversTheLimitOfExactData) {
  const double truth = wa::correlation_v50(kV0, kAlpha, kBeta);
  wa::BallisticLimitOptions o;
  o.start_m_s = 300;
  o.resolution_m_s = 10;
  const auto r = wa::find_ballistic_limit(eq21, o);
  ASSERT_TRUE(r.fit.has_value()) << r.fit_note;
  // Exact eq 2.1 data: the fit's V50 lies within the stated resolution of the true limit.
  EXPECT_NEAR(r.fit->v50_m_s, truth, o.resolution_m_s) << r.fit_note;
  EXPECT_EQ(r.fit->method, "least_squares");
  int decided = 0;
  for (const auto& run : r.runs) decided += run.decided ? 1 : 0;
  EXPECT_EQ(r.fit->points_used, decided);
}

TEST(BallisticLimit, FitWithV0HeldAtTheTrueValueIsExact) {
  const double truth = wa::correlation_v50(kV0, kAlpha, kBeta);
  wa::BallisticLimitOptions o;
  o.start_m_s = 400;
  o.resolution_m_s = 5;
  o.v0_m_s = kV0;
  const auto r = wa::find_ballistic_limit(eq21, o);
  ASSERT_TRUE(r.fit.has_value()) << r.fit_note;
  EXPECT_DOUBLE_EQ(r.fit->v0_m_s, kV0);
  EXPECT_NEAR(r.fit->v50_m_s, truth, 0.5);
  EXPECT_NEAR(r.fit->alpha_m_s, kAlpha, 1.0);
  EXPECT_NEAR(r.fit->beta, kBeta, 0.05);
}

TEST(BallisticLimit, FindsAStepLimitFromBelowAndAbove) {
  for (double start : {100.0, 900.0, 237.0, 238.0}) {
    wa::BallisticLimitOptions o;
    o.start_m_s = start;
    o.resolution_m_s = 10;
    const auto r = wa::find_ballistic_limit(step, o);
    expect_brackets(r, kStep, 10);
    EXPECT_EQ(r.runs.front().vi_m_s, start);
    EXPECT_EQ(r.runs.front().phase, "bracket");
  }
}

TEST(BallisticLimit, RunsLowAndHighFirst) {
  wa::BallisticLimitOptions o;
  o.low = 50;
  o.high = 600;
  o.resolution_m_s = 1;
  const auto r = wa::find_ballistic_limit(step, o);
  ASSERT_GE(r.runs.size(), 2u);
  EXPECT_EQ(r.runs[0].vi_m_s, 50);
  EXPECT_EQ(r.runs[1].vi_m_s, 600);
  EXPECT_EQ(r.runs[2].phase, "bisection");
  expect_brackets(r, kStep, 1);
  // A given bracket that is wrong on one side is expanded.
  o.low = 300;  // perforates
  o.high = 400;
  const auto r2 = wa::find_ballistic_limit(step, o);
  expect_brackets(r2, kStep, 1);
}

TEST(BallisticLimit, StopsAtAnUndecidedRunAndSaysSo) {
  const auto flaky = [](double vi) {
    if (vi < 220) return std::numeric_limits<double>::quiet_NaN();  // e.g. a run still in contact
    return step(vi);
  };
  wa::BallisticLimitOptions o;
  o.start_m_s = 300;
  const auto r = wa::find_ballistic_limit(flaky, o);
  EXPECT_FALSE(r.converged);
  EXPECT_FALSE(r.bracketed);
  EXPECT_NE(r.status.find("no decision"), std::string::npos) << r.status;
  EXPECT_FALSE(r.runs.back().decided);
  EXPECT_TRUE(std::isnan(r.runs.back().vr_m_s));
  // Its JSON says so too.
  const auto j = wa::to_json(r);
  EXPECT_FALSE(j["converged"].get<bool>());
  EXPECT_TRUE(j["v50_bisection_m_s"].is_null());
  EXPECT_TRUE(j["runs"].back()["vr_m_s"].is_null());
}

TEST(BallisticLimit, GivesUpWithinTheSpeedRangeAndRunBudget) {
  wa::BallisticLimitOptions o;
  o.start_m_s = 300;
  o.max_speed_m_s = 2000;
  const auto never = wa::find_ballistic_limit([](double) { return 0.0; }, o);
  EXPECT_FALSE(never.bracketed);
  EXPECT_NE(never.status.find("stopped even at the highest speed"), std::string::npos) << never.status;
  EXPECT_EQ(never.runs.back().vi_m_s, 2000);
  EXPECT_FALSE(never.fit.has_value());

  const auto always = wa::find_ballistic_limit([](double vi) { return vi; }, o);
  EXPECT_FALSE(always.bracketed);
  EXPECT_NE(always.status.find("perforates even at the lowest"), std::string::npos) << always.status;

  o.max_runs = 5;
  o.resolution_m_s = 0.01;
  const auto budget = wa::find_ballistic_limit(step, o);
  EXPECT_TRUE(budget.bracketed);
  EXPECT_FALSE(budget.converged);
  EXPECT_EQ(budget.runs.size(), 5u);
  EXPECT_NE(budget.status.find("budget"), std::string::npos) << budget.status;
  EXPECT_LE(budget.stopped_m_s, kStep);
  EXPECT_GE(budget.perforated_m_s, kStep);
}

TEST(BallisticLimit, RejectsInconsistentOptions) {
  wa::BallisticLimitOptions o;
  o.resolution_m_s = 0;
  EXPECT_THROW(wa::find_ballistic_limit(step, o), wa::InputError);
  o = {};
  o.growth = 1.0;
  EXPECT_THROW(wa::find_ballistic_limit(step, o), wa::InputError);
  o = {};
  o.low = 400;
  o.high = 300;
  EXPECT_THROW(wa::find_ballistic_limit(step, o), wa::InputError);
  o = {};
  o.start_m_s = 1e5;
  EXPECT_THROW(wa::find_ballistic_limit(step, o), wa::InputError);
  o = {};
  o.max_runs = 1;
  EXPECT_THROW(wa::find_ballistic_limit(step, o), wa::InputError);
}

// Replicas: a model whose outcome at a speed is a chance, P(perforation | v) = logistic((v - 300)
// / 8), drawn per (speed, replica) by a hash. The search brackets on the majority of each speed's
// replicas; every replica is a shot of the outcome fit, which then overlaps, so V10 < V50 < V90
// with both sides of each interval closed, and the true V50 (300) and V10/V90 (300 -/+ 8 ln 9)
// inside their intervals.
TEST(BallisticLimit, ReplicasGiveAProbabilityCurveWithClosedIntervals) {
  constexpr double mu = 300, s = 8;
  const auto draw = [](double v, int k) {
    return weft::uniform_variate(static_cast<std::uint64_t>(v * 1000), static_cast<std::uint64_t>(k));
  };
  wa::BallisticLimitOptions o;
  o.low = 250;
  o.high = 350;
  o.resolution_m_s = 4;
  o.replicas = 40;
  int calls = 0;
  const std::function<std::vector<double>(double)> model = [&](double v) {
    ++calls;
    std::vector<double> vr;
    for (int k = 0; k < o.replicas; ++k) {
      const double p = 1 / (1 + std::exp(-(v - mu) / s));
      vr.push_back(draw(v, k) < p ? 0.5 * v : 0.0);
    }
    return vr;
  };
  const wa::BallisticLimitResult r = wa::find_ballistic_limit(model, o);
  ASSERT_TRUE(r.bracketed) << r.status;
  EXPECT_EQ(static_cast<int>(r.speeds.size()), calls);
  EXPECT_EQ(r.runs.size(), r.speeds.size() * 40);
  for (const auto& sp : r.speeds) {
    EXPECT_EQ(sp.decided, 40);
    EXPECT_DOUBLE_EQ(sp.probability, sp.perforations / 40.0);
    EXPECT_EQ(sp.perforated, 2 * sp.perforations >= 40);
  }
  ASSERT_TRUE(r.outcome_fit.has_value());
  const auto& f = *r.outcome_fit;
  EXPECT_FALSE(f.separated);
  ASSERT_EQ(f.speeds.size(), 3u);
  const double truth[3] = {mu - s * std::log(9.0), mu, mu + s * std::log(9.0)};
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(std::isfinite(f.speeds[k].low) && std::isfinite(f.speeds[k].high)) << k;
    EXPECT_LE(f.speeds[k].low, truth[k]) << k;
    EXPECT_GE(f.speeds[k].high, truth[k]) << k;
  }
  EXPECT_LT(f.speeds[0].v_m_s, f.speeds[1].v_m_s);
  EXPECT_LT(f.speeds[1].v_m_s, f.speeds[2].v_m_s);
  EXPECT_NEAR(f.scale_m_s, s, 0.5 * s);
  // a single-run model with replicas is an error, as is 0 replicas
  EXPECT_THROW(wa::find_ballistic_limit(step, o), wa::InputError);
  o.replicas = 0;
  EXPECT_THROW(wa::find_ballistic_limit(model, o), wa::InputError);
}
