#include "interactions/neighbor_list.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <omp.h>
#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__)
#include <immintrin.h>
#endif

namespace weft {

namespace {
// The particle whose row is searched: where it is (at mid-horizon), its velocity at the build,
// its search radius, and what excludes a pair with it (itself, another fixed particle when it is
// fixed, a wide particle when it is not wide and those are scanned apart, its own rigid body, its
// bonded partners, up to kHeld of them).
struct Searcher {
  static constexpr int kHeld = 4;
  double x, y, z, r, vx, vy, vz;
  std::int32_t self;
  std::int32_t skip;   // the places' flags (NeighborList::sflags_) that exclude a pair
  std::int32_t body;   // -1: none
  std::int32_t partner[kHeld];  // -1: none
};
// The cell list's particles in column order: single-precision mid-horizon positions, search
// radii and velocities, and the particle, its flags (fixed, wide) and its rigid body at each
// place; half: half the list's horizon (us).
struct Columns {
  const float *x, *y, *z, *r, *vx, *vy, *vz;
  double half;
  const std::int32_t* id;
  const std::uint8_t* flags;
  const std::int32_t* body;
};
// Appends to out[cnt..] the particles at places [k0, k1) within the cut-off of s,
//   |m_k - m_s| <= r_s + r_k + (T/2) |v_k - v_s|_1
// (m: positions at mid-horizon, NeighborList::build), from single-precision copies (so the test of
// (i, j) and that of (j, i) are the same operations on the same numbers), that no exclusion
// applies to. Returns the new count. out needs kRoom entries of room past the count.
constexpr std::size_t kRoom = 16;
inline std::size_t within_cut(const Columns& c, const Searcher& s, std::int32_t k0, std::int32_t k1,
                              std::int32_t* out, std::size_t cnt) {
#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__)
  // Sixteen places at a time, in single precision, the exclusions tested in the same registers;
  // the kept particles are compressed into out. The last, partial group is masked, so every place
  // takes the same instructions. (The exclusions are tested here rather than in a scalar loop over
  // the passing places, where reading each candidate's flags by its index would be a large part of
  // the scan.) Single precision because a fabric's runs of columns mostly fit one group of sixteen,
  // where eight doubles would take two. The test stays symmetric to the bit (a rounded
  // difference is minus the other's, and the sums are of the same two terms), and its rounding,
  // a few parts in 1e8 of a distance under a millimetre, is far inside the radii's kSlack.
  // (The relative velocity is tested with the rest, not behind a first test against the
  // particles' own travels: that test's branch mispredicts.)
  const __m512 X = _mm512_set1_ps(static_cast<float>(s.x)), Y = _mm512_set1_ps(static_cast<float>(s.y));
  const __m512 Z = _mm512_set1_ps(static_cast<float>(s.z)), R = _mm512_set1_ps(static_cast<float>(s.r));
  const __m512 VX = _mm512_set1_ps(static_cast<float>(s.vx)), VY = _mm512_set1_ps(static_cast<float>(s.vy));
  const __m512 VZ = _mm512_set1_ps(static_cast<float>(s.vz));
  const __m512 HALF = _mm512_set1_ps(static_cast<float>(c.half));
  const __m512i self = _mm512_set1_epi32(s.self), body = _mm512_set1_epi32(s.body);
  const __m512i p0 = _mm512_set1_epi32(s.partner[0]), p1 = _mm512_set1_epi32(s.partner[1]);
  const __m512i p2 = _mm512_set1_epi32(s.partner[2]), p3 = _mm512_set1_epi32(s.partner[3]);
  const __m512i skip = _mm512_set1_epi32(s.skip);
  const __mmask16 in_body = s.body >= 0 ? static_cast<__mmask16>(0xffff) : static_cast<__mmask16>(0);
  for (std::int32_t k = k0; k < k1; k += 16) {
    const int left = k1 - k;
    const __mmask16 m = left >= 16 ? static_cast<__mmask16>(0xffff) : static_cast<__mmask16>((1u << left) - 1);
    const __m512 dx = _mm512_sub_ps(_mm512_maskz_loadu_ps(m, c.x + k), X);
    const __m512 dy = _mm512_sub_ps(_mm512_maskz_loadu_ps(m, c.y + k), Y);
    const __m512 dz = _mm512_sub_ps(_mm512_maskz_loadu_ps(m, c.z + k), Z);
    const __m512 d2 = _mm512_fmadd_ps(dz, dz, _mm512_fmadd_ps(dy, dy, _mm512_mul_ps(dx, dx)));
    const __m512 dvx = _mm512_sub_ps(_mm512_maskz_loadu_ps(m, c.vx + k), VX);
    const __m512 dvy = _mm512_sub_ps(_mm512_maskz_loadu_ps(m, c.vy + k), VY);
    const __m512 dvz = _mm512_sub_ps(_mm512_maskz_loadu_ps(m, c.vz + k), VZ);
    const __m512 dv = _mm512_add_ps(_mm512_add_ps(_mm512_abs_ps(dvx), _mm512_abs_ps(dvy)), _mm512_abs_ps(dvz));
    const __m512 cut = _mm512_fmadd_ps(HALF, dv, _mm512_add_ps(_mm512_maskz_loadu_ps(m, c.r + k), R));
    const __mmask16 pass = _mm512_mask_cmp_ps_mask(m, d2, _mm512_mul_ps(cut, cut), _CMP_LE_OQ);
    const __m512i id = _mm512_maskz_loadu_epi32(m, c.id + k);
    const __m512i fl = _mm512_maskz_cvtepu8_epi32(m, _mm_maskz_loadu_epi8(m, c.flags + k));
    const __m512i bd = _mm512_maskz_loadu_epi32(m, c.body + k);
    const __mmask16 excluded = _mm512_cmpeq_epi32_mask(id, self) | _mm512_test_epi32_mask(fl, skip) |
                               (in_body & _mm512_cmpeq_epi32_mask(bd, body)) | _mm512_cmpeq_epi32_mask(id, p0) |
                               _mm512_cmpeq_epi32_mask(id, p1) | _mm512_cmpeq_epi32_mask(id, p2) |
                               _mm512_cmpeq_epi32_mask(id, p3);
    const __mmask16 keep = pass & static_cast<__mmask16>(~excluded);
    _mm512_storeu_si512(out + cnt, _mm512_maskz_compress_epi32(keep, id));
    cnt += static_cast<std::size_t>(__builtin_popcount(keep));
  }
#else
  // branch-free: write every candidate, advance only past those within reach and not excluded
  for (std::int32_t k = k0; k < k1; ++k) {
    const double rx = c.x[k] - s.x, ry = c.y[k] - s.y, rz = c.z[k] - s.z;
    const double dv = std::abs(c.vx[k] - s.vx) + std::abs(c.vy[k] - s.vy) + std::abs(c.vz[k] - s.vz);
    const double cut = (static_cast<double>(c.r[k]) + s.r) + c.half * dv;
    const std::int32_t j = c.id[k];
    bool excluded = (j == s.self) | ((c.flags[k] & s.skip) != 0) | ((s.body >= 0) & (c.body[k] == s.body));
    for (int q = 0; q < Searcher::kHeld; ++q) excluded |= j == s.partner[q];
    out[cnt] = j;
    cnt += (rx * rx + ry * ry + rz * rz <= cut * cut) & !excluded ? 1 : 0;
  }
#endif
  return cnt;
}

// Where a row of up to `total` entries goes in buf, past its `used` entries: the buffer grows with
// headroom and keeps kRoom entries past the row for within_cut's whole-vector stores (buffers are
// kept between builds, so once grown nothing is allocated).
inline std::int32_t* room_for(std::vector<std::int32_t>& buf, std::size_t used, std::size_t total) {
  if (buf.size() < used + total + kRoom) buf.resize(used + total + (used + total) / 4 + 256);
  return buf.data() + used;
}
}  // namespace

// What the phases of one build share: its inputs, the values each phase settles for the next, and
// the per-particle and per-row helpers of the search, which only read the list's arrays.
struct NeighborList::Build {
  const NeighborList& nl;
  const ParticleState& p;
  const BondTable& bonds;
  const std::vector<double>& reach;
  std::size_t n = 0;
  double T = 0, half = 0;  // the horizon (us) and half of it
  // predict_paths: the extent in x-y of the mid-horizon positions, the widest conservative radius
  // (+ kSlack), and the rows scanned, [0, nscan) (the rest, a rigid body's, are assembled)
  double lx = 0, ly = 0, hx = 0, hy = 0, rmax = 0;
  bool assembled = false;
  std::size_t nscan = 0;
  double rcut = 0;  // choose_wide: a particle is wide when rc_of is above it
  // bin_columns: the grid of columns (cells of csx by csy, ncx by ncy of them)
  int ncx = 1, ncy = 1;
  double csx = 0, csy = 0;
  std::size_t ncell = 0;
  Columns columns{};  // pack_columns: what the cut-off test reads

