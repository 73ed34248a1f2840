// Loops cut among the threads by their measured speeds (core/thread_split.hpp): the ranges tile the
// items, the cuts move toward equal times and stay within their bounds, and the per-grain sums do
// not depend on the cuts. That a whole run does not depend on them is
// Impact.HowTheLoopsAreCutAmongTheThreadsChangesNoResult (test_impact.cpp).
#include "core/thread_split.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

using weft::SplitPart;
using weft::ThreadSplit;

namespace {

// The ranges of nt threads over n items: contiguous, in thread order, from 0 to n, every inner cut
// a multiple of the grain.
void expect_tiling(const ThreadSplit& split, std::size_t n, int nt) {
  std::size_t next = 0;
  for (int t = 0; t < nt; ++t) {
    const auto [first, last] = split.range(n, t, nt);
    EXPECT_EQ(first, next) << "thread " << t << " of " << nt << ", n = " << n;
    EXPECT_LE(first, last);
    if (t + 1 < nt) {
      EXPECT_TRUE(last == n || last % ThreadSplit::kGrain == 0) << last;
    }
    next = last;
  }
  EXPECT_EQ(next, n) << nt << " threads, n = " << n;
}

// One call of a loop whose items cost each thread `cost[t]` seconds: every thread's time over its
// range as the split cut it, recorded; then the rebalance.
void call(ThreadSplit& split, std::size_t n, const std::vector<double>& cost) {
  const int nt = static_cast<int>(cost.size());
  for (int t = 0; t < nt; ++t) {
    const auto [first, last] = split.range(n, t, nt);
    split.record(t, nt, static_cast<double>(last - first) / static_cast<double>(n),
                 static_cast<double>(last - first) * cost[t]);
  }
  split.rebalance();
}

}  // namespace

TEST(ThreadSplit, RangesTileTheItemsInThreadOrderWithCutsAtWholeGrains) {
  for (const std::size_t n : {0ul, 1ul, 255ul, 256ul, 257ul, 1000ul, 4096ul, 100003ul})
    for (const int nt : {1, 2, 3, 7}) {
      ThreadSplit split;
      expect_tiling(split, n, nt);  // before any reset: equal
      split.reset(nt);
      expect_tiling(split, n, nt);
      std::vector<double> shares;
      for (int t = 0; t < nt; ++t) shares.push_back(1.0 + 3.0 * t);  // unequal
      split.hold(shares);
      expect_tiling(split, n, nt);
      expect_tiling(split, n, nt + 1);  // another team size: equal, still a tiling
    }
  // equal shares of 100,000 items: cuts at the grain nearest to n t / nt
  ThreadSplit split;
  split.reset(2);
  EXPECT_EQ(split.range(100000, 0, 2).second, 49920u);  // 195 grains (50,000 / 256 = 195.3)
  split.hold({3, 1});
  EXPECT_EQ(split.range(100000, 0, 2).second, 75008u);  // 293 grains (75,000 / 256 = 293.0)
  EXPECT_EQ(split.range(100000, 1, 2), (std::pair<std::size_t, std::size_t>{75008, 100000}));
}

TEST(ThreadSplit, SharesMoveTowardEqualTimes) {
  // Thread 1 takes 1.25 times as long per item: equal times need shares 1.25 : 1.
  ThreadSplit split;
  split.reset(2);
  const std::size_t n = 1 << 20;
  const std::vector<double> cost{1e-9, 1.25e-9};
  for (int k = 0; k < 60; ++k) call(split, n, cost);
  EXPECT_NEAR(split.shares()[0], 1.25 / 2.25, 1e-3);
  EXPECT_NEAR(split.shares()[0] + split.shares()[1], 1.0, 1e-15);
  const auto [a0, a1] = split.range(n, 0, 2);
  const auto [b0, b1] = split.range(n, 1, 2);
  const double t0 = static_cast<double>(a1 - a0) * cost[0], t1 = static_cast<double>(b1 - b0) * cost[1];
  EXPECT_NEAR(t0 / t1, 1.0, 0.01);
  // one call moves a share kGain of the way: from equal shares, the first step is kGain of the gap
  ThreadSplit once;
  once.reset(2);
  call(once, n, cost);
  EXPECT_NEAR(once.shares()[0] - 0.5, ThreadSplit::kGain * (1.25 / 2.25 - 0.5), 1e-6);
  // three threads, the last one twice as slow
  ThreadSplit three;
  three.reset(3);
  for (int k = 0; k < 80; ++k) call(three, n, {1e-9, 1e-9, 2e-9});
  EXPECT_NEAR(three.shares()[0], 0.4, 2e-3);
  EXPECT_NEAR(three.shares()[2], 0.2, 2e-3);
}

TEST(ThreadSplit, NoShareLeavesItsBounds) {
  ThreadSplit split;
  split.reset(2);
  for (int k = 0; k < 100; ++k) call(split, 1 << 20, {1e-9, 100e-9});  // thread 1 a hundred times slower
  EXPECT_NEAR(split.shares()[1], ThreadSplit::kLeast / 2, 1e-6);
  EXPECT_GE(split.shares()[1], ThreadSplit::kLeast / 2 - 1e-12);
}

