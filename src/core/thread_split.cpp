#include "core/thread_split.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace weft {

void ThreadSplit::reset(int nt) {
  const std::size_t k = nt > 0 ? static_cast<std::size_t>(nt) : 0;
  share_.assign(k, k > 0 ? 1.0 / static_cast<double>(k) : 0.0);
  work_.assign(k, 0.0);
  seconds_.assign(k, 0.0);
}

double ThreadSplit::before(int t) const {
  const int nt = threads();
  if (t <= 0 || nt == 0) return 0.0;
  if (t >= nt) return 1.0;
  double f = 0.0;
  for (int k = 0; k < t; ++k) f += share_[k];
  return std::min(f, 1.0);
}

void ThreadSplit::rebalance() {
  if (held_) return;
  const int nt = team_;
  if (nt != threads()) {
    reset(nt);
    return;
  }
  if (nt < 2) return;
  double total_speed = 0.0;
  for (int t = 0; t < nt; ++t) {
    if (!(work_[t] > 0) || !(seconds_[t] > 0)) {
      std::fill(work_.begin(), work_.end(), 0.0);
      std::fill(seconds_.begin(), seconds_.end(), 0.0);
      return;
    }
    total_speed += work_[t] / seconds_[t];
  }
  const double lo = kLeast / nt, hi = (2.0 - kLeast) / nt;
  double sum = 0.0;
  for (int t = 0; t < nt; ++t) {
    const double target = std::clamp(work_[t] / seconds_[t] / total_speed, lo, hi);
    share_[t] += kGain * (target - share_[t]);
    sum += share_[t];
    work_[t] = seconds_[t] = 0.0;
  }
  for (double& s : share_) s /= sum;
}

void ThreadSplit::hold(const std::vector<double>& shares) {
  const double sum = std::accumulate(shares.begin(), shares.end(), 0.0);
  if (shares.empty() || !(sum > 0) || *std::min_element(shares.begin(), shares.end()) < 0)
    throw std::invalid_argument("ThreadSplit: shares must be non-negative, and not all zero");
  reset(static_cast<int>(shares.size()));
  for (std::size_t t = 0; t < shares.size(); ++t) share_[t] = shares[t] / sum;
  held_ = true;
}

void ThreadSplit::release() {
  held_ = false;
  reset(threads());
}

double grain_sum(const double* partial, std::size_t grains) {
  double s = 0.0;
  for (std::size_t g = 0; g < grains; ++g) s += partial[g];
  return s;
}

}  // namespace weft