  // A particle's conservative radius (rcb_) with room for the single-precision cut-off test.
  double rc_of(std::size_t i) const { return static_cast<double>(nl.rcb_[i]) + kSlack; }
  // The search radius in the cut-off test, in single precision: the one value both rows of a pair
  // use for each particle, so j lists i exactly when i lists j.
  float search_radius(std::size_t i) const { return static_cast<float>(reach[i] + nl.hb_[i] + kSlack); }
  int cx_of(double v) const { return std::clamp(static_cast<int>((v - lx) / csx), 0, ncx - 1); }
  int cy_of(double v) const { return std::clamp(static_cast<int>((v - ly) / csy), 0, ncy - 1); }

  // The particle whose row is scanned, with the flags that exclude a pair with it (skip). The
  // single-precision copies: the cut-off test is symmetric to the bit, so j lists i exactly when
  // i lists j, which the mirror slots need.
  Searcher searcher(std::size_t i, std::int32_t skip) const {
    const std::int32_t h0 = bonds.offset[i], nh = bonds.offset[i + 1] - h0;
    Searcher who{nl.xb_[i], nl.yb_[i], nl.zb_[i], search_radius(i), nl.vxb_[i], nl.vyb_[i], nl.vzb_[i],
                 static_cast<std::int32_t>(i), skip, p.body[i], {}};
    for (int k = 0; k < Searcher::kHeld; ++k) who.partner[k] = k < nh ? bonds.half_partner[h0 + k] : -1;
    return who;
  }
  // The exclusions past those the searcher's registers hold (not seen in a weave: more than kHeld
  // bonded partners), from the row's `kept` entries at out. Returns the new count.
  std::size_t drop_bonded(std::size_t i, std::int32_t* out, std::size_t kept) const {
    if (bonds.offset[i + 1] - bonds.offset[i] <= Searcher::kHeld) return kept;
    std::size_t still = 0;
    for (std::size_t q = 0; q < kept; ++q) {
      out[still] = out[q];
      still += bonds.bonded(static_cast<std::int32_t>(i), out[q]) ? 0 : 1;
    }
    return still;
  }
  // The candidate runs of columns [xa, xb] x [ya, yb] within [zlo, zhi], each handed to
  // take(first place, past the last). A few layers: a row's columns are adjacent in the packed
  // arrays and are taken whole, as one run (the distance filter is cheaper per candidate than the
  // z window's binary searches); a thick stack gets its z window per column.
  template <class Take>
  void for_each_run(int xa, int xb, int ya, int yb, double zlo, double zhi, Take&& take) const {
    const float* sz = nl.sz_.data();
    const std::int32_t* cell_start = nl.cell_start_.data();
    for (int y = ya; y <= yb; ++y) {
      const std::size_t row0 = static_cast<std::size_t>(y) * ncx;
      if (cell_start[row0 + xb + 1] - cell_start[row0 + xa] <= kWholeRun) {
        take(cell_start[row0 + xa], cell_start[row0 + xb + 1]);
        continue;
      }
      for (int x = xa; x <= xb; ++x) {
        const float* b = sz + cell_start[row0 + x];
        const float* e = sz + cell_start[row0 + x + 1];
        const float* lo_it = std::lower_bound(b, e, zlo, [](float a, double v) { return a < v; });
        const float* hi_it = std::upper_bound(lo_it, e, zhi, [](double v, float a) { return v < a; });
        take(static_cast<std::int32_t>(lo_it - sz), static_cast<std::int32_t>(hi_it - sz));
      }
    }
  }

