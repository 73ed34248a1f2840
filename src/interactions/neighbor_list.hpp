#pragma once
// Neighbour search: a cell list bins particles, and a Verlet list with a skin stores, for every
// particle, all candidates within its contact reach plus the skin. The list is full (each pair
// appears in both rows, and mirror() links the two slots): pair loops evaluate each pair once,
// from the row of its lower particle, and write the pair's record, which both particles' rows
// then gather, so every loop writes only its own entries: no atomics, and the same result for
// any thread count. Rows are stored compressed (CSR): row i is
// list[offset[i] .. offset[i+1]), so the per-slot pair data the force loops read is contiguous.
// The list predicts each particle's motion over a horizon T: it moves on at its velocity at the
// build. Each particle may stray h_i = max(skin / 2, |a_i| T^2 / 2), at most 5 skin, from its
// predicted path (a_i: its last step's acceleration), and the list holds every pair whose
// positions at mid-horizon m_i are closer than
//   reach_i + reach_j + h_i + h_j + (T / 2) |v_i - v_j|_1,
// so no pair can come into reach unseen until the horizon has passed or some particle has strayed
// more than its own h_i from its path, either of which triggers the next build. Particles that
// move together (the projectile and the fabric riding on it) need no margin for their common
// motion, and the list lives until the horizon or an acceleration ends it.
#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/thread_split.hpp"
#include "state/bond_table.hpp"
#include "state/particle_state.hpp"

namespace weft {

class NeighborList {
 public:
  static constexpr double kSlack = 1e-5;  // cm, covers single-precision rounding of coordinates below ~50 cm
  static constexpr int kWholeRun = 48;  // three adjacent columns up to this many particles skip the z window
  double skin = 0.004;     // cm: the smallest skin, h_i >= skin / 2
  double horizon = 0.0;    // us: the horizon T of the next build's prediction (0: no prediction, a fixed skin)
  // The rows of a rigid body's particles, when there is one body and its particles come last:
  // assembled from the other particles' rows instead of scanned (a body's own pairs are
  // excluded, so its particles' candidates are mostly its own, and scanning the projectile's rows
  // would cost more than the fabric's). false: every row scanned (the same rows).
  bool assemble_body_rows = true;
  // The few particles whose conservative radius (their reach, half-skin and travel over half the
  // horizon) is far above the rest's, fragments of yarn flying loose, are scanned apart in wider
  // windows, and their pairs added to their partners' rows: the cells are then sized for the
  // rest, not for the widest particle (late in the default case the widest radius is 2.3 times
  // the median and 1.4 times the 99th percentile, and the cells' area, hence every row's
  // candidates, went with its square). false: cells sized for the widest (the same rows).
  bool scan_wide_apart = true;
  // At most 1 / wide_share of the particles is scanned apart (fewer where more than that share
  // are near the widest: then none is).
  std::size_t wide_share = 100;
  // and only where that makes the cells' radius at most this share of the widest particle's
  static constexpr double kWidePays = 0.8;

  // reach[i]: the largest distance from particle i's centre to its surface (max semi-axis).
  // now: the time of the build, and of the test (us), for the predicted paths.
  void build(const ParticleState& p, const BondTable& bonds, const std::vector<double>& reach, double now = 0.0);
  bool needs_rebuild(const ParticleState& p, double now = 0.0) const;

  std::size_t rows() const { return offset_.empty() ? 0 : offset_.size() - 1; }  // particles at the last build
  std::int32_t count(std::size_t i) const { return static_cast<std::int32_t>(offset_[i + 1] - offset_[i]); }
  const std::int32_t* row(std::size_t i) const { return list_.data() + offset_[i]; }
  std::size_t slot(std::size_t i, int k) const { return static_cast<std::size_t>(offset_[i]) + k; }
  // The slot of the same pair in the partner's row (the list is symmetric: j lists i exactly when
  // i lists j).
  std::size_t mirror(std::size_t slot) const { return mirror_[slot]; }
  // Rows are sorted, so the partners above i are the row's tail from here: the pairs whose lower
  // particle is i, which the pair loops evaluate once for both particles.
  std::int32_t first_above(std::size_t i) const { return above_[i]; }
  // The same pairs, each once, as one flat list in row order: upper pair u joins upper_i(u) and
  // upper_j(u) > upper_i(u), and sits at upper_slot(u) of the lower particle's row. Rows i0..i1
  // own pairs upper_begin(i0) .. upper_begin(i1), so a pair loop over a block of rows needs no
  // loop per row (whose short, varying trip counts mispredict).
  std::size_t upper_begin(std::size_t i) const { return upper_offset_[i]; }
  std::size_t upper_pairs() const { return upper_i_.size(); }
  const std::int32_t* upper_i() const { return upper_i_.data(); }
  const std::int32_t* upper_j() const { return upper_j_.data(); }
  const std::uint32_t* upper_slot() const { return upper_slot_.data(); }
  // Thread t's share [first, last) of the particles for the contact passes: contiguous ranges, so
  // each thread streams through its part of every array, split where the listed entries (plus a
  // fixed cost per particle) balance. The pairs crowd where the projectile is, so equal particle
  // counts would leave a thread idle.
  std::pair<std::size_t, std::size_t> share(int t, int nt) const { return {split(t, nt), split(t + 1, nt)}; }
  // The first particle after a share `fraction` (0 to 1) of the same cost: split(t, nt) is
  // split_at(t / nt) to within one particle.
  std::size_t split_at(double fraction) const;
  // The cut of needs_rebuild's loop among the threads (ThreadSplit; it changes no result).
  ThreadSplit& check_split() const { return check_split_; }
  std::size_t slots() const { return list_.size(); }
  int longest_row() const { return longest_row_; }
  std::size_t pairs() const;  // total row entries (each pair counted twice)
  long builds() const { return builds_; }
  std::size_t wide_rows() const { return wide_.size(); }  // rows scanned apart at the last build
  std::size_t bytes() const;

