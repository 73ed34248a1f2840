// Strength scatter (materials/strength_scatter.hpp): the Weibull law against its closed forms,
// and the draws a fabric gets from it.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "io/scenario.hpp"
#include "materials/strength_scatter.hpp"
#include "solver/simulation.hpp"
#include "support/test_patch.hpp"

using namespace weft;

namespace {
// Moments of the factor at length l by the midpoint rule over u in (0, 1) (the inverse CDF is
// smooth inside; its log singularity at 1 is integrable and the rule converges to 1e-6 here).
struct Moments { double mean, log_mean, log_var; };
Moments moments(const WeibullStrength& w, double length, int n = 2000000) {
  double s = 0, sl = 0, sl2 = 0;
  for (int k = 0; k < n; ++k) {
    const double f = w.factor((k + 0.5) / n, length);
    s += f; sl += std::log(f); sl2 += std::log(f) * std::log(f);
  }
  return {s / n, sl / n, sl2 / n - (sl / n) * (sl / n)};
}

std::vector<double> fabric_factors(const Simulation& sim) {
  std::vector<double> w;
  for (std::size_t i = 0; i < sim.particles.size(); ++i)
    if (sim.particles.kind[i] == static_cast<std::uint8_t>(ParticleKind::fabric) && sim.bonds.chain_bars[i] > 0)
      w.push_back(sim.particles.strength[i]);
  return w;
}
}  // namespace

// Mean 1 at the gauge length; the variance of ln w is pi^2 / (6 m^2) (Gumbel); a segment twice
// as long is weaker by 2^(-1/m) in every quantile (weakest link of two independent halves).
TEST(WeibullStrength, MatchesItsClosedForms) {
  for (const double m : {4.0, 12.0, 20.0}) {
    const WeibullStrength w{m, 0.02};
    const Moments at_gauge = moments(w, 0.02);
    EXPECT_NEAR(at_gauge.mean, 1.0, 1e-5) << m;
    EXPECT_NEAR(at_gauge.log_var, std::numbers::pi * std::numbers::pi / (6 * m * m), 1e-4) << m;
    const Moments twice = moments(w, 0.04);
    EXPECT_NEAR(twice.mean, std::pow(2.0, -1.0 / m), 1e-5) << m;
    // weakest link: P(two halves both survive w) = P(one segment of twice the length survives w)
    for (const double f : {0.6, 0.9, 1.1}) {
      const double survive_half = std::exp(-std::pow(f / w.scale(0.02), m));
      const double survive_whole = std::exp(-std::pow(f / w.scale(0.04), m));
      EXPECT_NEAR(survive_half * survive_half, survive_whole, 1e-12) << m << " " << f;
    }
  }
}

TEST(WeibullStrength, UniformVariatesAreInsideTheIntervalAndDependOnSeedAndIndexOnly) {
  double sum = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = uniform_variate(7, static_cast<std::uint64_t>(i));
    ASSERT_GT(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_NEAR(sum / n, 0.5, 4 * std::sqrt(1.0 / 12 / n));
  EXPECT_EQ(uniform_variate(7, 123), uniform_variate(7, 123));
  EXPECT_NE(uniform_variate(7, 123), uniform_variate(8, 123));
  EXPECT_NE(uniform_variate(7, 123), uniform_variate(7, 124));
}

// A fabric's draws: none without scatter (every factor exactly 1, so the run is today's to the
// bit); with it, sample mean and modulus as drawn; the same seed gives the same fabric, another
// seed another; coarse yarns (k = 2, chain bars twice as long) are weaker by 2^(-1/m) on average.
TEST(StrengthScatter, AFabricDrawsItsFactorsFromTheLaw) {
  Scenario s = scenario_from_string(test::test_patch_toml("scatter"), "scatter.toml");
  {
    const Simulation off(s);
    for (const double w : fabric_factors(off)) ASSERT_EQ(w, 1.0);
  }
  s.physics.strength_scatter = "weibull";
  s.physics.strength_weibull_modulus = 12;
  const Simulation a(s), b(s);
  const std::vector<double> wa = fabric_factors(a);
  ASSERT_GT(wa.size(), 1000u);
  EXPECT_EQ(wa, fabric_factors(b));
  double sum = 0, sl = 0, sl2 = 0;
  for (const double w : wa) { sum += w; sl += std::log(w); sl2 += std::log(w) * std::log(w); }
  const double n = static_cast<double>(wa.size());
  const double m = 12, sd = std::tgamma(1 + 2 / m) / std::pow(std::tgamma(1 + 1 / m), 2) - 1;  // relative variance
  // (the generated chain bars are of two lengths, flat and crimped, around the gauge's mean)
  EXPECT_NEAR(sum / n, 1.0, 4 * std::sqrt(sd / n) + 0.01);
  const double m_est = std::numbers::pi / std::sqrt(6 * (sl2 / n - (sl / n) * (sl / n)));
  EXPECT_NEAR(m_est, m, 0.12 * m);
  s.physics.strength_seed = 2;
  EXPECT_NE(wa, fabric_factors(Simulation(s)));
  s.physics.strength_seed = 1;
  s.fabric.yarn_scale = 2;
  const std::vector<double> coarse = fabric_factors(Simulation(s));
  double cs = 0;
  for (const double w : coarse) cs += w;
  EXPECT_NEAR(cs / coarse.size() / (sum / n), std::pow(2.0, -1 / m), 0.02);  // (no scaling: 1)
}
