// Tests of the fits with intervals: the constrained eq 2.1 / Lambert-Jonas fits and their
// profile-likelihood V50 intervals (residual_velocity_fit.hpp), and the perforation-probability
// fit of outcomes (outcome_fit.hpp), against synthetic data drawn from known curves.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "analysis/likelihood.hpp"
#include "analysis/outcome_fit.hpp"
#include "analysis/residual_velocity_fit.hpp"

#ifndef WEFT_SOURCE_DIR
#define WEFT_SOURCE_DIR "."
#endif

namespace wa = weft::analysis;
namespace fs = std::filesystem;

namespace {

// Uniform and Gaussian numbers from std::mt19937 seeded through std::seed_seq (both fixed by the
// standard) with our own transforms, so the draws are the same with every standard library. (The
// first outputs of mt19937 seeded directly with 1, 2, 3, ... are not independent enough for a
// coverage count: a 95 % likelihood-ratio test then rejected the true curve in 10 % of 300 draws.)
class Draws {
 public:
  explicit Draws(std::uint32_t seed) : gen_(make(seed)) {}
  double uniform() { return (static_cast<double>(gen_()) + 0.5) / 4294967296.0; }  // (0, 1)
  double gaussian() {
    const double u1 = uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  static std::mt19937 make(std::uint32_t seed) {
    std::seed_seq seq{seed, 20240611u};
    return std::mt19937(seq);
  }
  std::mt19937 gen_;
};

constexpr double kV0 = 40, kAlpha = 150, kBeta = 2.5;  // V50 = 165.4 m/s

// Eq 2.1 data at `speeds` with N(0, sigma^2) noise on every point that perforates, clipped at 0.
std::vector<wa::ImpactPoint> eq21_points(const std::vector<double>& speeds, double sigma, std::uint32_t seed,
                                         int layers = 1, double scale = 1.0) {
  Draws d(seed);
  std::vector<wa::ImpactPoint> pts;
  for (double vi : speeds) {
    double vr = scale * wa::correlation_vr(vi / scale, kV0, kAlpha, kBeta);
    if (vr > 0) vr = std::max(0.0, vr + sigma * d.gaussian());
    pts.push_back({layers, vi, vr, "", ""});
  }
  return pts;
}

std::vector<double> speeds(double first, double step, int n) {
  std::vector<double> v;
  for (int k = 0; k < n; ++k) v.push_back(first + step * k);
  return v;
}

bool inside(double x, double low, double high) {
  return (!std::isfinite(low) || x >= low) && (!std::isfinite(high) || x <= high);
}

std::string reference_data_dir() {
  if (const char* env = std::getenv("WEFT_REFERENCE_DATA"); env != nullptr && *env != '\0') return env;
  return std::string(WEFT_SOURCE_DIR) + "/../shared/reference/data";
}

}  // namespace

// ----- numerical tools ------------------------------------------------------------------------

TEST(FitIntervalTools, Quantiles) {
  EXPECT_NEAR(wa::student_t_quantile(0.975, 1), 12.706204736174705, 1e-9);
  EXPECT_NEAR(wa::student_t_quantile(0.975, 5), 2.5705818366147395, 1e-9);
  EXPECT_NEAR(wa::student_t_quantile(0.975, 1e6), 1.959966, 1e-5);
  EXPECT_NEAR(wa::f1_quantile_95(10), 4.9646027437307145, 1e-8);
  EXPECT_NEAR(wa::normal_quantile(0.9), 1.2815515655446004, 1e-12);
  EXPECT_NEAR(wa::normal_quantile(0.1), -1.2815515655446004, 1e-12);
  EXPECT_NEAR(wa::log_normal_cdf(-30), std::log(4.906713927148187e-198), 1e-6);
  EXPECT_NEAR(wa::log_normal_cdf(-19.9), std::log(wa::normal_cdf(-19.9)), 1e-9);
}

TEST(FitIntervalTools, NelderMeadInABox) {
  // Rosenbrock's valley, minimum (1, 1) inside the box; then with the box cutting it off at x <= 0.5.
  const auto rosen = [](const std::vector<double>& x) {
    return 100 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1 - x[0], 2);
  };
  std::vector<double> x{-1.0, 2.0};
  const double f = wa::minimise_in_box(rosen, x, {-2, -2}, {2, 3}, 0.1, 1e-15, 1e-12, 5000);
  EXPECT_LT(f, 1e-10);
  EXPECT_NEAR(x[0], 1.0, 1e-4);
  std::vector<double> y{-1.0, 2.0};
  wa::minimise_in_box(rosen, y, {-2, -2}, {0.5, 3}, 0.1, 1e-15, 1e-12, 5000);
  EXPECT_NEAR(y[0], 0.5, 1e-6);
  EXPECT_NEAR(y[1], 0.25, 1e-3);
}