  // Wide particle i's row into buf past its `used` entries: a window of columns wide enough for
  // any partner (rc_of(i) + rmax), every particle a candidate. Returns its length.
  std::size_t scan_wide_row(std::size_t i, std::vector<std::int32_t>& buf, std::size_t used) const {
    const double window = rc_of(i) + rmax, zi = nl.zb_[i];
    const int cx = cx_of(nl.xb_[i]), cy = cy_of(nl.yb_[i]);
    const int kx = static_cast<int>(std::min(std::ceil(window / csx), static_cast<double>(ncx)));
    const int ky = static_cast<int>(std::min(std::ceil(window / csy), static_cast<double>(ncy)));
    const int xa = std::max(cx - kx, 0), xb = std::min(cx + kx, ncx - 1);
    const int ya = std::max(cy - ky, 0), yb = std::min(cy + ky, ncy - 1);
    // (once to count, once to scan)
    std::size_t total = 0;
    for_each_run(xa, xb, ya, yb, zi - window, zi + window,
                 [&](std::int32_t k0, std::int32_t k1) { total += static_cast<std::size_t>(k1 - k0); });
    std::int32_t* out = room_for(buf, used, total);
    const Searcher who = searcher(i, p.fixed[i] != 0 ? kFixedFlag : 0);
    std::size_t kept = 0;
    for_each_run(xa, xb, ya, yb, zi - window, zi + window,
                 [&](std::int32_t k0, std::int32_t k1) { kept = within_cut(columns, who, k0, k1, out, kept); });
    kept = drop_bonded(i, out, kept);
    std::sort(out, out + kept);
    return kept;
  }
  // The w-th wide particle's row, scanned apart (scan_wide_row), copied into buf past its `used`
  // entries. Returns its length.
  std::size_t copy_wide_row(std::size_t w, std::vector<std::int32_t>& buf, std::size_t used) const {
    const std::size_t kept = static_cast<std::size_t>(nl.wide_len_[w]);
    std::int32_t* out = room_for(buf, used, kept);
    const std::int32_t* from = nl.wide_buf_[nl.wide_thread_[w]].data() + nl.wide_start_[w];
    std::copy(from, from + kept, out);
    return kept;
  }
  // Row i of a particle that is not wide into buf past its `used` entries: the candidates of the
  // 3 x 3 columns around it (its partners there are not wide: within rc_of(i) + rcut), and its
  // pairs with wide particles, from their rows (wide_pairs_ from pcur on, which it moves past
  // them). Returns its length.
  std::size_t scan_row(std::size_t i, std::size_t& pcur, std::vector<std::int32_t>& buf, std::size_t used) const {
    const auto& wide_pairs = nl.wide_pairs_;
    const int cx = cx_of(nl.xb_[i]), cy = cy_of(nl.yb_[i]);
    const double ri = rc_of(i), zi = nl.zb_[i];
    const double zlo = zi - (ri + rcut), zhi = zi + (ri + rcut);
    std::size_t pfirst = pcur;
    while (pfirst < wide_pairs.size() && static_cast<std::size_t>(wide_pairs[pfirst].first) < i) ++pfirst;
    std::size_t pend = pfirst;
    while (pend < wide_pairs.size() && static_cast<std::size_t>(wide_pairs[pend].first) == i) ++pend;
    pcur = pend;
    // candidate ranges of the 3 x 3 columns around i, within the z window
    std::int32_t k0[9], k1[9];
    int ncol = 0;
    std::size_t total = 0;
    for_each_run(std::max(cx - 1, 0), std::min(cx + 1, ncx - 1), std::max(cy - 1, 0), std::min(cy + 1, ncy - 1), zlo, zhi,
                 [&](std::int32_t a, std::int32_t b) {
                   if (b == a) return;
                   k0[ncol] = a;
                   k1[ncol] = b;
                   total += static_cast<std::size_t>(b - a);
                   ++ncol;
                 });
    total += pend - pfirst;
    std::int32_t* out = room_for(buf, used, total);
    // The exclusions (itself, two fixed particles, a wide particle, two of one rigid body, a
    // bonded pair) in the cut-off test: a particle's bonded partners (two to four along a yarn)
    // are held in registers, and any beyond those are tested after.
    const Searcher who = searcher(i, (p.fixed[i] != 0 ? kFixedFlag : 0) | kWideFlag);
    std::size_t kept = 0;
    for (int q = 0; q < ncol; ++q) kept = within_cut(columns, who, k0[q], k1[q], out, kept);
    for (std::size_t q = pfirst; q < pend; ++q) out[kept++] = wide_pairs[q].second;
    kept = drop_bonded(i, out, kept);
    // Sorted rows: the pair order, and hence every floating-point sum, is independent of the cell
    // traversal order.
    std::sort(out, out + kept);
    return kept;
  }
};

std::size_t NeighborList::pairs() const {
  return list_.size();
}

std::size_t NeighborList::bytes() const {
  return (list_.capacity() + mirror_.capacity() + above_.capacity() + cell_start_.capacity() + cell_items_.capacity() + cell_of_.capacity() +
          fill_.capacity() + upper_i_.capacity() + upper_j_.capacity() + upper_slot_.capacity()) * sizeof(std::int32_t) +
         (offset_.capacity() + upper_offset_.capacity()) * sizeof(std::int64_t) +
         (xb_.capacity() * 8 + sx_.capacity() * 7) * sizeof(float) + sflags_.capacity() +
         sbody_.capacity() * sizeof(std::int32_t) + thread_rows_bytes();
}

std::size_t NeighborList::split(int t, int nt) const {
  const std::size_t n = rows();
  if (t <= 0 || n == 0) return 0;
  if (t >= nt) return n;
  return first_at_cost(cost_before(n) * t / nt);
}

std::size_t NeighborList::split_at(double fraction) const {
  const std::size_t n = rows();
  if (!(fraction > 0) || n == 0) return 0;
  if (fraction >= 1) return n;
  return first_at_cost(static_cast<std::int64_t>(fraction * static_cast<double>(cost_before(n))));
}

std::int64_t NeighborList::cost_before(std::size_t i) const {
  // offset_ is the prefix sum of the row lengths
  return offset_[i] + kParticleCost * static_cast<std::int64_t>(i);
}

std::size_t NeighborList::first_at_cost(std::int64_t target) const {
  std::size_t lo = 0, hi = rows();  // the first i with cost_before(i) >= target
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (cost_before(mid) < target) lo = mid + 1; else hi = mid;
  }
  return lo;
}