TEST(ThreadSplit, NothingMovesWithoutWorkOrTimeAndHeldSharesStay) {
  ThreadSplit split;
  split.reset(2);
  split.record(0, 2, 0.5, 1.0);
  split.record(1, 2, 0.5, 0.0);  // no measurable time
  split.rebalance();
  EXPECT_EQ(split.shares(), (std::vector<double>{0.5, 0.5}));
  split.record(0, 2, 0.0, 1.0);  // no work
  split.record(1, 2, 1.0, 1.0);
  split.rebalance();
  EXPECT_EQ(split.shares(), (std::vector<double>{0.5, 0.5}));
  // held: measurements change nothing; released: equal again, and moving
  split.hold({1, 3});
  EXPECT_TRUE(split.held());
  for (int k = 0; k < 10; ++k) call(split, 1 << 20, {1e-9, 2e-9});
  EXPECT_EQ(split.shares(), (std::vector<double>{0.25, 0.75}));
  split.release();
  EXPECT_EQ(split.shares(), (std::vector<double>{0.5, 0.5}));
  call(split, 1 << 20, {1e-9, 2e-9});
  EXPECT_GT(split.shares()[0], 0.5);
  // a team of another size: equal shares for it
  split.record(0, 3, 1.0, 1.0);
  split.rebalance();
  EXPECT_EQ(split.threads(), 3);
  EXPECT_NEAR(split.shares()[2], 1.0 / 3, 1e-15);
  EXPECT_THROW(split.hold({0, 0}), std::invalid_argument);
  EXPECT_THROW(split.hold({1, -1, 1}), std::invalid_argument);
}

TEST(ThreadSplit, CostWeightedRangesCutWhereTheCostDividesAndSnapToGrains) {
  // Items 0..n-1 cost 1 each, but the last quarter cost 9: half the cost (3,072 + 9 * 1,024 =
  // 12,288; half 6,144) lies before item 3,414 (3,072 + 9 * 342 >= 6,144), which snaps to the
  // nearest whole grain, 3,328 (13 grains).
  const std::size_t n = 4096;
  std::vector<double> before(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) before[i + 1] = before[i] + (i >= 3072 ? 9.0 : 1.0);
  auto index_at = [&](double f) {
    std::size_t i = 0;
    while (i < n && before[i] < f * before[n]) ++i;
    return i;
  };
  ThreadSplit split;
  split.reset(2);
  EXPECT_EQ(split.range(n, 0, 2, index_at), (std::pair<std::size_t, std::size_t>{0, 3328}));
  EXPECT_EQ(split.range(n, 1, 2, index_at).second, n);
}

TEST(ThreadSplit, GrainSumsAreTheSameForEveryCut) {
  // Values whose sum depends on the order of adding: per grain, then grain by grain, is one order.
  const std::size_t n = 5000;
  std::vector<double> value(n);
  for (std::size_t i = 0; i < n; ++i) value[i] = std::pow(10.0, static_cast<double>(i % 17) - 8.0) * (i % 3 ? 1 : -1);
  auto sum_with = [&](const std::vector<double>& shares) {
    ThreadSplit split;
    split.hold(shares);
    const std::size_t grains = weft::grains_of(n);
    std::vector<double> partial(grains, 0.0);
    const int nt = static_cast<int>(shares.size());
    for (int t = nt - 1; t >= 0; --t) {  // (in any order of threads)
      const auto [first, last] = split.range(n, t, nt);
      for (std::size_t g0 = first; g0 < last; g0 += ThreadSplit::kGrain) {
        double s = 0;
        for (std::size_t i = g0; i < std::min(g0 + ThreadSplit::kGrain, last); ++i) s += value[i];
        partial[g0 / ThreadSplit::kGrain] = s;
      }
    }
    return weft::grain_sum(partial.data(), grains);
  };
  const double reference = sum_with({1});
  EXPECT_EQ(sum_with({1, 1}), reference);
  EXPECT_EQ(sum_with({9, 1}), reference);
  EXPECT_EQ(sum_with({1, 5, 2}), reference);
  // (two threads' running sums over their ranges would not be: the check can fail)
  double first = 0, second = 0;
  for (std::size_t i = 0; i < n; ++i) (i < 1280 ? first : second) += value[i];
  EXPECT_NE(first + second, reference);
}

TEST(ThreadSplit, SplitPartRecordsEachThreadsRangeInAParallelRegion) {
  ThreadSplit split;
  split.reset(2);
  const std::size_t n = 1 << 16;
  std::vector<int> owner(n, -1);
#pragma omp parallel num_threads(2)
  {
    const SplitPart part(split, n);
    for (std::size_t i = part.first; i < part.last; ++i) owner[i] = omp_get_thread_num();
  }
  split.rebalance();
  for (std::size_t i = 0; i < n; ++i) ASSERT_GE(owner[i], 0) << i;  // every item once, by one thread
  EXPECT_NEAR(split.shares()[0] + split.shares()[1], 1.0, 1e-15);
}
