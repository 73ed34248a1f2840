#include "state/bond_table.hpp"

#include <algorithm>
#include <numeric>

namespace weft {

void BondTable::finalize(std::size_t n) {
  offset.assign(n + 1, 0);
  chain_bars.assign(n, 0);
  for (std::size_t b = 0; b < bars(); ++b) {
    ++offset[bi[b] + 1];
    ++offset[bj[b] + 1];
    chain_bars[bi[b]] += along_chain[b];
    chain_bars[bj[b]] += along_chain[b];
  }
  for (std::size_t i = 0; i < n; ++i) offset[i + 1] += offset[i];
  half_partner.assign(offset[n], -1);
  half_bar.assign(offset[n], -1);
  std::vector<std::int32_t> fill(offset.begin(), offset.end() - 1);
  for (std::size_t b = 0; b < bars(); ++b) {
    half_partner[fill[bi[b]]] = bj[b]; half_bar[fill[bi[b]]++] = static_cast<std::int32_t>(b);
    half_partner[fill[bj[b]]] = bi[b]; half_bar[fill[bj[b]]++] = ~static_cast<std::int32_t>(b);
  }
  bonded_end = n;
  while (bonded_end > 0 && offset[bonded_end] == offset[bonded_end - 1]) --bonded_end;
}

void BondTable::sort_by_particle() {
  const std::size_t nb = bars();
  std::vector<std::int32_t> order(nb);
  std::iota(order.begin(), order.end(), 0);
  auto key = [&](std::int32_t b) { return std::pair{std::min(bi[b], bj[b]), std::max(bi[b], bj[b])}; };
  std::stable_sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) { return key(a) < key(b); });
  auto apply = [&](auto& v) {
    auto old = v;
    for (std::size_t k = 0; k < nb; ++k) v[k] = old[order[k]];
  };
  apply(bi); apply(bj); apply(l0); apply(V0); apply(E); apply(mu); apply(along_chain);
}

}  // namespace weft
