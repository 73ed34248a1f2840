#pragma once
// A loop's items cut among the threads by their measured speed.
//
// A static schedule gives each thread an equal, contiguous range of a loop's items. On the 2-core
// VM the two vCPUs often do not run equally fast when both are busy: for minutes to hours one of
// them takes longer for the same work, so at the end of every static loop the faster thread
// would wait for the slower (docs/performance.md, "Threads and determinism"). A ThreadSplit
// keeps one contiguous range per thread, in thread order, as a static schedule does (each thread
// streams its own part of the arrays, and two loops with the same split give a thread the same
// items), but moves the cuts between the ranges so that the threads' measured times become
// equal.
//
// Where the cuts fall changes no result: every loop that takes its ranges from a ThreadSplit
// treats each item on its own, and the sums it makes are summed per grain (cuts fall only at
// multiples of kGrain items), grain by grain in order (grain_sum), so they are the same for any
// cut and any number of threads.
#include <omp.h>

#include <cstddef>
#include <utility>
#include <vector>

namespace weft {

class ThreadSplit {
 public:
  // Cuts fall at multiples of this many items (so two threads' ranges share at most the one
  // cache line of each array that holds a cut).
  static constexpr std::size_t kGrain = 256;
  // How far one rebalance moves each share toward its measured target (an average over the
  // last few calls, so one interrupted range moves little).
  static constexpr double kGain = 0.25;
  // No thread's share leaves [kLeast / nt, (2 - kLeast) / nt].
  static constexpr double kLeast = 0.5;

  // Equal shares for nt threads (allocates; the loops' calls below do not).
  void reset(int nt);
  int threads() const { return static_cast<int>(share_.size()); }

  // The index_at of n items of equal cost: the item nearest a share f of them.
  static auto even(std::size_t n) {
    return [n](double f) { return static_cast<std::size_t>(f * static_cast<double>(n) + 0.5); };
  }
  // The share of the work before thread t's range: 0 for t = 0, 1 for t = nt.
  double before(int t) const;
  // Thread t's range [first, last) of n items of equal cost, of nt threads. With nt other than
  // threads() (before the first reset), an equal split.
  std::pair<std::size_t, std::size_t> range(std::size_t n, int t, int nt) const { return range(n, t, nt, even(n)); }
  // The same where item costs differ: index_at(f) is the first item after a share f of the total
  // cost (increasing in f, index_at(0) = 0, index_at(1) = n); each cut is then moved to the
  // nearest multiple of kGrain.
  template <class IndexAt>
  std::pair<std::size_t, std::size_t> range(std::size_t n, int t, int nt, IndexAt&& index_at) const {
    auto cut = [&](int k) -> std::size_t {
      if (k <= 0) return 0;
      if (k >= nt) return n;
      const double f = nt == threads() ? before(k) : static_cast<double>(k) / nt;
      const std::size_t i = index_at(f);
      const std::size_t snapped = (i + kGrain / 2) / kGrain * kGrain;
      return snapped < n ? snapped : n;
    };
    return {cut(t), cut(t + 1)};
  }

  // Thread t's (of nt) measured time for its range of this call, and the work that range held
  // (in any unit that is the same for all threads: items, or their cost). Each thread writes only
  // its own entry (thread 0 also the team's size).
  void record(int t, int nt, double work, double seconds) {
    if (t == 0) team_ = nt;
    if (nt == threads() && t < nt) {
      work_[t] = work;
      seconds_[t] = seconds;
    }
  }
  // After the parallel loop, on one thread: each share moves kGain of the way toward its thread's
  // measured speed's part of the threads' summed speed. Nothing moves where a thread had no work
  // or no measurable time. For a team of another size than threads(), a reset to equal shares.
  void rebalance();

  // The shares, summing to 1.
  const std::vector<double>& shares() const { return share_; }
  // For tests: these shares (normalised) from now on, not rebalanced; release() goes back to
  // equal shares, rebalanced.
  void hold(const std::vector<double>& shares);
  void release();
  bool held() const { return held_; }

 private:
  std::vector<double> share_, work_, seconds_;
  int team_ = 0;
  bool held_ = false;
};

// Inside a parallel region: the calling thread's range of a ThreadSplit's loop over n items of
// equal cost (or, with index_at, of the costs it describes), timed from here until it goes out of
// scope, which records it. Call the split's rebalance() after the region.
class SplitPart {
 public:
  SplitPart(ThreadSplit& split, std::size_t n)
      : SplitPart(split, n, ThreadSplit::even(n)) {
    work_ = n > 0 ? static_cast<double>(last - first) / static_cast<double>(n) : 0.0;
  }
  template <class IndexAt>
  SplitPart(ThreadSplit& split, std::size_t n, IndexAt&& index_at)
      : split_(split), thread_(omp_get_thread_num()), team_(omp_get_num_threads()) {
    const auto r = split.range(n, thread_, team_, index_at);
    first = r.first;
    last = r.second;
    work_ = split.before(thread_ + 1) - split.before(thread_);
    started_ = omp_get_wtime();
  }
  ~SplitPart() { split_.record(thread_, team_, work_, omp_get_wtime() - started_); }
  SplitPart(const SplitPart&) = delete;
  SplitPart& operator=(const SplitPart&) = delete;
  std::size_t first = 0, last = 0;

 private:
  ThreadSplit& split_;
  int thread_, team_;
  double work_ = 0, started_ = 0;
};

// The sum of a loop's per-grain partial sums (one per kGrain items), in grain order: the same for
// any cut and any number of threads.
double grain_sum(const double* partial, std::size_t grains);

inline std::size_t grains_of(std::size_t n) { return (n + ThreadSplit::kGrain - 1) / ThreadSplit::kGrain; }

}  // namespace weft
