// Tests of the residual-velocity correlation, reference section 2.5 / Appendix A (eqs 2.1-2.6).
#include "analysis/residual_velocity_fit.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#ifndef WEFT_SOURCE_DIR
#define WEFT_SOURCE_DIR "."
#endif

namespace wa = weft::analysis;
namespace fs = std::filesystem;

namespace {

// Gaussian noise from std::mt19937 (its output sequence is fixed by the C++ standard) through
// our own Box-Muller transform, so the synthetic data are the same with every standard
// library (std::normal_distribution's algorithm is implementation-defined).
class Gaussian {
 public:
  explicit Gaussian(std::uint32_t seed) : gen_(seed) {}
  double operator()() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    const double u1 = uniform(), u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
    have_spare_ = true;
    return r * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  double uniform() { return (static_cast<double>(gen_()) + 0.5) / 4294967296.0; }  // (0, 1)
  std::mt19937 gen_;
  double spare_ = 0;
  bool have_spare_ = false;
};

constexpr double kV0 = 40, kAlpha = 150, kBeta = 2.5;  // "true" synthetic parameters

// 15 impact speeds 150..500 m/s (V50 = 165.4 m/s, so the first is a non-penetration) with Vr
// from eq 2.1 plus N(0, sigma^2) noise on the penetrations, clipped at 0.
std::vector<wa::ImpactPoint> synthetic_points(double sigma, std::uint32_t seed = 20240611u) {
  Gaussian noise(seed);
  std::vector<wa::ImpactPoint> pts;
  for (int k = 0; k < 15; ++k) {
    const double vi = 150.0 + 25.0 * k;
    double vr = wa::correlation_vr(vi, kV0, kAlpha, kBeta);
    if (vr > 0) vr = std::max(0.0, vr + sigma * noise());
    pts.push_back({1, vi, vr, "", ""});
  }
  return pts;
}

// The unclipped expression of eq 2.1.
double eq21(double vi, double v0, double alpha, double beta) {
  return vi * (1.0 - std::exp(-beta * (vi / alpha - 1.0)) - v0 / vi);
}

double rel(double got, double want) { return std::abs(got - want) / std::abs(want); }

std::string reference_data_dir() {
  if (const char* env = std::getenv("WEFT_REFERENCE_DATA"); env != nullptr && *env != '\0') {
    return env;
  }
  return std::string(WEFT_SOURCE_DIR) + "/../shared/reference/data";
}

// Writes `text` to a fresh file in the temporary directory and returns its path.
std::string write_temp(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("weft_rvfit_" + name);
  std::ofstream(p) << text;
  return p.string();
}

// The InputError message thrown by `f`, or "" (and a test failure) if none is thrown.
template <class F>
std::string input_error_message(F&& f) {
  try {
    f();
  } catch (const wa::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return "";
}

}  // namespace

// ----- eq 2.1 / eq 2.6 -----------------------------------------------------------------------

TEST(ResidualVelocityCorrelation, V50SatisfiesEq21AndEq26) {
  struct P { double v0, alpha, beta; };
  for (const P p : {P{40, 150, 2.5}, P{36, 99.8, 1.77}, P{44, 172, 2.61}, P{60, 304, 5.97},
                    P{5, 50, 20}, P{100, 50, 0.5}, P{1e-3, 200, 0.1}}) {
    const double v50 = wa::correlation_v50(p.v0, p.alpha, p.beta);
    SCOPED_TRACE(testing::Message() << "v0=" << p.v0 << " alpha=" << p.alpha << " beta=" << p.beta
                                    << " V50=" << v50);
    ASSERT_TRUE(std::isfinite(v50));
    EXPECT_GT(v50, p.v0);
    EXPECT_GE(v50, p.alpha);
    EXPECT_NEAR(eq21(v50, p.v0, p.alpha, p.beta), 0.0, 1e-9);                       // eq 2.1
    EXPECT_NEAR(v50, p.alpha - p.alpha / p.beta * std::log(1.0 - p.v0 / v50), 1e-9 * v50);  // eq 2.6
  }
  EXPECT_DOUBLE_EQ(wa::correlation_v50(0.0, 120.0, 3.0), 120.0);  // V0 = 0: V50 = alpha
  EXPECT_TRUE(std::isnan(wa::correlation_v50(40, -1, 2)));
  EXPECT_TRUE(std::isnan(wa::correlation_v50(-1, 100, 2)));
}

TEST(ResidualVelocityCorrelation, VrIsClippedAndContinuousAtV50) {
  const double v50 = wa::correlation_v50(kV0, kAlpha, kBeta);
  EXPECT_EQ(wa::correlation_vr(0.5 * kAlpha, kV0, kAlpha, kBeta), 0.0);
  EXPECT_EQ(wa::correlation_vr(kAlpha, kV0, kAlpha, kBeta), 0.0);
  EXPECT_EQ(wa::correlation_vr(v50 * (1 - 1e-9), kV0, kAlpha, kBeta), 0.0);
  EXPECT_LE(wa::correlation_vr(v50, kV0, kAlpha, kBeta), 1e-9);
  const double just_above = wa::correlation_vr(v50 * (1 + 1e-9), kV0, kAlpha, kBeta);
  EXPECT_GT(just_above, 0.0);
  EXPECT_LT(just_above, 1e-5);
  // Far above V50 eq 2.1 tends to Vi - V0.
  EXPECT_NEAR(wa::correlation_vr(1e5, kV0, kAlpha, kBeta), 1e5 - kV0, 1e-6);
  EXPECT_NEAR(wa::correlation_vr(400, kV0, kAlpha, kBeta), eq21(400, kV0, kAlpha, kBeta), 1e-12);
  EXPECT_TRUE(std::isnan(wa::correlation_vr(400, kV0, kAlpha, 0.0)));
}

// ----- least squares -------------------------------------------------------------------------

TEST(ResidualVelocityLeastSquares, RecoversNoiseFreeParameters) {
  const auto pts = synthetic_points(0.0);
  const wa::CorrelationFit f = wa::fit_least_squares(pts, kV0);
  const double v50 = wa::correlation_v50(kV0, kAlpha, kBeta);
  EXPECT_EQ(f.method, "least_squares");
  EXPECT_EQ(f.v0_m_s, kV0);
  EXPECT_LT(rel(f.alpha_m_s, kAlpha), 1e-6) << f.alpha_m_s;
  EXPECT_LT(rel(f.beta, kBeta), 1e-6) << f.beta;
  EXPECT_LT(rel(f.v50_m_s, v50), 1e-6) << f.v50_m_s;
  EXPECT_LT(f.rms_m_s, 1e-6);
  EXPECT_EQ(f.points_used, 15);
  EXPECT_EQ(f.points_skipped, 0);
}

TEST(ResidualVelocityLeastSquares, RecoversParametersFromNoisyData) {
  const auto pts = synthetic_points(3.0);
  const wa::CorrelationFit f = wa::fit_least_squares(pts, kV0);
  const double v50 = wa::correlation_v50(kV0, kAlpha, kBeta);
  std::printf("noisy synthetic fit: alpha %.3f +- %.3f, beta %.4f +- %.4f, V50 %.3f +- %.3f "
              "(true V50 %.3f), rms %.3f m/s\n",
              f.alpha_m_s, f.alpha_se, f.beta, f.beta_se, f.v50_m_s, f.v50_se, v50, f.rms_m_s);
  EXPECT_LT(rel(f.alpha_m_s, kAlpha), 0.03);
  EXPECT_LT(rel(f.beta, kBeta), 0.10);
  EXPECT_LT(rel(f.v50_m_s, v50), 0.02);
  ASSERT_TRUE(wa::uncertainties_available(f));
  ASSERT_TRUE(std::isfinite(f.v50_se));
  EXPECT_LT(std::abs(f.alpha_m_s - kAlpha), 3 * f.alpha_se);
  EXPECT_LT(std::abs(f.beta - kBeta), 3 * f.beta_se);
  EXPECT_LT(std::abs(f.v50_m_s - v50), 3 * f.v50_se);
  EXPECT_GT(f.rms_m_s, 1.0);  // the noise is really there (sigma = 3 m/s)
  EXPECT_LT(f.rms_m_s, 5.0);
  // V50 is consistent with (V0, alpha, beta) through eq 2.6.
  EXPECT_NEAR(f.v50_m_s, wa::correlation_v50(f.v0_m_s, f.alpha_m_s, f.beta), 1e-9 * f.v50_m_s);
}

TEST(ResidualVelocityLeastSquares, FreeV0RecoversNoiseFreeParameters) {
  const auto pts = synthetic_points(0.0);
  const wa::CorrelationFit f = wa::fit_least_squares_free_v0(pts);
  EXPECT_LT(rel(f.v0_m_s, kV0), 1e-5) << f.v0_m_s;
  EXPECT_LT(rel(f.alpha_m_s, kAlpha), 1e-5) << f.alpha_m_s;
  EXPECT_LT(rel(f.beta, kBeta), 1e-5) << f.beta;
  // fit_all without V0 fits V0 too when a group has at least 4 points ...
  const auto fits = wa::fit_all(pts, "least_squares");
  ASSERT_EQ(fits.size(), 1u);
  EXPECT_LT(rel(fits[0].v0_m_s, kV0), 1e-5);
  // ... and uses V0 = 0 for fewer.
  const std::vector<wa::ImpactPoint> three(pts.begin() + 4, pts.begin() + 7);
  const auto small = wa::fit_all(three, "least_squares");
  ASSERT_EQ(small.size(), 1u);
  EXPECT_EQ(small[0].v0_m_s, 0.0);
  EXPECT_DOUBLE_EQ(small[0].v50_m_s, small[0].alpha_m_s);  // eq 2.6 with V0 = 0
}

TEST(ResidualVelocityLeastSquares, TooFewPointsGiveNaNUncertainties) {
  const std::vector<wa::ImpactPoint> two{{2, 250, 150, "", ""}, {2, 350, 280, "", ""}};
  const wa::CorrelationFit f = wa::fit_least_squares(two, 40);
  EXPECT_TRUE(std::isfinite(f.alpha_m_s));
  EXPECT_TRUE(std::isnan(f.alpha_se));
  EXPECT_TRUE(std::isnan(f.beta_se));
  EXPECT_TRUE(std::isnan(f.v50_se));
  EXPECT_FALSE(wa::uncertainties_available(f));
  const nlohmann::json j = wa::to_json(f);
  EXPECT_TRUE(j.at("alpha_se_m_s").is_null());
  EXPECT_TRUE(j.at("beta_se").is_null());
  EXPECT_TRUE(j.at("v50_se_m_s").is_null());
  EXPECT_TRUE(j.at("alpha_m_s").is_number());
}

TEST(ResidualVelocityLeastSquares, GroupsByLayersAndGroup) {
  auto pts = synthetic_points(0.0);
  auto other = pts;
  for (auto& p : other) p.group = "clamped";
  auto four = pts;
  for (auto& p : four) p.layers = 4;
  pts.insert(pts.end(), other.begin(), other.end());
  pts.insert(pts.begin(), four.begin(), four.end());
  pts.push_back({1, -5, 0, "", ""});  // invalid: skipped and counted
  const auto fits = wa::fit_all(pts, "least_squares", 40.0);
  ASSERT_EQ(fits.size(), 3u);
  EXPECT_EQ(fits[0].layers, 1);
  EXPECT_EQ(fits[0].group, "");
  EXPECT_EQ(fits[0].points_skipped, 1);
  EXPECT_EQ(fits[1].layers, 1);
  EXPECT_EQ(fits[1].group, "clamped");
  EXPECT_EQ(fits[2].layers, 4);
  for (const auto& f : fits) EXPECT_LT(rel(f.alpha_m_s, kAlpha), 1e-6);
}

// ----- reference procedure -------------------------------------------------------------------

// Table 2.4 (fsp_two_fixed_two_free_fit.csv): 1 layer alpha 99.8, beta 1.77; 2 layers 172,
// 2.61; 4 layers 304, 5.97. The reference procedure on fsp_two_fixed_two_free.csv gives
//   1 layer : alpha  99.97 m/s, beta 1.780  (8 points used)
//   2 layers: alpha 172.64 m/s, beta 2.619  (8 points used)
//   4 layers: alpha 304.30 m/s, beta 6.011  (6 points used)
// i.e. within 0.4 % (alpha) and 0.7 % (beta) of the table. Least squares with the same V0
// (36, 44, 60 m/s) gives
//   1 layer : no interior minimum, alpha and beta -> 0 (about 1e-10), V50 70.2 m/s, rms 11.50
//             (reference procedure: 15.58), standard errors NaN
//   2 layers: alpha 227.0 +- 9.4, beta 5.93 +- 1.43, V50 235.0 +- 7.7, rms 15.67 (24.87)
//   4 layers: alpha 300.4 +- 3.9, beta 5.60 +- 0.41, V50 311.9 +- 3.1, rms  5.30 ( 5.99)
// (confirmed by a dense grid scan of the sum of squares).
TEST(ResidualVelocityReference, ReproducesTable24) {
  const std::string dir = reference_data_dir();
  const std::string data = dir + "/fsp_two_fixed_two_free.csv";
  const std::string table = dir + "/fsp_two_fixed_two_free_fit.csv";
  if (!fs::exists(data) || !fs::exists(table)) {
    GTEST_SKIP() << "reference data not found in '" << dir << "' (set WEFT_REFERENCE_DATA)";
  }
  const auto points = wa::read_impact_csv(data);
  const auto v0_v50 = wa::read_v0_v50_csv(table);
  const auto fits = wa::fit_all(points, "reference", v0_v50);
  const auto lsq = wa::fit_all(points, "least_squares", table);
  const std::map<int, std::pair<double, double>> expected{
      {1, {99.8, 1.77}}, {2, {172, 2.61}}, {4, {304, 5.97}}};
  ASSERT_EQ(fits.size(), 3u);
  ASSERT_EQ(lsq.size(), 3u);
  for (std::size_t i = 0; i < fits.size(); ++i) {
    const auto& f = fits[i];
    ASSERT_TRUE(expected.count(f.layers)) << f.layers;
    const auto [alpha, beta] = expected.at(f.layers);
    std::printf("%d layer(s) reference: alpha %.2f (table %.1f) beta %.3f (table %.2f) "
                "rms %.2f m/s, %d used / %d skipped\n",
                f.layers, f.alpha_m_s, alpha, f.beta, beta, f.rms_m_s, f.points_used,
                f.points_skipped);
    EXPECT_LT(rel(f.alpha_m_s, alpha), 0.02) << f.layers << " layers";
    EXPECT_LT(rel(f.beta, beta), 0.05) << f.layers << " layers";
    EXPECT_EQ(f.v0_m_s, v0_v50.at(f.layers).first);
    EXPECT_EQ(f.v50_m_s, v0_v50.at(f.layers).second);
    // Least squares with the same V0 minimises the squared residuals, so it cannot do worse.
    const auto& l = lsq[i];
    ASSERT_EQ(l.layers, f.layers);
    std::printf("%d layer(s) least squares (V0 %.0f): alpha %.2f +- %.2f, beta %.3f +- %.3f, "
                "V50 %.2f +- %.2f, rms %.2f m/s\n",
                l.layers, l.v0_m_s, l.alpha_m_s, l.alpha_se, l.beta, l.beta_se, l.v50_m_s,
                l.v50_se, l.rms_m_s);
    EXPECT_LE(l.rms_m_s, f.rms_m_s + 1e-9);
  }
}

TEST(ResidualVelocityReference, NeedsV0AndV50) {
  const auto pts = synthetic_points(0.0);
  EXPECT_THROW(wa::fit_all(pts, "reference"), wa::InputError);
  EXPECT_THROW(wa::fit_all(pts, "reference", 40.0), wa::InputError);
  EXPECT_THROW(wa::fit_all(pts, "polynomial", 40.0, 165.0), wa::InputError);
  EXPECT_THROW(wa::fit_all(pts, "reference", std::map<int, std::pair<double, double>>{{2, {40, 165}}}),
               wa::InputError);  // no entry for 1 layer
  // On exact eq 2.1 data with the true V0 and V50, eqs 2.2-2.4 return the true alpha and beta.
  const double v50 = wa::correlation_v50(kV0, kAlpha, kBeta);
  const auto fits = wa::fit_all(pts, "reference", kV0, v50);
  ASSERT_EQ(fits.size(), 1u);
  EXPECT_LT(rel(fits[0].alpha_m_s, kAlpha), 1e-9);
  EXPECT_LT(rel(fits[0].beta, kBeta), 1e-9);
  EXPECT_EQ(fits[0].points_used, 14);   // the non-penetration at 150 m/s gives no alpha
  EXPECT_EQ(fits[0].points_skipped, 1);

  // A point whose log argument 1 - Vr/Vi - V0/Vi (eq 2.3) is non-positive is skipped.
  auto with_bad = pts;
  with_bad.push_back({1, 200, 170, "", ""});  // 1 - 0.85 - 0.2 < 0
  const wa::CorrelationFit g = wa::fit_reference_procedure(with_bad, kV0, v50);
  EXPECT_EQ(g.points_used, 14);
  EXPECT_EQ(g.points_skipped, 2);
  EXPECT_LT(rel(g.alpha_m_s, kAlpha), 1e-9);
  EXPECT_TRUE(std::isnan(g.v50_se));  // V50 is prescribed
  EXPECT_TRUE(wa::uncertainties_available(g));
  EXPECT_THROW(wa::fit_reference_procedure(pts, 0.0, v50), wa::InputError);
  EXPECT_THROW(wa::fit_reference_procedure(pts, kV0, kV0), wa::InputError);
}

// ----- CSV input and JSON output -------------------------------------------------------------

TEST(ResidualVelocityCsv, ReadsColumnsInAnyOrderWithGroups) {
  const std::string path = write_temp("ok.csv",
                                      "# a comment\n"
                                      "\n"
                                      "vr_m_s, type ,note,vi_m_s,layers\r\n"
                                      "127,free,x,185,1\r\n"
                                      "  # indented comment\n"
                                      "0,\"clamped\",,150,2\n"
                                      "\n");
  const auto pts = wa::read_impact_csv(path);
  fs::remove(path);
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_EQ(pts[0].layers, 1);
  EXPECT_EQ(pts[0].vi_m_s, 185);
  EXPECT_EQ(pts[0].vr_m_s, 127);
  EXPECT_EQ(pts[0].group, "free");
  EXPECT_EQ(pts[1].layers, 2);
  EXPECT_EQ(pts[1].group, "clamped");

  const std::string plain = write_temp("plain.csv", "layers,vi_m_s,vr_m_s\n4,339,113\n");
  const auto p2 = wa::read_impact_csv(plain);
  fs::remove(plain);
  ASSERT_EQ(p2.size(), 1u);
  EXPECT_EQ(p2[0].group, "");
}

TEST(ResidualVelocityCsv, MissingColumnNamesFileAndLine) {
  const std::string path = write_temp("nocol.csv", "# header on line 2\nlayers,vi_m_s\n1,185\n");
  const std::string msg = input_error_message([&] { wa::read_impact_csv(path); });
  fs::remove(path);
  EXPECT_NE(msg.find("weft_rvfit_nocol.csv"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("vr_m_s"), std::string::npos) << msg;
}

TEST(ResidualVelocityCsv, NonNumericValueNamesFileAndLine) {
  const std::string path =
      write_temp("nonnum.csv", "layers,vi_m_s,vr_m_s\n1,185,127\n\n1,fast,124\n");
  const std::string msg = input_error_message([&] { wa::read_impact_csv(path); });
  fs::remove(path);
  EXPECT_NE(msg.find("weft_rvfit_nonnum.csv"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("fast"), std::string::npos) << msg;

  const std::string layers = write_temp("layers.csv", "layers,vi_m_s,vr_m_s\n1.5,185,127\n");
  const std::string msg2 = input_error_message([&] { wa::read_impact_csv(layers); });
  fs::remove(layers);
  EXPECT_NE(msg2.find("line 2"), std::string::npos) << msg2;

  const std::string shortrow = write_temp("short.csv", "layers,vi_m_s,vr_m_s\n1,185\n");
  const std::string msg3 = input_error_message([&] { wa::read_impact_csv(shortrow); });
  fs::remove(shortrow);
  EXPECT_NE(msg3.find("line 2"), std::string::npos) << msg3;
}

TEST(ResidualVelocityCsv, MissingFileNamesFile) {
  // A missing file has no line to name; the message names the file.
  const std::string path = (fs::temp_directory_path() / "weft_rvfit_does_not_exist.csv").string();
  const std::string msg = input_error_message([&] { wa::read_impact_csv(path); });
  EXPECT_NE(msg.find("weft_rvfit_does_not_exist.csv"), std::string::npos) << msg;
  EXPECT_THROW(wa::read_v0_v50_csv(path), wa::InputError);
}

TEST(ResidualVelocityCsv, ReadsV0V50Table) {
  const std::string path = write_temp("v0v50.csv",
                                      "# comment\nlayers,v0_m_s,alpha_m_s,beta,v50_m_s\n"
                                      "1,36,99.8,1.77,120\n2,44,172,2.61,190\n");
  const auto t = wa::read_v0_v50_csv(path);
  fs::remove(path);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t.at(1), std::make_pair(36.0, 120.0));
  EXPECT_EQ(t.at(2), std::make_pair(44.0, 190.0));

  const std::string dup = write_temp("dup.csv", "layers,v0_m_s,v50_m_s\n1,36,120\n1,40,130\n");
  const std::string msg = input_error_message([&] { wa::read_v0_v50_csv(dup); });
  fs::remove(dup);
  EXPECT_NE(msg.find("line 3"), std::string::npos) << msg;
}

TEST(ResidualVelocityJson, WritesAllKeys) {
  const auto f = wa::fit_least_squares(synthetic_points(3.0), kV0);
  const nlohmann::json j = wa::to_json(f);
  for (const char* key : {"layers", "group", "method", "v0_m_s", "alpha_m_s", "beta", "v50_m_s",
                          "rms_m_s", "alpha_se_m_s", "beta_se", "v50_se_m_s", "points_used",
                          "points_skipped"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j.size(), 13u);
  EXPECT_EQ(j.at("method"), "least_squares");
  EXPECT_DOUBLE_EQ(j.at("alpha_m_s").get<double>(), f.alpha_m_s);
  EXPECT_EQ(j.at("points_used").get<int>(), 15);
}
