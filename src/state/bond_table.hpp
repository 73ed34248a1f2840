#pragma once
// Bars (tension-only bar elements) in flat arrays, plus a per-particle CSR view so every particle
// can sum its own bar forces without write conflicts between threads.
#include <cstdint>
#include <vector>

namespace weft {

struct BondTable {
  // one entry per bar
  std::vector<std::int32_t> bi, bj;
  std::vector<double> l0;      // reference length (measured on the generated configuration)
  std::vector<double> V0;      // average solid volume, eq 4.28
  std::vector<double> E;       // average Young's modulus, eq 4.29
  std::vector<double> mu;      // average shear modulus (rotational penalty)
  // 1 for a bar along a yarn's chain, 0 for a pair bar between a yarn's two chains: the failure
  // criterion averages only the chain bars, the bars that carry the yarn's tension (eq 4.42;
  // a pair bar carries almost none and would dilute the average)
  std::vector<std::uint8_t> along_chain;
  // CSR: bars touching particle i are half[offset[i] .. offset[i+1]): the partner, and the bar b
  // as b where i is its first particle bi[b] and as ~b (negative) where i is bj[b], so a gather
  // knows which end it is without reading bi[b] (bar_of, first_end)
  std::vector<std::int32_t> offset, half_partner, half_bar;
  // Per particle: its chain bars, n_n of eq 4.42 (finalize)
  std::vector<std::int32_t> chain_bars;
  // One past the last particle with a bar (finalize): past it, none has one (a rigid body's
  // particles come last).
  std::size_t bonded_end = 0;
  static constexpr std::int32_t bar_of(std::int32_t half) { return half >= 0 ? half : ~half; }
  static constexpr bool first_end(std::int32_t half) { return half >= 0; }

  std::size_t bars() const { return bi.size(); }
  std::size_t bytes() const {
    return (bi.capacity() + bj.capacity() + offset.capacity() + half_partner.capacity() + half_bar.capacity() +
            chain_bars.capacity()) *
               sizeof(std::int32_t) +
           (l0.capacity() + V0.capacity() + E.capacity() + mu.capacity()) * sizeof(double) + along_chain.capacity();
  }
  // A bar; chain = false for a pair bar between a yarn's two chains (it stays out of eq 4.42).
  void add(std::int32_t i, std::int32_t j, double l0_, double V0_, double E_, double mu_, bool chain = true) {
    bi.push_back(i); bj.push_back(j); l0.push_back(l0_); V0.push_back(V0_); E.push_back(E_);
    mu.push_back(mu_); along_chain.push_back(chain ? 1 : 0);
  }
  // Build the CSR view for n particles.
  void finalize(std::size_t n);
  // Order the bars by their lower particle index (then the higher), so the bar loops walk the
  // particle arrays, and each particle's gather walks the per-bar arrays, nearly in order.
  void sort_by_particle();
  // The bar's damage d_ij, the mean of its particles' (eq 4.31): what the bar law uses, computed
  // where it is needed (output) rather than stored per bar every step.
  double damage_of(std::size_t b, const std::vector<double>& particle_damage) const {
    return damage_of(particle_damage, bi[b], bj[b]);
  }
  // The same for the bar between particles i and j, where a loop has them at hand.
  static double damage_of(const std::vector<double>& particle_damage, std::int32_t i, std::int32_t j) {
    return 0.5 * (particle_damage[i] + particle_damage[j]);
  }
  bool bonded(std::int32_t i, std::int32_t j) const {
    for (std::int32_t k = offset[i]; k < offset[i + 1]; ++k)
      if (half_partner[k] == j) return true;
    return false;
  }
};

}  // namespace weft