bool NeighborList::needs_rebuild(const ParticleState& p, double now) const {
  const std::size_t n = p.size();
  if (xb_.size() != n) return true;
  const double since = now - built_at_;
  if (horizon_ > 0 && since >= horizon_) return true;  // past the horizon the prediction vouches for nothing
  const double ahead = since - 0.5 * horizon_;  // time from mid-horizon (negative before it)
  int flag = 0;
#pragma omp parallel reduction(| : flag)
  {
    const SplitPart part(check_split_, n);  // (one range per thread, by the threads' speeds)
    for (std::size_t i = part.first; i < part.last; ++i) {
      // away from where its velocity at the build would have taken it
      const double dx = p.x[i] - (xb_[i] + vxb_[i] * ahead), dy = p.y[i] - (yb_[i] + vyb_[i] * ahead);
      const double dz = p.z[i] - (zb_[i] + vzb_[i] * ahead);
      const double h = static_cast<double>(hb_[i]) - kSlack;
      if (dx * dx + dy * dy + dz * dz > h * h) flag |= 1;
    }
  }
  check_split_.rebalance();
  return flag != 0;
}

// A build, phase by phase: the predicted paths, the wide particles, the columns, the wide
// particles' rows, every other row, and the mirror slots. Each phase reads what the ones before
// it settled (Build).
void NeighborList::build(const ParticleState& p, const BondTable& bonds, const std::vector<double>& reach, double now) {
  ++builds_;
  built_at_ = now;
  horizon_ = horizon;
  Build b{*this, p, bonds, reach};
  b.n = p.size();
  b.T = horizon;
  b.half = 0.5 * horizon;
  predict_paths(b);
  choose_wide(b);
  bin_columns(b);
  pack_columns(b);
  scan_wide_rows(b);
  scan_rows(b);
  link_mirrors(b);
}