// ----- constrained residual-velocity fits ---------------------------------------------------

TEST(ConstrainedFit, NoiseFreeEq21IsRecoveredWithATightInterval) {
  const auto pts = eq21_points(speeds(150, 25, 15), 0.0, 1);
  const wa::CorrelationFit f = wa::fit_constrained(pts, {});
  const double v50 = wa::correlation_v50(kV0, kAlpha, kBeta);
  EXPECT_NEAR(f.v50_m_s, v50, 1e-6 * v50);
  EXPECT_NEAR(f.v0_m_s, kV0, 1e-4);
  EXPECT_TRUE(f.interval.bracketed);  // the 150 m/s shot stops
  EXPECT_EQ(f.interval.bounds, "two-sided");
  EXPECT_TRUE(inside(v50, f.interval.low, f.interval.high));
  EXPECT_LT(f.interval.high - f.interval.low, 1e-3);
}

TEST(ConstrainedFit, V50IsHeldBetweenTheHighestStopAndTheLowestPerforation) {
  // Exact data from V50 = 165.4 m/s, but a shot at 172 m/s recorded as a stop: the unconstrained
  // optimum lies above 172 or near the true limit; the constrained V50 must stay in [172, 175].
  auto pts = eq21_points(speeds(150, 25, 15), 0.0, 1);
  pts.push_back({1, 172, 0, "", ""});
  const wa::CorrelationFit f = wa::fit_constrained(pts, {});
  EXPECT_GE(f.v50_m_s, 172.0);
  EXPECT_LE(f.v50_m_s, 175.0);
  EXPECT_GE(f.interval.low, 172.0);
  EXPECT_LE(f.interval.high, 175.0);
  EXPECT_GE(f.beta, 0.0);
  EXPECT_GE(f.v0_m_s, 0.0);
}

TEST(ConstrainedFit, WithoutAStopOnlyTheUpperSideIsBounded) {
  const auto pts = eq21_points(speeds(200, 25, 14), 3.0, 7);
  const wa::CorrelationFit f = wa::fit_constrained(pts, {});
  EXPECT_EQ(f.interval.bounds, "upper only");
  EXPECT_TRUE(std::isnan(f.interval.low));
  EXPECT_TRUE(std::isfinite(f.interval.high));
  const nlohmann::json j = wa::to_json(f);
  ASSERT_TRUE(j.at("v50_ci95_m_s").is_array());
  EXPECT_TRUE(j.at("v50_ci95_m_s")[0].is_null());
  EXPECT_TRUE(j.at("v50_ci95_m_s")[1].is_number());
  EXPECT_NE(f.interval.note.find("from above only"), std::string::npos) << f.interval.note;
}

