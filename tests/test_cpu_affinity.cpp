// The CPUs weft starts its child processes on (core/cpu_affinity.hpp). The end-to-end check, with
// OMP_PROC_BIND set, is tests/cli/thread_binding.sh.
#include "core/cpu_affinity.hpp"

#include <algorithm>
#include <vector>

#include <gtest/gtest.h>

namespace {

std::vector<int> thread_mask() {
  cpu_set_t set;
  CPU_ZERO(&set);
  EXPECT_EQ(sched_getaffinity(0, sizeof set, &set), 0);
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  return cpus;
}

TEST(CpuAffinity, EachSlotTakesItsOwnCpusAndWrapsRoundWhenThereAreTooFew) {
  const std::vector<int> cpus{0, 2, 4, 6};
  EXPECT_EQ(weft::slot_cpus(cpus, 0, 2), (std::vector<int>{0, 2}));
  EXPECT_EQ(weft::slot_cpus(cpus, 1, 2), (std::vector<int>{4, 6}));
  EXPECT_EQ(weft::slot_cpus(cpus, 2, 2), (std::vector<int>{0, 2}));  // more slots than room: round again
  EXPECT_EQ(weft::slot_cpus(cpus, 3, 1), (std::vector<int>{6}));
  EXPECT_EQ(weft::slot_cpus(cpus, 1, 3), (std::vector<int>{0, 2, 6}));  // places 3, 4, 5 = cpus 6, 0, 2
  EXPECT_EQ(weft::slot_cpus(cpus, 5, 4), cpus);                          // a slot as wide as all: all
  EXPECT_EQ(weft::slot_cpus(cpus, 0, 9), cpus);
  EXPECT_TRUE(weft::slot_cpus({}, 0, 1).empty());
}

TEST(CpuAffinity, StartedCpusAreTheThreadsOwnWithoutBindingSortedAndDistinct) {
  // (the test binary runs without OMP_PROC_BIND: no OpenMP places, so the thread's own mask)
  const std::vector<int> cpus = weft::started_cpus();
  ASSERT_FALSE(cpus.empty());
  EXPECT_TRUE(std::is_sorted(cpus.begin(), cpus.end()));
  EXPECT_EQ(std::adjacent_find(cpus.begin(), cpus.end()), cpus.end());
  EXPECT_EQ(cpus, thread_mask());
}

TEST(CpuAffinity, TheChildsCpusHoldForTheGuardsLifeAndTheThreadsOwnComeBack) {
  const std::vector<int> before = thread_mask();
  ASSERT_FALSE(before.empty());
  {
    const weft::CpusForChild one({before.back()});
    EXPECT_EQ(thread_mask(), (std::vector<int>{before.back()}));
  }
  EXPECT_EQ(thread_mask(), before);
  {
    const weft::CpusForChild all;  // started_cpus(): here the mask itself
    EXPECT_EQ(thread_mask(), before);
  }
  EXPECT_EQ(thread_mask(), before);
}

}  // namespace
