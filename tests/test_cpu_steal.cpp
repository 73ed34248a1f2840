// The steal and idle shares of the machine's CPU time (core/cpu_steal.hpp), from /proc/stat texts
// written out here: the fields are summed as the kernel's proc(5) page defines them.
#include "core/cpu_steal.hpp"

#include <gtest/gtest.h>

namespace {

// Two readings of a 2-CPU machine, as /proc/stat prints them (intr and the per-CPU lines
// shortened): over the interval 300 user, 20 nice, 40 system, 100 idle, 10 iowait, 5 irq,
// 25 softirq and 100 steal ticks (guest, inside user, 7), 600 in all.
constexpr const char* kBefore =
    "cpu  1000 50 200 5000 30 10 20 400 0 0\n"
    "cpu0 500 25 100 2500 15 5 10 200 0 0\n"
    "cpu1 500 25 100 2500 15 5 10 200 0 0\n"
    "intr 12345 0 0\n";
constexpr const char* kAfter =
    "cpu  1300 70 240 5100 40 15 45 500 7 0\n"
    "cpu0 650 35 120 2550 20 8 22 250 3 0\n"
    "cpu1 650 35 120 2550 20 7 23 250 4 0\n";

TEST(CpuSteal, SumsTheFieldsOfTheAggregateLineAsProcFiveDefinesThem) {
  const auto t = weft::parse_proc_stat(kBefore);
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->busy, 1000u + 50 + 200 + 10 + 20);  // user nice system irq softirq
  EXPECT_EQ(t->idle, 5000u + 30);                  // idle iowait
  EXPECT_EQ(t->steal, 400u);
  EXPECT_EQ(t->total(), 1280u + 5030 + 400);
}

TEST(CpuSteal, SharesOfAnIntervalAreTheDifferencesOverAllTicks) {
  const auto s = weft::cpu_shares(weft::parse_proc_stat(kBefore), weft::parse_proc_stat(kAfter));
  ASSERT_TRUE(s.has_value());
  EXPECT_DOUBLE_EQ(s->steal, 100.0 / 600.0);
  EXPECT_DOUBLE_EQ(s->idle, 110.0 / 600.0);
}

TEST(CpuSteal, FindsTheAggregateLineWhereverItIsAndIgnoresThePerCpuLines) {
  const auto t = weft::parse_proc_stat("cpu0 1 2 3 4 5 6 7 8\ncpu  10 0 0 20 0 0 0 5 0 0\n");
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->busy, 10u);
  EXPECT_EQ(t->idle, 20u);
  EXPECT_EQ(t->steal, 5u);
}

TEST(CpuSteal, GivesNothingForTextsWithoutAnAggregateLineOfEightFields) {
  EXPECT_FALSE(weft::parse_proc_stat("").has_value());
  EXPECT_FALSE(weft::parse_proc_stat("cpu0 1 2 3 4 5 6 7 8\n").has_value());
  EXPECT_FALSE(weft::parse_proc_stat("cpu  1 2 3 4 5 6 7\n").has_value());  // a kernel without steal
  EXPECT_FALSE(weft::parse_proc_stat("cpu  1 2 x 4 5 6 7 8\n").has_value());
  EXPECT_FALSE(weft::parse_proc_stat("cpuX 1 2 3 4 5 6 7 8\n").has_value());
}

TEST(CpuSteal, GivesNothingWhenNoTickPassedOrAReadingIsMissingOrWentBack) {
  const auto a = weft::parse_proc_stat(kBefore), b = weft::parse_proc_stat(kAfter);
  EXPECT_FALSE(weft::cpu_shares(a, a).has_value());
  EXPECT_FALSE(weft::cpu_shares(b, a).has_value());
  EXPECT_FALSE(weft::cpu_shares(std::nullopt, b).has_value());
  EXPECT_FALSE(weft::cpu_shares(a, std::nullopt).has_value());
  // a counter that went back while the total grew (a CPU taken offline): nothing, not a negative share
  const auto c = weft::parse_proc_stat("cpu  2000 50 200 5000 30 10 20 300 0 0\n");
  EXPECT_FALSE(weft::cpu_shares(a, c).has_value());
}

TEST(CpuSteal, ReadsThisMachinesCountersWhereThereAreAny) {
  const auto a = weft::read_cpu_ticks();
  if (!a) GTEST_SKIP() << "no /proc/stat here";
  EXPECT_GT(a->total(), 0u);
  volatile double x = 0;
  const auto b0 = weft::read_cpu_ticks();
  // (spin until a tick passes, at most about a second of work)
  std::optional<weft::CpuShares> s;
  for (int k = 0; k < 200 && !s; ++k) {
    for (int m = 0; m < 1000000; ++m) x = x + 1.0;
    s = weft::cpu_shares(b0, weft::read_cpu_ticks());
  }
  ASSERT_TRUE(s.has_value());
  EXPECT_GE(s->steal, 0.0);
  EXPECT_LE(s->steal + s->idle, 1.0);
}

}  // namespace