// Each particle's predicted path (where it is at mid-horizon at its velocity now, and that
// velocity), its half-skin h_i and its conservative radius; and, over all of them, their extent in
// x-y, the widest radius, and whether the rigid body's rows can be assembled.
void NeighborList::predict_paths(Build& b) {
  const ParticleState& p = b.p;
  const std::vector<double>& reach = b.reach;
  const std::size_t n = b.n;
  const double T = b.T, half = b.half;
  xb_.resize(n); yb_.resize(n); zb_.resize(n); hb_.resize(n);
  vxb_.resize(n); vyb_.resize(n); vzb_.resize(n); rcb_.resize(n);
  double lx = std::numeric_limits<double>::max(), ly = lx, hx = -lx, hy = -lx, rmax = 0;
  const double h0 = 0.5 * skin;
  // the first particle in a rigid body, the last one not, and the highest body
  std::int64_t first_in_body = static_cast<std::int64_t>(n), last_free = -1, top_body = -1;
#pragma omp parallel for schedule(static) reduction(min : lx, ly, first_in_body) reduction(max : hx, hy, rmax, last_free, top_body)
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t bi = p.body[i];
    first_in_body = std::min(first_in_body, bi >= 0 ? static_cast<std::int64_t>(i) : static_cast<std::int64_t>(n));
    last_free = std::max(last_free, bi < 0 ? static_cast<std::int64_t>(i) : std::int64_t{-1});
    top_body = std::max(top_body, bi);
    xb_[i] = static_cast<float>(p.x[i] + half * p.vx[i]);
    yb_[i] = static_cast<float>(p.y[i] + half * p.vy[i]);
    zb_[i] = static_cast<float>(p.z[i] + half * p.vz[i]);
    // (with no horizon, no prediction: a fixed skin around where it is)
    const double on = T > 0 ? 1.0 : 0.0;
    vxb_[i] = static_cast<float>(on * p.vx[i]); vyb_[i] = static_cast<float>(on * p.vy[i]);
    vzb_[i] = static_cast<float>(on * p.vz[i]);
    lx = std::min(lx, static_cast<double>(xb_[i])); hx = std::max(hx, static_cast<double>(xb_[i]));
    ly = std::min(ly, static_cast<double>(yb_[i])); hy = std::max(hy, static_cast<double>(yb_[i]));
    // its half-skin: how far it strays from that path over the horizon at its last step's
    // acceleration (a particle the stress wave is setting in motion, at rest now, strays its
    // half-skin in a few steps otherwise)
    const double accel = std::sqrt(p.fx[i] * p.fx[i] + p.fy[i] * p.fy[i] + p.fz[i] * p.fz[i]) * p.inv_mass[i];
    const double h = std::max(h0, std::min(0.5 * accel * T * T, 10.0 * h0));
    hb_[i] = static_cast<float>(h);
    // Its conservative radius, for the windows of the search and the cells: its search radius
    // (Build::search_radius) plus its own travel over half the horizon, |v|_1 from the
    // single-precision copy the cut-off test sees. R_i + R_j bounds the pair's cut-off from
    // above (|v_j - v_i|_1 <= |v_i|_1 + |v_j|_1).
    const double speed_l1 = std::abs(static_cast<double>(vxb_[i])) + std::abs(static_cast<double>(vyb_[i])) +
                            std::abs(static_cast<double>(vzb_[i]));
    rcb_[i] = static_cast<float>(reach[i] + hb_[i] + half * speed_l1 * (1.0 + 1e-6) + 2.0 * kSlack);
    // the widest, with room for the single-precision cut-off (the row scan's window radius, rc_of)
    rmax = std::max(rmax, static_cast<double>(rcb_[i]) + kSlack);
  }
  if (n == 0) { lx = ly = hx = hy = 0; }
  b.lx = lx; b.ly = ly; b.hx = hx; b.hy = hy; b.rmax = rmax;
  // Rows [0, nscan) are scanned. With one rigid body whose particles come last, a body particle's
  // partners are all below it (its own body's pairs are excluded) and every one of them lists it:
  // its row is those particles, in order, and is assembled from their rows below (the cut-off
  // test and the exclusions are symmetric to the bit, so it is the row a scan would give).
  b.assembled = assemble_body_rows && top_body == 0 && last_free < first_in_body && first_in_body < static_cast<std::int64_t>(n);
  b.nscan = b.assembled ? static_cast<std::size_t>(first_in_body) : n;
}

// The particles scanned apart (scan_wide_apart): those whose conservative radius (+ kSlack,
// rc_of) is above rcut, at most 1 / wide_share of them, found from a histogram of the radii.
// Every other particle has rc_of <= rcut, so a pair of them within the cut-off (at most
// rc_of(i) + rc_of(j) apart) lies in adjacent columns of cells 2 rcut wide. A rigid body's
// particles whose rows are assembled are never wide.
void NeighborList::choose_wide(Build& b) {
  const std::size_t n = b.n, nscan = b.nscan;
  const double rmax = b.rmax;
  const bool assembled = b.assembled;
  b.rcut = rmax;
  wide_.clear();
  if (!scan_wide_apart || n == 0 || !(rmax > 0)) return;
  constexpr int kBins = 64;
  std::size_t hist[kBins] = {};
  double rbody = 0;
#pragma omp parallel for schedule(static) reduction(+ : hist[:kBins]) reduction(max : rbody)
  for (std::size_t i = 0; i < n; ++i) {
    const double rc = b.rc_of(i);
    // (the top bin for the widest, and for a radius that is not a number, which a state that
    // went bad in this step's drift can give before the step's check catches it)
    hist[rc < rmax ? std::min(kBins - 1, static_cast<int>(rc / rmax * kBins)) : kBins - 1] += 1;
    rbody = std::max(rbody, assembled && i >= nscan ? rc : 0.0);
  }
  const std::size_t most = wide_share > 0 ? n / wide_share : 0;
  std::size_t above = 0;
  int bin = kBins;  // the lowest bin such that the bins from it up hold at most `most` particles
  while (bin > 0 && above + hist[bin - 1] <= most) above += hist[--bin];
  double rcut = std::min(rmax, std::max(rmax * bin / kBins, rbody));
  // (cells only a little smaller leave the rows' runs as many vectors long, so scanning the
  // wide particles apart pays only for cells below kWidePays rmax)
  if (rcut > kWidePays * rmax) rcut = rmax;
  b.rcut = rcut;
  if (rcut >= rmax) return;
  // the wide particles, in ascending order (each thread its static range, then in thread order)
  const int nt = omp_get_max_threads();
  if (static_cast<int>(wide_buf_.size()) < nt) wide_buf_.resize(nt);
#pragma omp parallel
  {
    std::vector<std::int32_t>& mine = wide_buf_[omp_get_thread_num()];
    mine.clear();
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i)
      if (b.rc_of(i) > rcut) mine.push_back(static_cast<std::int32_t>(i));
  }
  for (int t = 0; t < nt; ++t) wide_.insert(wide_.end(), wide_buf_[t].begin(), wide_buf_[t].end());
}