 private:
  int longest_row_ = 0;
  std::vector<std::int64_t> offset_;
  std::vector<std::int32_t> list_;
  std::vector<std::uint32_t> mirror_;  // per slot: the same pair's slot in the partner's row
  std::vector<std::int32_t> above_;    // per row: where the partners above the row's particle start
  std::vector<std::size_t> upper_offset_;  // per row: its first upper pair (n + 1 entries)
  std::vector<std::int32_t> upper_i_, upper_j_;
  std::vector<std::uint32_t> upper_slot_;
  static constexpr std::int64_t kParticleCost = 4;  // a particle's own work, in listed entries
  std::size_t split(int t, int nt) const;  // the first particle of thread t's share
  std::int64_t cost_before(std::size_t i) const;  // the listed entries and particle costs of rows 0..i-1
  std::size_t first_at_cost(std::int64_t target) const;
  mutable ThreadSplit check_split_;  // (a schedule, not state: needs_rebuild stays const)
  // build's phases, in order (neighbor_list.cpp); Build holds what they share
  struct Build;
  void predict_paths(Build& b);
  void choose_wide(Build& b);
  void bin_columns(Build& b);
  void pack_columns(Build& b);
  void scan_wide_rows(const Build& b);
  void scan_rows(const Build& b);
  int scan_chunks(const Build& b, int t, std::size_t nchunk);  // (the parts of scan_rows)
  int lay_out_rows(const Build& b);
  bool copy_chunks(const Build& b, int t);
  void link_mirrors(const Build& b);
  // Each particle's predicted path at the last build (its position at mid-horizon and its
  // velocity) and its h_i, in single precision: the rebuild test keeps a margin (kSlack) larger
  // than their rounding, so it stays conservative.
  std::vector<float> xb_, yb_, zb_, hb_, vxb_, vyb_, vzb_;
  std::vector<float> rcb_;  // and its conservative radius (build)
  double built_at_ = 0.0;  // us: when the list was built
  double horizon_ = 0.0;   // us: the horizon it was built with
  // cell list scratch (kept between builds so no allocation after the first)
  std::vector<std::int32_t> cell_start_, cell_items_, cell_of_, fill_;
  // column-sorted copies of the mid-horizon positions, search radii (+ kSlack in the cut-off)
  // and velocities
  std::vector<float> sx_, sy_, sz_, sr_, svx_, svy_, svz_;
  std::vector<std::uint8_t> sflags_;  // and of the flags: kFixedFlag, kWideFlag
  static constexpr std::uint8_t kFixedFlag = 1, kWideFlag = 2;
  // The rows scanned apart: the wide particles, their rows (per thread's buffer: where each row
  // starts and its length), and each of their pairs with a particle that is not wide, as
  // (that particle, the wide one), sorted, for that particle's row.
  std::vector<std::int32_t> wide_;
  std::vector<std::vector<std::int32_t>> wide_buf_;
  std::vector<std::int32_t> wide_thread_, wide_len_;
  std::vector<std::size_t> wide_start_;
  std::vector<std::pair<std::int32_t, std::int32_t>> wide_pairs_;
  std::vector<std::int32_t> sbody_;   // and of the rigid body (-1: none)
  static constexpr std::size_t kChunk = 512;  // particles per chunk of the row scan
  std::vector<std::vector<std::int32_t>> thread_rows_;    // per-thread row buffers of one build
  std::vector<std::vector<std::int32_t>> thread_chunks_;  // the chunks each thread scanned
  std::vector<std::vector<std::int32_t>> thread_tails_;   // per thread: the assembled rows' lengths from its chunks
  std::vector<std::size_t> chunk_start_;                  // where each chunk's rows start in its thread's buffer
  std::size_t thread_rows_bytes() const {
    std::size_t b = 0;
    for (const auto& v : thread_rows_) b += v.capacity() * sizeof(std::int32_t);
    for (const auto& v : thread_chunks_) b += v.capacity() * sizeof(std::int32_t);
    for (const auto& v : thread_tails_) b += v.capacity() * sizeof(std::int32_t);
    b += chunk_start_.capacity() * sizeof(std::size_t);
    for (const auto& v : wide_buf_) b += v.capacity() * sizeof(std::int32_t);
    b += (wide_.capacity() + wide_thread_.capacity() + wide_len_.capacity()) * sizeof(std::int32_t) +
         wide_start_.capacity() * sizeof(std::size_t) + wide_pairs_.capacity() * sizeof(wide_pairs_[0]);
    return b;
  }
  long builds_ = 0;
};

}  // namespace weft
