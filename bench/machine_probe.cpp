// weft_machine_probe: what this machine gives two threads at this moment, so a timing taken on a
// shared VM can be read against it (docs/performance.md, "How to measure").
//   weft_machine_probe [--json]
// Prints:
//   - stream_gbs_1, stream_gbs_2: a streaming triad c = a + 3 b over 3 x 32 MB (beyond the last-level
//     cache) on one and on two threads;
//   - cache_pass_ms_1, cache_pass_ms_2: two passes over one 24 MB array (the size of the benchmark
//     patch's data) on one thread, and on two threads with the same cut in both passes, so
//     each thread touches only its own half (two threads take about a third of one thread's
//     time where the vCPUs are far apart, each with a last-level cache of its own, and more
//     where they share one);
//   - line_round_trip_ns: a cache line passed back and forth between the first two CPUs this
//     process was started on (started_cpus: with OMP_PROC_BIND set, libgomp has already bound this
//     thread to one place), a thread pinned to each, the time of one round trip.
// It takes about a second. A benchmark: its only checks are that the loops computed what they
// should (a message on stderr otherwise).
#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>
#include <vector>

#include <omp.h>

#include "core/cpu_affinity.hpp"

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Best of five triads on `threads` threads, in GB/s (three arrays of 8-byte values).
double stream_gbs(int threads) {
  const std::size_t n = (32u << 20) / sizeof(double);
  std::vector<double> a(n), b(n), c(n);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::size_t i = 0; i < n; ++i) { a[i] = 1.0; b[i] = 2.0; c[i] = 0.0; }
  double best = 1e30;
  for (int r = 0; r < 5; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::size_t i = 0; i < n; ++i) c[i] = a[i] + 3.0 * b[i];
    best = std::min(best, seconds_since(t0));
  }
  if (c[n / 2] != 7.0) std::fprintf(stderr, "machine_probe: triad gave %g, not 7\n", c[n / 2]);
  return 3.0 * sizeof(double) * static_cast<double>(n) / best / 1e9;
}

// Two passes over a 24 MB array, each thread its own half (the same cut in both), best of
// three runs of 100 iterations, in ms per iteration.
double cache_pass_ms(int threads) {
  const std::size_t n = (24u << 20) / sizeof(double);
  std::vector<double> a(n, 1.0);
  double best = 1e30;
  for (int r = 0; r < 3; ++r) {
    const int iters = 100;
    const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel num_threads(threads)
    {
      const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
      const std::size_t nt = static_cast<std::size_t>(omp_get_num_threads());
      const std::size_t first = n * t / nt, last = n * (t + 1) / nt;
      for (int it = 0; it < iters; ++it) {
        for (int pass = 0; pass < 2; ++pass) {
          for (std::size_t i = first; i < last; ++i) a[i] = a[i] * 0.5 + 1.0;
#pragma omp barrier
        }
      }
    }
    best = std::min(best, seconds_since(t0) / iters * 1e3);
  }
  if (!(a[n / 2] > 1.9 && a[n / 2] < 2.1)) std::fprintf(stderr, "machine_probe: passes gave %g, not 2\n", a[n / 2]);
  return best;
}

void pin_to(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}

// One round trip of a cache line between the first two CPUs this process was started on, in ns
// (best of three runs of up to 200,000 round trips or 0.3 s each, whichever ends first, so a busy
// machine does not hold it up); negative where there are fewer than two CPUs.
double line_round_trip_ns() {
  const std::vector<int> cpus = weft::started_cpus();
  if (cpus.size() < 2) return -1;
  constexpr long kStop = -1;
  double best = 1e30;
  cpu_set_t saved;
  pthread_getaffinity_np(pthread_self(), sizeof saved, &saved);
  pin_to(cpus[0]);
  for (int r = 0; r < 3; ++r) {
    alignas(64) static std::atomic<long> flag;
    flag.store(0);
    std::thread partner([&] {
      pin_to(cpus[1]);
      for (long k = 0;;) {  // answers 2k + 1 with 2k + 2 until told to stop
        const long v = flag.load(std::memory_order_acquire);
        if (v == kStop) break;
        if (v == 2 * k + 1) {
          flag.store(2 * k + 2, std::memory_order_release);
          ++k;
        }
      }
    });
    const auto t0 = std::chrono::steady_clock::now();
    long done = 0;
    for (long k = 0; k < 200000; ++k) {
      flag.store(2 * k + 1, std::memory_order_release);
      while (flag.load(std::memory_order_acquire) != 2 * k + 2) {}
      done = k + 1;
      if ((k & 1023) == 1023 && seconds_since(t0) > 0.3) break;
    }
    const double t = seconds_since(t0);
    flag.store(kStop, std::memory_order_release);
    partner.join();
    best = std::min(best, t / static_cast<double>(done) * 1e9);
  }
  pthread_setaffinity_np(pthread_self(), sizeof saved, &saved);
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  bool json = false;
  for (int k = 1; k < argc; ++k) {
    if (std::strcmp(argv[k], "--json") == 0) {
      json = true;
    } else {
      std::fprintf(stderr, "usage: weft_machine_probe [--json]\n");
      return 2;
    }
  }
  const double s1 = stream_gbs(1), s2 = stream_gbs(2);
  const double c1 = cache_pass_ms(1), c2 = cache_pass_ms(2);
  const double rt = line_round_trip_ns();
  if (json) {
    std::printf("{\"stream_gbs_1\": %.2f, \"stream_gbs_2\": %.2f, \"cache_pass_ms_1\": %.4f, \"cache_pass_ms_2\": %.4f, "
                "\"line_round_trip_ns\": %.1f}\n", s1, s2, c1, c2, rt);
  } else {
    std::printf("machine: triad %.1f GB/s on 1 thread, %.1f on 2; two passes over 24 MB %.3f ms on 1 thread, %.3f on 2 "
                "(%.2fx); a cache line's round trip between two CPUs %.0f ns\n", s1, s2, c1, c2, c1 / c2, rt);
  }
  return 0;
}