// Columns: a 2-D grid in x-y (the fabric's plane) of cells at least 2 rcut wide, so a thin sheet
// and a tall projectile both cost a few candidates per particle, and the grid has about as many
// cells as the sheet has particles per layer. The particles are binned by a counting sort.
void NeighborList::bin_columns(Build& b) {
  const std::size_t n = b.n;
  const double lx = b.lx, ly = b.ly, hx = b.hx, hy = b.hy;
  const double cell = 2.0 * b.rcut;
  const int ncx = std::max(1, std::min(static_cast<int>((hx - lx) / cell) + 1, 1 << 14));
  const int ncy = std::max(1, std::min(static_cast<int>((hy - ly) / cell) + 1, 1 << 14));
  b.ncx = ncx;
  b.ncy = ncy;
  b.csx = std::max(cell, (hx - lx) / ncx);
  b.csy = std::max(cell, (hy - ly) / ncy);
  const std::size_t ncell = static_cast<std::size_t>(ncx) * ncy;
  b.ncell = ncell;
  if (ncell > 200'000'000) throw std::runtime_error("neighbour search: domain too large for the cell list");
  cell_start_.assign(ncell + 1, 0);
  cell_of_.resize(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i)
    cell_of_[i] = static_cast<std::int32_t>(static_cast<std::size_t>(b.cy_of(yb_[i])) * ncx + b.cx_of(xb_[i]));
  for (std::size_t i = 0; i < n; ++i) ++cell_start_[cell_of_[i] + 1];
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_items_.resize(n);
  fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) cell_items_[fill_[cell_of_[i]]++] = static_cast<std::int32_t>(i);
}

// Each column sorted by z (ties by index, so the order is unique), and the sorted particles'
// predicted paths, search radii, flags and bodies packed contiguously: what the cut-off test reads.
void NeighborList::pack_columns(Build& b) {
  const std::size_t n = b.n, ncell = b.ncell;
  const ParticleState& p = b.p;
  sx_.resize(n); sy_.resize(n); sz_.resize(n); sr_.resize(n); sflags_.resize(n); sbody_.resize(n);
  svx_.resize(n); svy_.resize(n); svz_.resize(n);
#pragma omp parallel for schedule(dynamic, 1024)
  for (std::size_t c = 0; c < ncell; ++c) {
    const auto b0 = cell_items_.begin() + cell_start_[c], b1 = cell_items_.begin() + cell_start_[c + 1];
    if (b1 - b0 > 1)
      std::sort(b0, b1, [&](std::int32_t x, std::int32_t y) { return zb_[x] < zb_[y] || (zb_[x] == zb_[y] && x < y); });
    for (auto it = b0; it != b1; ++it) {
      const std::size_t k = static_cast<std::size_t>(it - cell_items_.begin());
      sx_[k] = xb_[*it]; sy_[k] = yb_[*it]; sz_[k] = zb_[*it];
      sr_[k] = b.search_radius(*it);
      svx_[k] = vxb_[*it]; svy_[k] = vyb_[*it]; svz_[k] = vzb_[*it];
      sflags_[k] = static_cast<std::uint8_t>((p.fixed[*it] != 0 ? kFixedFlag : 0) | (b.rc_of(*it) > b.rcut ? kWideFlag : 0));
      sbody_[k] = p.body[*it];
    }
  }
  b.columns = Columns{sx_.data(),  sy_.data(), sz_.data(),         sr_.data(),     svx_.data(),   svy_.data(),
                      svz_.data(), b.half,     cell_items_.data(), sflags_.data(), sbody_.data()};
}

// The wide particles' rows, scanned first (Build::scan_wide_row). Their pairs with the particles
// that are not wide go into those particles' rows (wide_pairs_, for scan_rows), whose own scans
// skip the wide particles.
void NeighborList::scan_wide_rows(const Build& b) {
  const std::size_t nwide = wide_.size();
  wide_thread_.resize(nwide);
  wide_start_.resize(nwide);
  wide_len_.resize(nwide);
  wide_pairs_.clear();
  if (nwide == 0) return;
#pragma omp parallel
  {
    const int t = omp_get_thread_num();
    std::vector<std::int32_t>& buf = wide_buf_[t];  // (sized to the team when the wide were found)
    std::size_t used = 0;
#pragma omp for schedule(dynamic, 4)
    for (std::size_t w = 0; w < nwide; ++w) {
      const std::size_t kept = b.scan_wide_row(static_cast<std::size_t>(wide_[w]), buf, used);
      wide_thread_[w] = t;
      wide_start_[w] = used;
      wide_len_[w] = static_cast<std::int32_t>(kept);
      used += kept;
    }
  }
  for (std::size_t w = 0; w < nwide; ++w) {
    const std::int32_t* r = wide_buf_[wide_thread_[w]].data() + wide_start_[w];
    for (std::int32_t k = 0; k < wide_len_[w]; ++k)
      if (!(b.rc_of(static_cast<std::size_t>(r[k])) > b.rcut)) wide_pairs_.emplace_back(r[k], wide_[w]);
  }
  std::sort(wide_pairs_.begin(), wide_pairs_.end());
}

