#include "core/cpu_affinity.hpp"

#include <omp.h>

#include <algorithm>

namespace weft {

std::vector<int> started_cpus() {
  std::vector<int> cpus;
  const int places = omp_get_num_places();
  for (int p = 0; p < places; ++p) {
    std::vector<int> ids(static_cast<std::size_t>(std::max(0, omp_get_place_num_procs(p))));
    if (!ids.empty()) omp_get_place_proc_ids(p, ids.data());
    cpus.insert(cpus.end(), ids.begin(), ids.end());
  }
  if (cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) == 0)
      for (int c = 0; c < CPU_SETSIZE; ++c)
        if (CPU_ISSET(c, &set)) cpus.push_back(c);
  }
  std::sort(cpus.begin(), cpus.end());
  cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
  cpus.erase(std::remove_if(cpus.begin(), cpus.end(), [](int c) { return c < 0 || c >= CPU_SETSIZE; }), cpus.end());
  return cpus;
}

CpusForChild::CpusForChild() : CpusForChild(started_cpus()) {}

CpusForChild::CpusForChild(const std::vector<int>& cpus) {
  if (cpus.empty() || sched_getaffinity(0, sizeof saved_, &saved_) != 0) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  for (const int c : cpus) CPU_SET(c, &set);
  restore_ = sched_setaffinity(0, sizeof set, &set) == 0;
}

CpusForChild::~CpusForChild() {
  if (restore_) sched_setaffinity(0, sizeof saved_, &saved_);
}

std::vector<int> slot_cpus(const std::vector<int>& started, int slot, int threads) {
  std::vector<int> cpus;
  if (started.empty()) return cpus;
  const std::size_t n = started.size(), t = static_cast<std::size_t>(std::max(threads, 1));
  if (t >= n) return started;
  // (t < n consecutive places round the ring: t distinct CPUs)
  for (std::size_t k = 0; k < t; ++k) cpus.push_back(started[(static_cast<std::size_t>(std::max(slot, 0)) * t + k) % n]);
  std::sort(cpus.begin(), cpus.end());
  return cpus;
}

}  // namespace weft