TEST(ConstrainedFit, WithoutAPerforationNothingIsFittedAndV50IsAboveTheHighestStop) {
  const std::vector<wa::ImpactPoint> pts{{2, 120, 0, "", ""}, {2, 150, 0, "", ""}, {2, 140, 0, "", ""}};
  const wa::CorrelationFit f = wa::fit_constrained(pts, {});
  EXPECT_EQ(f.interval.bounds, "lower only");
  EXPECT_EQ(f.interval.low, 150.0);
  const nlohmann::json j = wa::to_json(f);
  EXPECT_TRUE(j.at("v50_m_s").is_null());
  EXPECT_EQ(j.at("v50_ci95_m_s")[0].get<double>(), 150.0);
  EXPECT_TRUE(j.at("v50_ci95_m_s")[1].is_null());
}

TEST(ConstrainedFit, AStopAndAPerforationAtOneSpeedPinV50) {
  auto pts = eq21_points(speeds(200, 25, 10), 0.0, 1);
  pts.push_back({1, 180, 0, "", ""});
  pts.push_back({1, 180, 9, "", ""});
  const wa::CorrelationFit f = wa::fit_constrained(pts, {});
  EXPECT_DOUBLE_EQ(f.v50_m_s, 180.0);
  EXPECT_DOUBLE_EQ(f.interval.low, 180.0);
  EXPECT_DOUBLE_EQ(f.interval.high, 180.0);
  wa::ConstrainedFitOptions held;
  held.v0 = 500;  // above every allowed V50
  EXPECT_THROW(wa::fit_constrained(pts, held), wa::InputError);
}