// Every row, in one parallel pass: the particles are dealt out in chunks (the projectile's
// particles and the fabric under it have the long candidate lists); each thread scans its chunks
// into its own buffer (scan_chunks), the row counts then give the offsets (lay_out_rows), and each
// thread copies its chunks' rows into the CSR list (copy_chunks).
void NeighborList::scan_rows(const Build& b) {
  const std::size_t n = b.n;
  offset_.resize(n + 1);
  offset_[0] = 0;
  above_.resize(n);
  upper_offset_.resize(n + 1);
  upper_offset_[0] = 0;
  const int nthreads = omp_get_max_threads();
  if (static_cast<int>(thread_rows_.size()) < nthreads) thread_rows_.resize(nthreads);
  if (static_cast<int>(thread_chunks_.size()) < nthreads) thread_chunks_.resize(nthreads);
  if (static_cast<int>(thread_tails_.size()) < nthreads) thread_tails_.resize(nthreads);
  const std::size_t nchunk = (n + kChunk - 1) / kChunk;
  chunk_start_.resize(nchunk);
  int longest = 0;
  bool overrun = false;
#pragma omp parallel reduction(max : longest) reduction(|| : overrun)
  {
    const int t = omp_get_thread_num();
    longest = std::max(longest, scan_chunks(b, t, nchunk));
#pragma omp barrier
#pragma omp single
    longest = std::max(longest, lay_out_rows(b));
    if (!copy_chunks(b, t)) overrun = true;
  }
  longest_row_ = longest;
  if (overrun) throw std::logic_error("neighbour list: a chunk's rows run past its thread's buffer");
}

// Thread t's part of the row scan (called by every thread of scan_rows' team): the chunks it is
// dealt, each row into its buffer, the row's length into offset_[i + 1] and where its partners
// above i start into above_[i]. Returns the longest of its rows.
int NeighborList::scan_chunks(const Build& b, int t, std::size_t nchunk) {
  const std::size_t n = b.n, nscan = b.nscan, nwide = wide_.size();
  std::vector<std::int32_t>& buf = thread_rows_[t];
  std::vector<std::int32_t>& mine = thread_chunks_[t];
  mine.clear();
  if (mine.capacity() < nchunk) mine.reserve(nchunk);  // (kept between builds)
  // how many of this thread's rows list each body particle (the assembled rows' lengths)
  std::vector<std::int32_t>& tails = thread_tails_[t];
  tails.assign(n - nscan, 0);  // (kept between builds: no allocation once sized)
  std::size_t used = 0;
  int longest = 0;
#pragma omp for schedule(dynamic, 1) nowait
  for (std::size_t ch = 0; ch < nchunk; ++ch) {
    mine.push_back(static_cast<std::int32_t>(ch));
    chunk_start_[ch] = used;
    const std::size_t first = ch * kChunk;
    // the chunk's first wide particle, and its first pair with one (both lists ascending)
    std::size_t wcur = static_cast<std::size_t>(
        std::lower_bound(wide_.begin(), wide_.end(), static_cast<std::int32_t>(first)) - wide_.begin());
    const std::pair<std::int32_t, std::int32_t> first_pair(static_cast<std::int32_t>(first), -1);
    std::size_t pcur = static_cast<std::size_t>(
        std::lower_bound(wide_pairs_.begin(), wide_pairs_.end(), first_pair) - wide_pairs_.begin());
    for (std::size_t i = first, i_end = std::min(n, (ch + 1) * kChunk); i < i_end; ++i) {
      if (i >= nscan) {  // assembled in lay_out_rows and link_mirrors
        above_[i] = 0;
        offset_[i + 1] = 0;
        continue;
      }
      const bool wide = wcur < nwide && static_cast<std::size_t>(wide_[wcur]) == i;  // scanned apart: its row from there
      const std::size_t kept = wide ? b.copy_wide_row(wcur++, buf, used) : b.scan_row(i, pcur, buf, used);
      const std::int32_t* out = buf.data() + used;
      // where the row's partners above i start (first_above), while the row is at hand
      above_[i] = static_cast<std::int32_t>(std::upper_bound(out, out + kept, static_cast<std::int32_t>(i)) - out);
      // the body particles it lists: the row's tail
      for (std::size_t k = kept; k > 0 && static_cast<std::size_t>(out[k - 1]) >= nscan; --k) ++tails[out[k - 1] - nscan];
      offset_[i + 1] = static_cast<std::int64_t>(kept);
      longest = std::max(longest, static_cast<int>(kept));
      used += kept;
    }
  }
  return longest;
}