TEST(ConstrainedFit, JsonCarriesTheIntervalKeys) {
  const auto f = wa::fit_constrained(eq21_points(speeds(150, 25, 15), 3.0, 3), {});
  const nlohmann::json j = wa::to_json(f);
  for (const char* key : {"layers", "group", "method", "v0_m_s", "alpha_m_s", "beta", "v50_m_s", "rms_m_s",
                          "alpha_se_m_s", "beta_se", "v50_se_m_s", "points_used", "points_skipped", "v50_fit_m_s",
                          "v50_ci95_m_s", "v50_model_ci95_m_s", "v50_bounds", "interval_method", "dof",
                          "highest_stop_m_s", "lowest_perforation_m_s", "model", "lj_a", "lj_p", "joint",
                          "joint_exponent", "note"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j.at("v50_ci95_m_s").size(), 2u);
  EXPECT_EQ(j.at("dof").get<int>(), 12);  // 15 points, V50, V0, beta
}

// The known V50 lies inside the 95 % interval in at least 90 of 100 seeded draws: with a stop in
// the data (the reported two-sided interval), and without one (the profile-likelihood interval,
// v50_model_ci95_m_s, which rests on eq 2.1's shape below the lowest shot).
TEST(ConstrainedFit, IntervalCoversTheKnownV50) {
  const double v50 = wa::correlation_v50(kV0, kAlpha, kBeta);
  int covered_bracketed = 0, covered_model = 0, two_sided = 0;
  for (std::uint32_t seed = 1; seed <= 100; ++seed) {
    const auto with_stop = wa::fit_constrained(eq21_points(speeds(150, 25, 15), 5.0, seed), {});
    two_sided += with_stop.interval.bounds == "two-sided" ? 1 : 0;
    covered_bracketed += inside(v50, with_stop.interval.low, with_stop.interval.high) ? 1 : 0;
    const auto no_stop = wa::fit_constrained(eq21_points(speeds(180, 20, 12), 5.0, 1000 + seed), {});
    covered_model += inside(v50, no_stop.interval.model_low, no_stop.interval.model_high) ? 1 : 0;
  }
  std::printf("eq 2.1 V50 coverage of 100 draws: %d with a stop (%d two-sided), %d without (profile)\n",
              covered_bracketed, two_sided, covered_model);
  EXPECT_GE(covered_bracketed, 90);
  EXPECT_GE(covered_model, 90);
}

TEST(ConstrainedFit, LambertJonasRecoversItsParameters) {
  std::vector<wa::ImpactPoint> pts;
  for (double vi : speeds(150, 25, 15)) pts.push_back({1, vi, wa::lambert_jonas_vr(vi, 180, 0.9, 2.5), "", ""});
  wa::ConstrainedFitOptions o;
  o.model = "lambert_jonas";
  const auto f = wa::fit_constrained(pts, o);
  EXPECT_EQ(f.model, "lambert_jonas");
  EXPECT_NEAR(f.v50_m_s, 180, 1e-3);
  EXPECT_NEAR(f.lj_a, 0.9, 1e-4);
  EXPECT_NEAR(f.lj_p, 2.5, 1e-3);
  EXPECT_TRUE(std::isnan(f.v0_m_s));
  EXPECT_TRUE(inside(180, f.interval.low, f.interval.high));
}

TEST(ConstrainedFit, JointFitRecoversTheLayerScaling) {
  // Eq 2.1 for 1 layer; L layers: every velocity scaled by L^0.6.
  std::vector<wa::ImpactPoint> pts;
  for (int layers : {1, 2, 4}) {
    const double c = std::pow(layers, 0.6);
    for (const auto& p : eq21_points(speeds(150 * c, 30 * c, 8), 0.0, 1, layers, c)) pts.push_back(p);
  }
  wa::ConstrainedFitOptions o;
  o.joint = true;
  const auto fits = wa::fit_constrained_all(pts, o);
  ASSERT_EQ(fits.size(), 3u);
  const double v50 = wa::correlation_v50(kV0, kAlpha, kBeta);
  for (const auto& f : fits) {
    EXPECT_TRUE(f.joint);
    EXPECT_NEAR(f.joint_exponent, 0.6, 1e-3);
    EXPECT_NEAR(f.v50_m_s, v50 * std::pow(f.layers, 0.6), 0.05) << f.layers;
    EXPECT_NEAR(f.beta, kBeta, 1e-2);
    EXPECT_EQ(f.interval.dof, 24 - 4);
  }
  o.v0 = 40;
  EXPECT_THROW(wa::fit_constrained_all(pts, o), wa::InputError);
}

// The reference's FSP strip (fsp_two_fixed_two_free.csv): no shot stopped, so every layer count
// is bounded from above only; each bound lies above the reference's V50 (120, 190, 315 m/s).
TEST(ConstrainedFit, ReferenceStripIsBoundedFromAboveOnly) {
  const std::string data = reference_data_dir() + "/fsp_two_fixed_two_free.csv";
  if (!fs::exists(data)) GTEST_SKIP() << "reference data not found: " << data;
  const auto fits = wa::fit_constrained_all(wa::read_impact_csv(data), {});
  ASSERT_EQ(fits.size(), 3u);
  const std::map<int, double> reference{{1, 120}, {2, 190}, {4, 315}};
  for (const auto& f : fits) {
    std::printf("%d layer(s): V50 %s, 95 %% interval [%g, %g], profile [%g, %g]\n", f.layers,
                wa::to_json(f).at("v50_m_s").dump().c_str(), f.interval.low, f.interval.high, f.interval.model_low,
                f.interval.model_high);
    EXPECT_EQ(f.interval.bounds, "upper only") << f.layers;
    EXPECT_TRUE(inside(reference.at(f.layers), f.interval.low, f.interval.high)) << f.layers;
    EXPECT_LE(f.interval.high, f.interval.lowest_perforation + 100);
  }
  EXPECT_TRUE(wa::to_json(fits[0]).at("v50_m_s").is_null());  // 1 layer: the fit runs off to V50 ~ 11 m/s
}

TEST(ConstrainedFit, SweepRowsStillInContactAreSkipped) {
  const fs::path p = fs::temp_directory_path() / "weft_fit_intervals_sweep.csv";
  std::ofstream(p) << "layers,vi_m_s,vr_m_s,outcome,wall_seconds\n1,300,250,perforated,1\n1,200,120,in_contact_at_end,1\n"
                      "1,150,0,stopped,1\n# failed: 1,400,,failed,1: reason\n1,250,190,perforated,1\n";
  const auto pts = wa::read_impact_csv(p.string());
  ASSERT_EQ(pts.size(), 4u);
  EXPECT_EQ(pts[1].outcome, "in_contact_at_end");
  const auto f = wa::fit_constrained(pts, {});
  EXPECT_EQ(f.points_used, 3);
  EXPECT_EQ(f.points_skipped, 1);
  EXPECT_EQ(f.interval.highest_stop, 150);
  EXPECT_EQ(f.interval.lowest_perforation, 250);
  const auto shots = wa::read_outcome_csv(p.string());
  ASSERT_EQ(shots.size(), 4u);
  EXPECT_FALSE(shots[1].decided);
  const auto o = wa::fit_outcomes(shots);
  EXPECT_EQ(o.shots, 3);
  EXPECT_EQ(o.skipped, 1);
  fs::remove(p);
}

// ----- perforation probability from outcomes -------------------------------------------------

namespace {

// n shots at speeds spread evenly over mu +- 2.5 s, each perforating with probability F((v - mu)/s).
std::vector<wa::OutcomeShot> outcome_draw(double mu, double s, int n, bool probit, std::uint32_t seed) {
  Draws d(seed);
  std::vector<wa::OutcomeShot> shots;
  for (int k = 0; k < n; ++k) {
    const double v = mu + s * (-2.5 + 5.0 * k / (n - 1));
    const double x = (v - mu) / s;
    const double p = probit ? wa::normal_cdf(x) : 1.0 / (1.0 + std::exp(-x));
    shots.push_back({1, v, d.uniform() < p, true, ""});
  }
  return shots;
}

}  // namespace

TEST(OutcomeFit, IntervalsCoverTheKnownCurve) {
  for (const bool probit : {false, true}) {
    const double mu = 400, s = 20;
    const double z90 = probit ? wa::normal_quantile(0.9) : std::log(9.0);
    int cover10 = 0, cover50 = 0, cover90 = 0;
    for (std::uint32_t seed = 1; seed <= 100; ++seed) {
      const auto fit = wa::fit_outcomes(outcome_draw(mu, s, 40, probit, seed), probit ? "probit" : "logit");
      ASSERT_EQ(fit.speeds.size(), 3u);
      cover10 += inside(mu - s * z90, fit.speeds[0].low, fit.speeds[0].high) ? 1 : 0;
      cover50 += inside(mu, fit.speeds[1].low, fit.speeds[1].high) ? 1 : 0;
      cover90 += inside(mu + s * z90, fit.speeds[2].low, fit.speeds[2].high) ? 1 : 0;
    }
    std::printf("%s: coverage of 100 draws of 40 shots: V10 %d, V50 %d, V90 %d\n", probit ? "probit" : "logit",
                cover10, cover50, cover90);
    EXPECT_GE(cover50, 90);
    EXPECT_GE(cover10, 85);
    EXPECT_GE(cover90, 85);
  }
}

TEST(OutcomeFit, OverlappingOutcomesGiveAFiniteMaximum) {
  const std::vector<wa::OutcomeShot> shots{{1, 100, false, true, ""}, {1, 110, false, true, ""},
                                           {1, 120, true, true, ""},  {1, 125, false, true, ""},
                                           {1, 130, true, true, ""},  {1, 140, false, true, ""},
                                           {1, 150, true, true, ""},  {1, 160, true, true, ""}};
  const auto f = wa::fit_outcomes(shots);
  EXPECT_FALSE(f.separated);
  EXPECT_TRUE(std::isfinite(f.scale_m_s));
  EXPECT_GT(f.location_m_s, 110);
  EXPECT_LT(f.location_m_s, 150);
  EXPECT_LT(f.speeds[0].v_m_s, f.speeds[1].v_m_s);
  EXPECT_LT(f.speeds[1].v_m_s, f.speeds[2].v_m_s);
  for (const auto& e : f.speeds) EXPECT_TRUE(inside(e.v_m_s, e.low, e.high));
  // The maximum: the score equations of the logistic model vanish there.
  double d_mu = 0;
  for (const auto& s : shots) {
    const double p = wa::perforation_probability(s.vi_m_s, f.location_m_s, f.scale_m_s, "logit");
    d_mu += (s.perforated ? 1.0 : 0.0) - p;
  }
  EXPECT_NEAR(d_mu, 0.0, 1e-4);
}

TEST(OutcomeFit, SeparatedOutcomesPutV50InTheGap) {
  // A deterministic simulation: every stop below every perforation.
  std::vector<wa::OutcomeShot> shots;
  for (double v : {150.0, 180.0, 190.0, 195.0}) shots.push_back({1, v, false, true, ""});
  for (double v : {200.0, 210.0, 250.0, 300.0}) shots.push_back({1, v, true, true, ""});
  const auto f = wa::fit_outcomes(shots, "probit");
  EXPECT_TRUE(f.separated);
  EXPECT_TRUE(std::isnan(f.scale_m_s));
  EXPECT_DOUBLE_EQ(f.speeds[1].v_m_s, 197.5);
  EXPECT_LT(f.speeds[1].low, 195.0);
  EXPECT_GT(f.speeds[1].high, 200.0);
  EXPECT_GT(f.speeds[1].low, 150.0);
  EXPECT_LT(f.speeds[1].high, 300.0);
  const nlohmann::json j = wa::to_json(f);
  EXPECT_EQ(j.at("v50_m_s").get<double>(), 197.5);
  EXPECT_TRUE(j.at("v10_ci95_m_s")[0].is_number());
  EXPECT_TRUE(j.at("v90_ci95_m_s")[1].is_number());
}

TEST(OutcomeFit, OnlyPerforationsBoundFromAboveOnly) {
  std::vector<wa::OutcomeShot> shots;
  for (double v : {175.0, 185.0, 213.0, 226.0, 294.0}) shots.push_back({1, v, true, true, ""});
  const auto f = wa::fit_outcomes(shots);
  for (const auto& e : f.speeds) {
    EXPECT_TRUE(std::isnan(e.v_m_s));
    EXPECT_TRUE(std::isnan(e.low));
  }
  EXPECT_TRUE(std::isfinite(f.speeds[0].high));  // V10 and V50 are bounded from above ...
  EXPECT_TRUE(std::isfinite(f.speeds[1].high));
  EXPECT_LT(f.speeds[1].high, 400.0);
  // ... V90 is not: P = 0.9 at every speed explains 5 perforations (0.9^5 > e^-1.92)
  EXPECT_TRUE(std::isnan(f.speeds[2].high));
  EXPECT_NE(f.note.find("from above only"), std::string::npos) << f.note;
  EXPECT_THROW(wa::fit_outcomes(shots, "cauchit"), wa::InputError);
}

TEST(OutcomeFit, ReadsTheReferenceTablesByTheirResidualVelocityColumn) {
  const std::string data = reference_data_dir() + "/fsp_paper_simulation.csv";
  if (!fs::exists(data)) GTEST_SKIP() << "reference data not found: " << data;
  const auto shots = wa::read_outcome_csv(data, "vr_paper_sim_m_s");
  const auto fits = wa::fit_outcomes_all(shots);
  ASSERT_EQ(fits.size(), 3u);  // 1, 2 and 4 layers, each with stops and perforations
  for (const auto& f : fits) {
    EXPECT_GT(f.stops, 0);
    EXPECT_GT(f.perforations, 0);
    EXPECT_TRUE(inside(f.speeds[1].v_m_s, f.highest_stop_m_s, f.lowest_perforation_m_s));
  }
  EXPECT_THROW(wa::read_outcome_csv(data, "vr_m_s"), wa::InputError);  // neither outcome nor vr_m_s
}