// Once every row is scanned (one thread of the team): the assembled rows' lengths, all their
// partners being below them; the row offsets and the upper pairs' (each row's partners above its
// particle); and the list and the upper pairs sized for them. Returns the longest assembled row.
int NeighborList::lay_out_rows(const Build& b) {
  const std::size_t n = b.n, nscan = b.nscan;
  const int team = omp_get_num_threads();  // (this build's team)
  int longest = 0;
  for (std::size_t i = nscan; i < n; ++i) {
    std::int32_t c = 0;
    for (int q = 0; q < team; ++q) c += thread_tails_[q][i - nscan];
    offset_[i + 1] = c;
    above_[i] = c;
    longest = std::max(longest, static_cast<int>(c));
  }
  for (std::size_t i = 0; i < n; ++i) {
    upper_offset_[i + 1] = upper_offset_[i] + static_cast<std::size_t>(offset_[i + 1] - above_[i]);
    offset_[i + 1] += offset_[i];
  }
  const std::size_t all = static_cast<std::size_t>(offset_[n]);
  // Grow with headroom so the list is rarely reallocated as contacts multiply.
  if (all > list_.capacity()) list_.reserve(all + all / 2 + 1024);
  list_.resize(all);
  // The upper pairs as one flat list (kept between builds: no allocation once grown).
  const std::size_t nup = upper_offset_[n];
  for (auto* v : {&upper_i_, &upper_j_}) {
    if (v->capacity() < nup) v->reserve(nup + nup / 2 + 1024);
    v->resize(nup);
  }
  if (upper_slot_.capacity() < nup) upper_slot_.reserve(nup + nup / 2 + 1024);
  upper_slot_.resize(nup);
  return longest;
}

// Thread t's chunks' rows into the list, and their upper pairs, from its buffer. Returns false if
// a chunk's rows would run past the buffer (which cannot happen: the scan wrote them).
bool NeighborList::copy_chunks(const Build& b, int t) {
  const std::vector<std::int32_t>& buf = thread_rows_[t];
  bool fits = true;
  for (const std::int32_t ch : thread_chunks_[t]) {
    const std::size_t i0 = static_cast<std::size_t>(ch) * kChunk, i1 = std::min(b.nscan, i0 + kChunk);
    if (i0 >= i1) continue;  // (only assembled rows: nothing in the buffer)
    const std::int32_t* from = buf.data() + chunk_start_[ch];
    const std::size_t len = static_cast<std::size_t>(offset_[i1] - offset_[i0]);
    if (chunk_start_[ch] + len > buf.size()) { fits = false; continue; }
    std::copy(from, from + len, list_.begin() + offset_[i0]);
    for (std::size_t i = i0; i < i1; ++i) {
      const std::int32_t* r = from + (offset_[i] - offset_[i0]);
      std::size_t u = upper_offset_[i];
      for (std::int32_t k = above_[i]; k < count(i); ++k, ++u) {
        upper_i_[u] = static_cast<std::int32_t>(i);
        upper_j_[u] = r[k];
        upper_slot_[u] = static_cast<std::uint32_t>(slot(i, k));
      }
    }
  }
  return fits;
}

// Mirror slots: for the entry of j in row i (j > i), where i sits in row j, and back; and the
// assembled rows' entries. Rows are sorted, so row j's partners below j are met in the upper
// pairs' order (ascending i): the k-th upper pair that names j comes from row j's k-th entry. Each
// thread walks the upper pairs and takes those whose j is in its range, with a cursor per row
// (cell_of_, free after the scan), instead of a binary search in row j per pair (whose row is
// anywhere in memory).
void NeighborList::link_mirrors(const Build& b) {
  const std::size_t n = b.n, nscan = b.nscan;
  if (list_.size() >= std::numeric_limits<std::uint32_t>::max())
    throw std::runtime_error("neighbour list: more slots than a 32-bit mirror index can name");
  if (mirror_.capacity() < list_.size()) mirror_.reserve(list_.capacity());
  mirror_.resize(list_.size());
  std::int32_t* cursor = cell_of_.data();  // (n entries)
  bool asymmetric = false;
#pragma omp parallel reduction(|| : asymmetric)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const std::size_t j0 = n * t / nt, j1 = n * (t + 1) / nt;
    for (std::size_t j = j0; j < j1; ++j) cursor[j] = 0;
    // (i < j < j1, so no pair past row j1's; the pairs of rows below j0 mostly name j below j0
    // too, the list's partners being close on the Morton curve, so the test below predicts well)
    for (std::size_t u = 0, u_end = upper_offset_[j1]; u < u_end; ++u) {
      const std::size_t j = static_cast<std::size_t>(upper_j_[u]);
      if (j < j0 || j >= j1) continue;
      const std::int32_t k = cursor[j]++;
      if (k >= above_[j]) { asymmetric = true; break; }
      if (j >= nscan) list_[slot(j, k)] = upper_i_[u];  // an assembled row
      else if (row(j)[k] != upper_i_[u]) { asymmetric = true; break; }
      const std::size_t a = upper_slot_[u], c = slot(j, k);
      mirror_[a] = static_cast<std::uint32_t>(c);
      mirror_[c] = static_cast<std::uint32_t>(a);
    }
    // every partner below j was met
    for (std::size_t j = j0; j < j1 && !asymmetric; ++j) asymmetric = cursor[j] != above_[j];
  }
  if (asymmetric) throw std::logic_error("neighbour list: a pair is listed in one row only");
}

}  // namespace weft
