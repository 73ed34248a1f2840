#include "interactions/forces.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

#include <omp.h>

#include "core/units.hpp"
#include "interactions/ellipsoid_overlap.hpp"
#include "materials/compression_step.hpp"
#include "materials/tension_bar.hpp"

namespace weft {

namespace {
// Every per-particle double array of the scratch, in one place for sizing and for the
// memory count (S is ForceScratch or const ForceScratch).
template <class S>
auto particle_arrays(S& s) {
  return std::array{&s.reach, &s.damage_increment, &s.heat_damage, &s.heat_viscous, &s.heat_conduction,
                    &s.wx, &s.wy, &s.wz, &s.eos_stiffness, &s.bar_k, &s.vx_end, &s.vy_end, &s.vz_end,
                    &s.wx_end, &s.wy_end, &s.wz_end};
}
}  // namespace

void ForceScratch::resize_particles(std::size_t n) {
  for (auto* v : particle_arrays(*this)) v->assign(n, 0.0);
  contacts.assign(n, 0);
  pair_count.assign(n, 0);
  contact_type.assign(n, 0);
  contact_types.clear();
  eos_current.assign(n, 0);
}
std::size_t ForceScratch::bytes() const {
  std::size_t b = 0;
  for (const auto* v : particle_arrays(*this)) b += v->capacity() * sizeof(double);
  b += bars.capacity() * sizeof(BarRecord);
  for (const auto& a : arenas) b += a.capacity() * sizeof(PairRecord);
  for (const auto& st : stages) b += st.bytes();
  for (const auto& st : contact_stages) b += st.bytes();
  b += contact_types.capacity() * sizeof(ContactType);
  return b + eos_current.capacity() + (contacts.capacity() + pair_count.capacity()) * sizeof(std::int32_t) +
         contact_type.capacity() * sizeof(std::uint32_t) +
         (slot_record.capacity() + arena_used.capacity()) * sizeof(std::uint32_t);
}

std::uint32_t ForceScratch::intern(const ContactType& t, ContactTypeIndex& index) {
  const auto [it, added] = index.try_emplace(t.key(), static_cast<std::uint32_t>(contact_types.size()));
  if (added) contact_types.push_back(t);
  return it->second;
}

void ForceScratch::resize_bars(std::size_t n) {
  bars.assign(n, BarRecord{});
}

void ForceScratch::reset_share_counters(int nshares) {
  const int blocks = (nshares + kSharesPerThread - 1) / kSharesPerThread;
  if (share_counter_count < 2 * blocks) {
    share_counters = std::make_unique<ShareCounter[]>(2 * blocks);
    share_counter_count = 2 * blocks;
  }
  for (int k = 0; k < share_counter_count; ++k) share_counters[k].next.store(0, std::memory_order_relaxed);
}

namespace {
// Called by every thread of a parallel region: runs f(share) once for each of the nshares
// shares, over all threads together. Thread t first takes the shares of its own block, in
// order (block t: about the rows that the particle loops give it, whose cuts ThreadSplit moves
// by the threads' speeds), then helps the other blocks, taking each one's next share, so the threads
// finish together. Dealing every share to whichever thread came free (schedule(dynamic)) would
// lose that match, and with it the cache: a thread would take rows whose particles and records
// another thread's loops left in that thread's cache (docs/performance.md, "Threads and
// determinism"). set: 0 or 1, the counters reset_share_counters zeroed.
template <class F>
inline void deal_shares(ForceScratch& s, int nshares, int set, F&& f) {
  const int spt = ForceScratch::kSharesPerThread;
  const int blocks = (nshares + spt - 1) / spt;
  const int t = omp_get_thread_num();
  ForceScratch::ShareCounter* counters = s.share_counters.get() + set * blocks;
  for (int q = 0; q < blocks; ++q) {
    const int b = (t + q) % blocks;  // its own block first, then the next ones
    for (;;) {
      const int k = counters[b].next.fetch_add(1, std::memory_order_relaxed);
      if (k >= spt || b * spt + k >= nshares) break;
      f(b * spt + k);
    }
  }
}
}  // namespace

void ForceScratch::resize_slots(std::size_t n) {
  slot_record.assign(n, kNoRecord);
}

void update_angular_velocities(const ParticleState& p, ForceScratch& s) {
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (!p.fixed[i] && p.body[i] < 0) {
      const Vec3 w = world_angular_velocity(p.orientation(i), {p.lx[i], p.ly[i], p.lz[i]},
                                            {p.inv_ix[i], p.inv_iy[i], p.inv_iz[i]});
      s.wx[i] = w.x; s.wy[i] = w.y; s.wz[i] = w.z;
    } else if (p.fixed[i]) {
      s.wx[i] = s.wy[i] = s.wz[i] = 0;
    }
  }
}

namespace {
// Where a touching pair's friction acts: the plane of the lens circle, at lev_i from c_i and lev_j
// from c_j along the unit line of centres n (r_i, r_j the directional radii of the overlap
// model). Computed from j's row, n flips sign and the levers swap, so the contact point is the same.
struct ContactPoint {
  Vec3 n, rci, rcj;  // unit i -> j; levers from c_i and from c_j to the contact point
  double lev_i = 0, lev_j = 0;  // their lengths along n
};
inline ContactPoint contact_point_at(const Vec3& n, double lev_i, double lev_j) {
  return {n, n * lev_i, n * (-lev_j), lev_i, lev_j};
}
// The contact point pass 2 stored with the friction force (single precision).
inline ContactPoint stored_contact_point(const ForceScratch::PairRecord& rec) {
  return contact_point_at(Vec3{rec.nx, rec.ny, rec.nz}, rec.lev_i, rec.lev_j);
}
// Slip of i relative to j at the contact point, for the given velocities (eqs 5.38-5.40 with the
// rotational velocities at the contact point).
inline Vec3 contact_slip(const Vec3& n, const Vec3& rci, const Vec3& rcj, const Vec3& vi, const Vec3& wi, const Vec3& vj,
                         const Vec3& wj) {
  const Vec3 vrel = (vi + cross(wi, rci)) - (vj + cross(wj, rcj));
  return vrel - n * dot(vrel, n);
}
inline Vec3 contact_slip(const ContactPoint& c, const Vec3& vi, const Vec3& wi, const Vec3& vj, const Vec3& wj) {
  return contact_slip(c.n, c.rci, c.rcj, vi, wi, vj, wj);
}
}  // namespace

namespace {
// Bulk stiffness -dP/dV = dP/dmu V_ref / V^2 of particle i at specific internal energy u.
inline double bulk_stiffness(const ParticleState& p, std::size_t i, const EquationOfState& eos, double mu, double u) {
  return eos.stiffness(mu, u) * p.vol_ref[i] / (p.vol[i] * p.vol[i]);
}
}  // namespace

void compression_update(ParticleState& p, std::size_t i, const EquationOfState& eos, ForceScratch& s) {
  const CompressionStep r = compression_step(p.vol[i], p.vol_prev[i], p.vol_ref[i], p.mass[i], p.pressure[i],
                                             p.internal_energy[i], [&](double mu) { return AffineLawAt{eos.affine(mu)}; });
  p.internal_energy[i] = r.U;
  p.pressure[i] = r.P;
  p.vol_prev[i] = p.vol[i];
  s.eos_stiffness[i] = r.stiffness;
  s.eos_current[i] = 1;
}

namespace {
// The compression updates due in one block of compute_overlaps (up to kCapacity, all of one
// law): staged, padded to whole vectors with copies of the first, and evaluated by the law's
// batch (EquationOfState::compression_steps: one call for the stage, one vectorised loop of
// compression_step, as compression_update does, with the law's coefficients inline or, for a law
// with its own batch, first for the whole stage: MixtureEos::affine_batch). One particle's update
// is a chain of two divisions and the law's polynomials (the mixture's: a table look-up and a
// third division as well), which the processor would overlap with only the next few particles'
// gathers if each were updated in turn; staged, a whole vector of particles divides at once.
// Every update takes this loop, whichever block and thread it falls in, so its rounding is the
// same for any cut of the particles and any number of threads: a vectorised loop and a particle's
// own update may place the compiler's fused multiply-adds differently (for Mie-Grueneisen the two
// give the same bits on the development host; tests/test_forces.cpp checks the agreement for
// every law).
struct CompressionStage {
  static constexpr std::size_t kLanes = 8, kCapacity = 256;
  std::size_t n = 0;
  alignas(64) std::int32_t index[kCapacity + kLanes];
  alignas(64) double V[kCapacity + kLanes], V_prev[kCapacity + kLanes], V_ref[kCapacity + kLanes],
      mass[kCapacity + kLanes], P0[kCapacity + kLanes], U0[kCapacity + kLanes];
  const EquationOfState* law = nullptr;  // the staged particles' law (one at a time)
  alignas(64) double U[kCapacity + kLanes], P[kCapacity + kLanes], stiffness[kCapacity + kLanes];
  // the law's compression and affine form at each staged particle, for a law that computes them
  // for the whole stage first (CompressionBatch)
  alignas(64) double mu[kCapacity + kLanes], a[kCapacity + kLanes], b[kCapacity + kLanes], da[kCapacity + kLanes],
      db[kCapacity + kLanes];

  // Particle i, whose law is `of`, staged (the stage applied first where it is full or holds
  // another law's particles).
  void add(ParticleState& p, ForceScratch& s, std::size_t i, const EquationOfState& of) {
    if (n == kCapacity || (n > 0 && law != &of)) apply(p, s);
    law = &of;
    index[n] = static_cast<std::int32_t>(i);
    V[n] = p.vol[i]; V_prev[n] = p.vol_prev[i]; V_ref[n] = p.vol_ref[i]; mass[n] = p.mass[i];
    P0[n] = p.pressure[i]; U0[n] = p.internal_energy[i];
    ++n;
  }
  // The staged updates into their particles; the stage is then empty.
  void apply(ParticleState& p, ForceScratch& s) {
    if (n == 0) return;
    const std::size_t padded = (n + kLanes - 1) / kLanes * kLanes;
    for (std::size_t c = n; c < padded; ++c) {
      V[c] = V[0]; V_prev[c] = V_prev[0]; V_ref[c] = V_ref[0]; mass[c] = mass[0]; P0[c] = P0[0]; U0[c] = U0[0];
    }
    law->compression_steps({padded, V, V_prev, V_ref, mass, P0, U0, U, P, stiffness, mu, a, b, da, db});
    for (std::size_t c = 0; c < n; ++c) {
      const std::size_t i = static_cast<std::size_t>(index[c]);
      p.internal_energy[i] = U[c];
      p.pressure[i] = P[c];
      p.vol_prev[i] = V[c];
      s.eos_stiffness[i] = stiffness[c];
      s.eos_current[i] = 1;
    }
    n = 0;
  }
};
}  // namespace

void update_eos_stiffness(const ParticleState& p, const std::vector<Material>& materials, ForceScratch& s) {
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const double mu = p.vol_ref[i] / p.vol[i] - 1.0;
    s.eos_stiffness[i] = bulk_stiffness(p, i, materials[p.material[i]].eos, mu, p.internal_energy[i] / p.mass[i]);
  }
}

namespace {
// One staged pair: separation, orientations and inverse squared semi-axes in; the overlap and
// its gradients (pair_overlap) and the two directional radii out.
#pragma omp declare simd
inline void overlap_one(double dx, double dy, double dz, double qiw, double qix, double qiy, double qiz, double qjw,
                        double qjx, double qjy, double qjz, double ia, double ib, double ic, double ja, double jb,
                        double jc, double& ov, double& area, double& reff, double& gx, double& gy, double& gz,
                        double& tix, double& tiy, double& tiz, double& tjx, double& tjy, double& tjz, double& rdi,
                        double& rdj) {
  const Vec3 d{dx, dy, dz};
  const double dist = std::sqrt(dot(d, d));
  const Vec3 nrm = d / dist;
  const Quat qi{qiw, qix, qiy, qiz}, qj{qjw, qjx, qjy, qjz};
  const DirectionalRadius ri = directional_radius(qi, Vec3{ia, ib, ic}, nrm, dist);
  const DirectionalRadius rj = directional_radius(qj, Vec3{ja, jb, jc}, nrm, dist);
  const PairOverlap po = pair_overlap(d, dist, ri, rj);
  ov = po.volume; area = po.area; reff = po.r_eff;
  gx = po.grad_xj.x; gy = po.grad_xj.y; gz = po.grad_xj.z;
  tix = po.grad_theta_i.x; tiy = po.grad_theta_i.y; tiz = po.grad_theta_i.z;
  tjx = po.grad_theta_j.x; tjy = po.grad_theta_j.y; tjz = po.grad_theta_j.z;
  rdi = ri.r; rdj = rj.r;
}
// The overlaps of the n staged pairs of one block (compute_overlaps): the same functions as for
// one pair, over arrays, so the compiler vectorises the loop (every function is inline and
// without branches). The arrays do not alias.
void overlap_block(ForceScratch::OverlapStage& st, std::size_t n) {
  const double* __restrict dx = st.dx.data(); const double* __restrict dy = st.dy.data();
  const double* __restrict dz = st.dz.data();
  const double* __restrict qiw = st.qiw.data(); const double* __restrict qix = st.qix.data();
  const double* __restrict qiy = st.qiy.data(); const double* __restrict qiz = st.qiz.data();
  const double* __restrict qjw = st.qjw.data(); const double* __restrict qjx = st.qjx.data();
  const double* __restrict qjy = st.qjy.data(); const double* __restrict qjz = st.qjz.data();
  const double* __restrict ia = st.ia.data(); const double* __restrict ib = st.ib.data();
  const double* __restrict ic = st.ic.data(); const double* __restrict ja = st.ja.data();
  const double* __restrict jb = st.jb.data(); const double* __restrict jc = st.jc.data();
  double* __restrict ov = st.ov.data(); double* __restrict area = st.area.data(); double* __restrict reff = st.reff.data();
  double* __restrict gx = st.gx.data(); double* __restrict gy = st.gy.data(); double* __restrict gz = st.gz.data();
  double* __restrict tix = st.tix.data(); double* __restrict tiy = st.tiy.data(); double* __restrict tiz = st.tiz.data();
  double* __restrict tjx = st.tjx.data(); double* __restrict tjy = st.tjy.data(); double* __restrict tjz = st.tjz.data();
  double* __restrict rdi = st.rdi.data(); double* __restrict rdj = st.rdj.data();
#pragma omp simd simdlen(8)
  for (std::size_t c = 0; c < n; ++c)
    overlap_one(dx[c], dy[c], dz[c], qiw[c], qix[c], qiy[c], qiz[c], qjw[c], qjx[c], qjy[c], qjz[c], ia[c], ib[c], ic[c],
                ja[c], jb[c], jc[c], ov[c], area[c], reff[c], gx[c], gy[c], gz[c], tix[c], tiy[c], tiz[c], tjx[c], tjy[c],
                tjz[c], rdi[c], rdj[c]);
}
}  // namespace

void compute_overlaps(ParticleState& p, const NeighborList& nl, const ContactLaw& law, ForceScratch& s,
                      const std::vector<Material>* materials) {
  if (nl.rows() != p.size()) throw std::logic_error("contact pass: the neighbour list is not built for these particles");
  const int nthreads = omp_get_max_threads();
  const int nshares = ForceScratch::pair_shares(nthreads);
  if (static_cast<int>(s.arenas.size()) < nshares) s.arenas.resize(nshares);
  if (static_cast<int>(s.stages.size()) < nthreads) s.stages.resize(nthreads);
  s.arena_used.assign(nshares, 0);  // (no allocation once sized)
  s.reset_share_counters(nshares);
  // The gather reads a record for every slot, a real one or this empty one (no branch).
  static const ForceScratch::PairRecord no_pair{};
  if (s.contact_type.size() != p.size() || (p.size() > 0 && s.contact_types.empty()))
    throw std::logic_error("contact pass: the particles' contact types are not set");
  const ForceScratch::ContactType* types = s.contact_types.data();
  bool full = false;
#pragma omp parallel reduction(|| : full)
  {
    ForceScratch::OverlapStage& st = s.stages[omp_get_thread_num()];
    // Each pair once, from its lower particle's row; both of its slots name the record. The rows
    // are cut into nshares contiguous shares, balanced by their listed entries
    // (NeighborList::share), more shares than threads, dealt out by deal_shares (each thread its
    // own block first, then helping the others): the VM's two vCPUs differ in memory speed, and
    // with one share per thread the faster would wait for the slower (ForceScratch::pair_shares). A share's
    // records sit in its arena in particle order, and the later passes take the same shares,
    // arena by arena.
    // No record yet for any slot; a touching pair then names its record in both of its slots
    // (the mirror may be in another share's rows, hence the barrier after this loop).
#pragma omp for schedule(static) nowait
    for (int sh = 0; sh < nshares; ++sh) {
      const auto [i0, i1] = nl.share(sh, nshares);
      std::fill(s.slot_record.begin() + static_cast<std::ptrdiff_t>(nl.slot(i0, 0)),
                s.slot_record.begin() + static_cast<std::ptrdiff_t>(nl.slot(i1, 0)), ForceScratch::kNoRecord);
    }
    constexpr std::size_t kBlock = 256;
    // Each particle's volume from all of its pairs (both halves of its row), and its row packed
    // to the records it touches, for the gathers of the later passes.
    auto gather = [&](std::size_t i) -> bool {
      const int cnt = nl.count(i);
      std::uint32_t* rec_of = s.slot_record.data() + nl.slot(i, 0);
      double osum = 0;
      std::int32_t touching = 0, m = 0;
      for (int k = 0; k < cnt; ++k) {
        const std::uint32_t r = rec_of[k];
        const bool listed = r != ForceScratch::kNoRecord;
        const ForceScratch::PairRecord& rec = listed ? s.ref(r) : no_pair;
        touching += rec.area > 0 ? 1 : 0;
        osum += rec.ov;
        rec_of[m] = r;
        m += listed ? 1 : 0;
      }
      s.pair_count[i] = m;
      s.contacts[i] = touching;
      p.vol[i] = p.vol_free[i] - law.overlap_share * osum;
      // Whether its compression update is due (with no change of volume since an update at this
      // energy, the update would give the same: dU = 0, and the same pressure and stiffness;
      // most of the fabric touches nothing). The caller does it.
      return materials && (p.vol[i] != p.vol_prev[i] || !s.eos_current[i]);
    };
    // A particle's compression update, once its volume is known: staged (CompressionStage; the
    // stage is applied after the block).
    CompressionStage stage;  // (on the thread's stack: 47 KB)
    auto compress = [&](std::size_t i) { stage.add(p, s, i, (*materials)[p.material[i]].eos); };
    constexpr std::size_t kOverlapLanes = 8;
    constexpr std::size_t kCandidateAhead = 64, kStageAhead = 16;  // software prefetch distances
    const std::int32_t* up_i = nl.upper_i();
    const std::int32_t* up_j = nl.upper_j();
    const std::uint32_t* up_slot = nl.upper_slot();
    // A particle whose pairs all have their lower particle in its share has all its records once
    // its own row is done: it is gathered right after its block of rows, while the block's
    // records are in cache. The few whose lowest partner is in an earlier share wait for the
    // barrier (rows are sorted, so row(i)[0] is the lowest partner).
    auto ready = [&](std::size_t i, std::size_t i0) {
      return nl.count(i) == 0 || static_cast<std::size_t>(nl.row(i)[0]) >= i0;
    };
#pragma omp barrier
    deal_shares(s, nshares, 0, [&](const int sh) {
      const auto [i0, i1] = nl.share(sh, nshares);
      std::vector<ForceScratch::PairRecord>& arena = s.arenas[sh];
      std::uint32_t used = 0;
      const std::uint32_t tag = static_cast<std::uint32_t>(sh) << ForceScratch::kArenaBits;
      for (std::size_t b0 = i0; b0 < i1; b0 += kBlock) {
        const std::size_t b1 = std::min(i1, b0 + kBlock);
        const std::size_t u0 = nl.upper_begin(b0), u1 = nl.upper_begin(b1);
        if (st.size() < u1 - u0 + kOverlapLanes) st.resize(u1 - u0 + (u1 - u0) / 2 + 256);
        // 1. The block's pairs within reach (the sum of the two largest semi-axes), without a
        //    branch: each is written, and counted only if it passes.
        std::uint32_t* cand = st.pair.data();
        std::size_t nc = 0;
        // The upper partner j is anywhere in the list's reach (another yarn, another layer): its
        // position and reach are fetched kCandidateAhead pairs ahead, and its orientation and
        // shape kStageAhead candidates ahead in step 2: the hardware prefetcher follows i's
        // order but cannot guess j's, and each miss would otherwise stall the loop.
        for (std::size_t u = u0; u < u1; ++u) {
          if (u + kCandidateAhead < u1) {
            const std::int32_t ja = up_j[u + kCandidateAhead];
            __builtin_prefetch(&p.x[ja]); __builtin_prefetch(&p.y[ja]); __builtin_prefetch(&p.z[ja]);
            __builtin_prefetch(&s.reach[ja]);
          }
          const std::int32_t i = up_i[u], j = up_j[u];
          const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], dz = p.z[j] - p.z[i];
          const double dist2 = dx * dx + dy * dy + dz * dz;
          const double reach = s.reach[i] + s.reach[j];
          cand[nc] = static_cast<std::uint32_t>(u);
          st.dx[nc] = dx; st.dy[nc] = dy; st.dz[nc] = dz;
          nc += (dist2 < reach * reach) & (dist2 > 0) ? 1 : 0;
        }
        // 2. The rest of their inputs, staged.
        for (std::size_t c = 0; c < nc; ++c) {
          if (c + kStageAhead < nc) {
            const std::int32_t ja = up_j[cand[c + kStageAhead]];
            __builtin_prefetch(&p.qw[ja]); __builtin_prefetch(&p.qx[ja]); __builtin_prefetch(&p.qy[ja]);
            __builtin_prefetch(&p.qz[ja]);
            __builtin_prefetch(&s.contact_type[ja]);
          }
          const std::int32_t i = up_i[cand[c]], j = up_j[cand[c]];
          st.qiw[c] = p.qw[i]; st.qix[c] = p.qx[i]; st.qiy[c] = p.qy[i]; st.qiz[c] = p.qz[i];
          st.qjw[c] = p.qw[j]; st.qjx[c] = p.qx[j]; st.qjy[c] = p.qy[j]; st.qjz[c] = p.qz[j];
          const ForceScratch::ContactType& ti = types[s.contact_type[i]];
          const ForceScratch::ContactType& tj = types[s.contact_type[j]];
          st.ia[c] = ti.inv_a2; st.ib[c] = ti.inv_b2; st.ic[c] = ti.inv_c2;
          st.ja[c] = tj.inv_a2; st.jb[c] = tj.inv_b2; st.jc[c] = tj.inv_c2;
        }
        // 3. Their overlaps, one vectorised loop: the directional radii along the line of centres,
        //    their gradients, the lens and its gradients (ellipsoid_overlap.hpp). Padded to whole
        //    vectors with copies of the first pair, so every pair takes the vector path: a pair's
        //    rounding must not depend on where it falls in the block (a resumed run, whose list
        //    holds other non-touching pairs, would round differently).
        const std::size_t padded = (nc + kOverlapLanes - 1) / kOverlapLanes * kOverlapLanes;
        for (std::size_t c = nc; c < padded; ++c) st.copy(0, c);
        overlap_block(st, padded);
        // 4. A record for each pair that overlaps, named in both of its slots. The overlapping
        //    ones are picked first without a branch (about half of the candidates overlap, so a
        //    branch would mispredict).
        std::uint32_t* touching = st.touching.data();
        std::size_t nt = 0;
        for (std::size_t c = 0; c < nc; ++c) {
          touching[nt] = static_cast<std::uint32_t>(c);
          nt += st.ov[c] > 0 ? 1 : 0;
        }
        for (std::size_t q = 0; q < nt; ++q) {
          const std::size_t c = touching[q];
          if (used >= (1u << ForceScratch::kArenaBits)) { full = true; continue; }
          // grows rarely (kept between steps), by a quarter: reserve first, or resize would double it
          if (used == arena.size()) {
            const std::size_t grown = std::min<std::size_t>(arena.size() + arena.size() / 4 + 256, 1u << ForceScratch::kArenaBits);
            arena.reserve(grown);
            arena.resize(grown);
          }
          const std::uint32_t u = cand[c];
          const std::size_t slot = up_slot[u];
          s.slot_record[slot] = s.slot_record[nl.mirror(slot)] = tag | used;
          ForceScratch::PairRecord& ps = arena[used++];
          ps.i = up_i[u];
          ps.j = up_j[u];
          ps.ov = st.ov[c];
          ps.area = st.area[c];
          ps.reff = static_cast<float>(st.reff[c]);
          ps.gx = static_cast<float>(st.gx[c]); ps.gy = static_cast<float>(st.gy[c]); ps.gz = static_cast<float>(st.gz[c]);
          ps.ttix = static_cast<float>(st.tix[c]); ps.ttiy = static_cast<float>(st.tiy[c]);
          ps.ttiz = static_cast<float>(st.tiz[c]);
          ps.ttjx = static_cast<float>(st.tjx[c]); ps.ttjy = static_cast<float>(st.tjy[c]);
          ps.ttjz = static_cast<float>(st.tjz[c]);
          ps.rdi = static_cast<float>(st.rdi[c]);
          ps.rdj = static_cast<float>(st.rdj[c]);
          ps.frx = ps.fry = ps.frz = 0;
        }
        for (std::size_t i = b0; i < b1; ++i)
          if (ready(i, i0) && gather(i)) compress(i);
        stage.apply(p, s);
      }
      s.arena_used[sh] = used;
    });
#pragma omp barrier
    // (every record exists)
    deal_shares(s, nshares, 1, [&](const int sh) {
      const auto [i0, i1] = nl.share(sh, nshares);
      for (std::size_t i = i0; i < i1; ++i)
        if (!ready(i, i0) && gather(i)) compress(i);
      stage.apply(p, s);
    });
  }
  if (full) throw std::runtime_error("contact records: more touching pairs in one share of the rows than the record index can name");
}

namespace {
// Runs body(record) over every record in use, arena by arena (one share of compute_overlaps's
// rows each), dealt out as compute_overlaps dealt them (deal_shares), so each thread reads the
// records it wrote while they are still in its cache; dealing them in small chunks would hand
// them to the other thread.
template <class Body>
inline void for_each_pair(ForceScratch& s, Body&& body) {
  const int narenas = static_cast<int>(s.arena_used.size());
  s.reset_share_counters(narenas);
#pragma omp parallel
  deal_shares(s, narenas, 0, [&](const int a) {
    ForceScratch::PairRecord* rec = s.arenas[a].data();
    const std::uint32_t used = s.arena_used[a];
    for (std::uint32_t r = 0; r < used; ++r) body(rec[r]);
  });
}
}  // namespace

namespace {
// Everything one contact pair does this step (pass 2), for the staged pairs of a block: the
// pressure force and torques, the pairwise viscosity, conduction and the contact friction
// (eqs 5.30-5.42). Inline functions without branches (each case is computed and selected), over
// arrays, so the loop vectorises; a lane that does not slide computes NaNs that are never chosen.
struct ContactLaws {
  double w, damping_ratio, conductivity, dt;
  double friction_on;  // 1 or 0 (a number: a select on a condition shared by all lanes does not vectorise)
  ContactFriction friction;
};
// (always inlined: the simd loop then vectorises its body; a call would need a simd clone)
// kReferenceLaw: FrictionLaw::reference (friction.hpp): the pair's mean material stress on its
// nominal area, at the centres; otherwise the Coulomb law at the contact point.
template <bool kMinimumStick, bool kReferenceLaw>
[[gnu::always_inline]] inline void contact_one(const ContactLaws L, double gx, double gy, double gz, double tix,
    double tiy, double tiz, double tjx, double tjy, double tjz, double area, double reff, double rdi, double rdj,
    double peff, double bulk, double dx, double dy, double dz, double vix, double viy, double viz, double vjx,
    double vjy, double vjz, double wix, double wiy, double wiz, double wjx, double wjy, double wjz, double qiw,
    double qix, double qiy, double qiz, double qjw, double qjx, double qjy, double qjz, double imi, double imj,
    double iix, double iiy, double iiz, double ijx, double ijy, double ijz, double tau0, double busy, double mred,
    double mmin, double dT, double anom, double& o_fx, double& o_fy, double& o_fz, double& o_oix, double& o_oiy, double& o_oiz,
    double& o_ojx, double& o_ojy, double& o_ojz, double& o_kc, double& o_heat, double& o_conducted, double& o_frx,
    double& o_fry, double& o_frz, double& o_nx, double& o_ny, double& o_nz, double& o_lev_i, double& o_lev_j) {
  Vec3 f = Vec3{gx, gy, gz} * peff;
  Vec3 ti = Vec3{tix, tiy, tiz} * (-peff);
  Vec3 tj = Vec3{tjx, tjy, tjz} * (-peff);
  // Contact stiffness dF/d(dist): the pressure rise of both particles on the contact area, plus
  // the growth of the contact area under the current pressure.
  const double A = area;
  const double kc = bulk * A * A + peff * 2.0 * units::pi * reff;
  const Vec3 d{dx, dy, dz};
  const double dist = std::sqrt(dot(d, d));
  const double inv_dist = 1.0 / dist;
  const Vec3 nrm = d * inv_dist;
  const Vec3 vi{vix, viy, viz}, vj{vjx, vjy, vjz};
  // Pairwise artificial viscosity in compression: c = 2 zeta sqrt(k m_red), only while the pair
  // closes; its work becomes heat shared by the pair. (m_red: the effective stick mass.)
  const double vn = dot(vj - vi, nrm);
  // (every value is computed and then selected: a select of two computed values vectorises, an
  // operation inside a condition does not)
  const double cvisc = 2.0 * L.damping_ratio * std::sqrt(kc * mred);
  const bool closing = vn < 0;  // (with no viscosity cvisc is 0)
  const double fvisc = cvisc * vn, hvisc = fvisc * vn * L.dt;
  f += nrm * (closing ? fvisc : 0.0);
  o_heat = closing ? hvisc : 0.0;
  o_conducted = L.conductivity * A * inv_dist * dT * L.dt;
  // Contact friction (eqs 5.30-5.42) on i; minus it on j. The Coulomb law: mu_f p_c + tau0 on
  // the lens area, at the contact point in the plane of the lens circle (contact_point). The
  // reference law: the pair's mean stress (eq 5.36) on its nominal area (eqs 5.31, 5.37), with the
  // slip of the centres (eqs 5.38-5.40): levers 0, so the slip has no rotational part, the force
  // exerts no torque and the stick compliance K below is 1/m_i + 1/m_j.
  const double tau_pair = kReferenceLaw ? tau0 : ContactFriction::coulomb_stress(L.friction.coulomb_coefficient, peff, tau0);
  const double tau = tau_pair * L.friction_on;
  const double A_friction = kReferenceLaw ? anom : A;
  const double ri = rdi, rj = rdj, d2 = dist * dist;
  // (the contact point as in contact_point_at, kept in scalars: a struct copy does not vectorise)
  const double lev_i = kReferenceLaw ? 0.0 : (d2 + ri * ri - rj * rj) * (0.5 * inv_dist);
  const double lev_j = kReferenceLaw ? 0.0 : (d2 + rj * rj - ri * ri) * (0.5 * inv_dist);
  const Vec3 rci = nrm * lev_i, rcj = nrm * (-lev_j);
  const Vec3 wi{wix, wiy, wiz}, wj{wjx, wjy, wjz};
  const Vec3 vt = contact_slip(nrm, rci, rcj, vi, wi, vj, wj);
  const double vt_norm = norm(vt);
  // The pair's compliance K: the change of the contact-point slip per unit tangential impulse
  // along it, from the translation and rotation of both particles (1 / K is the pair's
  // effective mass for sliding); rot: (r x t) . I_world^-1 (r x t) from each orientation.
  const Vec3 t_dir = vt * (1.0 / vt_norm);
  const Vec3 bi = rotate(Quat{qiw, qix, qiy, qiz}.conj(), cross(rci, t_dir));
  const Vec3 bj = rotate(Quat{qjw, qjx, qjy, qjz}.conj(), cross(rcj, t_dir));
  const double K = (imi + imj) + (iix * bi.x * bi.x + iiy * bi.y * bi.y + iiz * bi.z * bi.z) +
                   (ijx * bj.x * bj.x + ijy * bj.y * bj.y + ijz * bj.z * bj.z);
  // (the effective rule's stick mass is shared by the busier particle's contacts, so their
  // stick impulses cannot overshoot)
  const double m_shared = 1.0 / (K * busy);
  double m_stick = m_shared;
  if constexpr (kMinimumStick) m_stick = mmin;
  const FrictionResult r = ContactFriction::force(tau, A_friction, vt, m_stick, L.dt);
  const bool slides = r.power > 0;
  const Vec3 fr{slides ? r.force.x : 0.0, slides ? r.force.y : 0.0, slides ? r.force.z : 0.0};
  f += fr;
  ti += cross(rci, fr);
  tj -= cross(rcj, fr);
  o_fx = f.x; o_fy = f.y; o_fz = f.z;
  o_oix = ti.x; o_oiy = ti.y; o_oiz = ti.z;
  o_ojx = tj.x; o_ojy = tj.y; o_ojz = tj.z;
  o_kc = kc;
  o_frx = fr.x; o_fry = fr.y; o_frz = fr.z;
  o_nx = nrm.x; o_ny = nrm.y; o_nz = nrm.z;
  o_lev_i = lev_i; o_lev_j = lev_j;
}
// The type constants of a pair's two particles (ForceScratch::ContactType), as pass 2 reads them.
// A block whose pairs all join the same two types (kUniform; most blocks, with one fabric) takes
// them as scalars, not staged per pair: eleven arrays fewer to fill per pair and to read back in
// the vector loop.
struct PairTypes {
  double imi, imj, iix, iiy, iiz, ijx, ijy, ijz, tau0, mred, mmin;
};
template <bool kMinimumStick, bool kUniform, bool kReferenceLaw>
void contact_block(const ContactLaws& laws, ForceScratch::ContactStage& st, std::size_t n, const PairTypes& types) {
  const ContactLaws L = laws;  // (a local copy: loads through the reference do not vectorise)
  const PairTypes U = types;
  const double* __restrict a_gx = st.gx.data();
  const double* __restrict a_gy = st.gy.data();
  const double* __restrict a_gz = st.gz.data();
  const double* __restrict a_tix = st.tix.data();
  const double* __restrict a_tiy = st.tiy.data();
  const double* __restrict a_tiz = st.tiz.data();
  const double* __restrict a_tjx = st.tjx.data();
  const double* __restrict a_tjy = st.tjy.data();
  const double* __restrict a_tjz = st.tjz.data();
  const double* __restrict a_area = st.area.data();
  const double* __restrict a_reff = st.reff.data();
  const double* __restrict a_rdi = st.rdi.data();
  const double* __restrict a_rdj = st.rdj.data();
  const double* __restrict a_peff = st.peff.data();
  const double* __restrict a_bulk = st.bulk.data();
  const double* __restrict a_dx = st.dx.data();
  const double* __restrict a_dy = st.dy.data();
  const double* __restrict a_dz = st.dz.data();
  const double* __restrict a_vix = st.vix.data();
  const double* __restrict a_viy = st.viy.data();
  const double* __restrict a_viz = st.viz.data();
  const double* __restrict a_vjx = st.vjx.data();
  const double* __restrict a_vjy = st.vjy.data();
  const double* __restrict a_vjz = st.vjz.data();
  const double* __restrict a_wix = st.wix.data();
  const double* __restrict a_wiy = st.wiy.data();
  const double* __restrict a_wiz = st.wiz.data();
  const double* __restrict a_wjx = st.wjx.data();
  const double* __restrict a_wjy = st.wjy.data();
  const double* __restrict a_wjz = st.wjz.data();
  const double* __restrict a_qiw = st.qiw.data();
  const double* __restrict a_qix = st.qix.data();
  const double* __restrict a_qiy = st.qiy.data();
  const double* __restrict a_qiz = st.qiz.data();
  const double* __restrict a_qjw = st.qjw.data();
  const double* __restrict a_qjx = st.qjx.data();
  const double* __restrict a_qjy = st.qjy.data();
  const double* __restrict a_qjz = st.qjz.data();
  const double* __restrict a_imi = st.imi.data();
  const double* __restrict a_imj = st.imj.data();
  const double* __restrict a_iix = st.iix.data();
  const double* __restrict a_iiy = st.iiy.data();
  const double* __restrict a_iiz = st.iiz.data();
  const double* __restrict a_ijx = st.ijx.data();
  const double* __restrict a_ijy = st.ijy.data();
  const double* __restrict a_ijz = st.ijz.data();
  const double* __restrict a_tau0 = st.tau0.data();
  const double* __restrict a_busy = st.busy.data();
  const double* __restrict a_mred = st.mred.data();
  const double* __restrict a_mmin = st.mmin.data();
  const double* __restrict a_dT = st.dT.data();
  const double* __restrict a_anom = st.anom.data();
  double* __restrict b_fx = st.fx.data();
  double* __restrict b_fy = st.fy.data();
  double* __restrict b_fz = st.fz.data();
  double* __restrict b_oix = st.oix.data();
  double* __restrict b_oiy = st.oiy.data();
  double* __restrict b_oiz = st.oiz.data();
  double* __restrict b_ojx = st.ojx.data();
  double* __restrict b_ojy = st.ojy.data();
  double* __restrict b_ojz = st.ojz.data();
  double* __restrict b_kc = st.kc.data();
  double* __restrict b_heat = st.heat.data();
  double* __restrict b_conducted = st.conducted.data();
  double* __restrict b_frx = st.frx.data();
  double* __restrict b_fry = st.fry.data();
  double* __restrict b_frz = st.frz.data();
  double* __restrict b_nx = st.nx.data();
  double* __restrict b_ny = st.ny.data();
  double* __restrict b_nz = st.nz.data();
  double* __restrict b_lev_i = st.lev_i.data();
  double* __restrict b_lev_j = st.lev_j.data();
#pragma omp simd simdlen(8)
  for (std::size_t c = 0; c < n; ++c)
    contact_one<kMinimumStick, kReferenceLaw>(L, a_gx[c], a_gy[c], a_gz[c], a_tix[c], a_tiy[c], a_tiz[c], a_tjx[c], a_tjy[c],
        a_tjz[c], a_area[c], a_reff[c], a_rdi[c], a_rdj[c], a_peff[c], a_bulk[c], a_dx[c], a_dy[c], a_dz[c], a_vix[c],
        a_viy[c], a_viz[c], a_vjx[c], a_vjy[c], a_vjz[c], a_wix[c], a_wiy[c], a_wiz[c], a_wjx[c], a_wjy[c], a_wjz[c],
        a_qiw[c], a_qix[c], a_qiy[c], a_qiz[c], a_qjw[c], a_qjx[c], a_qjy[c], a_qjz[c],
        kUniform ? U.imi : a_imi[c], kUniform ? U.imj : a_imj[c],
        kUniform ? U.iix : a_iix[c], kUniform ? U.iiy : a_iiy[c], kUniform ? U.iiz : a_iiz[c],
        kUniform ? U.ijx : a_ijx[c], kUniform ? U.ijy : a_ijy[c], kUniform ? U.ijz : a_ijz[c],
        kUniform ? U.tau0 : a_tau0[c], a_busy[c], kUniform ? U.mred : a_mred[c], kUniform ? U.mmin : a_mmin[c], a_dT[c],
        a_anom[c], b_fx[c], b_fy[c], b_fz[c], b_oix[c], b_oiy[c], b_oiz[c], b_ojx[c], b_ojy[c], b_ojz[c], b_kc[c], b_heat[c],
        b_conducted[c], b_frx[c], b_fry[c], b_frz[c], b_nx[c], b_ny[c], b_nz[c], b_lev_i[c], b_lev_j[c]);
}
}  // namespace

void compute_contact_forces(ParticleState& p, const NeighborList& nl, const ContactLaw& law,
                            const std::vector<Material>& materials, double dt, ForceScratch& s) {
  const double w = law.overlap_share;
  // (s.eos_stiffness, each particle's bulk stiffness, comes from compute_overlaps.)
  bool any_stress = false;
  for (const Material& m : materials) any_stress = any_stress || m.friction_stress > 0;
  const bool reference_law = law.friction.law == FrictionLaw::reference;
  const bool coulomb = !reference_law && law.friction.coulomb_coefficient > 0;
  const ContactLaws L{w, law.damping_ratio, law.conductivity, dt, dt > 0 && (coulomb || any_stress) ? 1.0 : 0.0,
                      law.friction};
  const bool minimum_stick = law.friction.stick == StickMass::minimum;
  const int nthreads = omp_get_max_threads();
  if (static_cast<int>(s.contact_stages.size()) < nthreads) s.contact_stages.resize(nthreads);
  using Stage = ForceScratch::ContactStage;
  constexpr std::size_t kLanes = 8;
  // Each pair once, in blocks of each arena, the arenas dealt out as compute_overlaps dealt them
  // (deal_shares): its force on i (minus it on j), the torques on both, its stiffness and heats.
  const int narenas = static_cast<int>(s.arena_used.size());
  s.reset_share_counters(narenas);  // (both sets: this loop deals set 0, the gather set 1)
#pragma omp parallel
  {
    Stage& st = s.contact_stages[omp_get_thread_num()];
    constexpr std::size_t kStageAhead = 8;  // software prefetch distance, in records
    const std::array<const double*, 16> j_arrays{
        p.pressure.data(), s.eos_stiffness.data(), p.x.data(), p.y.data(), p.z.data(), p.vx.data(),
        p.vy.data(), p.vz.data(), s.wx.data(), s.wy.data(), s.wz.data(), p.qw.data(), p.qx.data(), p.qy.data(),
        p.qz.data(), p.temperature.data()};
    if (st.gx.size() < Stage::kBlock + kLanes) st.resize(Stage::kBlock + kLanes);  // once
    const ForceScratch::ContactType* types = s.contact_types.data();
    deal_shares(s, narenas, 0, [&](const int a) {
      ForceScratch::PairRecord* recs = s.arenas[a].data();
      const std::uint32_t used = s.arena_used[a];
      for (std::uint32_t r0 = 0; r0 < used; r0 += Stage::kBlock) {
        const std::size_t n = std::min<std::size_t>(Stage::kBlock, used - r0);
        ForceScratch::PairRecord* rec = recs + r0;
        // 1. Stage the block's inputs.
        const std::uint32_t type_i0 = s.contact_type[rec[0].i], type_j0 = s.contact_type[rec[0].j];
        bool same_types = true;
        for (std::size_t c = 0; c < n; ++c) {
          // The records run in the order of their lower particle i, and the hardware follows
          // it; the upper particle j is anywhere within the list's reach, so its entries are
          // fetched kStageAhead records ahead, far enough for the line to arrive before it is
          // read and near enough to stay in cache.
          if (c + kStageAhead < n) {
            const std::int32_t ja = rec[c + kStageAhead].j;
            for (const double* a : j_arrays) __builtin_prefetch(a + ja);
            __builtin_prefetch(&s.contact_type[ja]);
            __builtin_prefetch(&s.contacts[ja]);
          }
          const ForceScratch::PairRecord& ps = rec[c];
          const std::int32_t i = ps.i, j = ps.j;
          st.gx[c] = ps.gx; st.gy[c] = ps.gy; st.gz[c] = ps.gz;
          st.tix[c] = ps.ttix; st.tiy[c] = ps.ttiy; st.tiz[c] = ps.ttiz;
          st.tjx[c] = ps.ttjx; st.tjy[c] = ps.ttjy; st.tjz[c] = ps.ttjz;
          st.area[c] = ps.area; st.reff[c] = ps.reff; st.rdi[c] = ps.rdi; st.rdj[c] = ps.rdj;
          st.peff[c] = w * (p.pressure[i] + p.pressure[j]);
          st.bulk[c] = w * w * (s.eos_stiffness[i] + s.eos_stiffness[j]);
          st.dx[c] = p.x[j] - p.x[i]; st.dy[c] = p.y[j] - p.y[i]; st.dz[c] = p.z[j] - p.z[i];
          st.vix[c] = p.vx[i]; st.viy[c] = p.vy[i]; st.viz[c] = p.vz[i];
          st.vjx[c] = p.vx[j]; st.vjy[c] = p.vy[j]; st.vjz[c] = p.vz[j];
          st.wix[c] = s.wx[i]; st.wiy[c] = s.wy[i]; st.wiz[c] = s.wz[i];
          st.wjx[c] = s.wx[j]; st.wjy[c] = s.wy[j]; st.wjz[c] = s.wz[j];
          st.qiw[c] = p.qw[i]; st.qix[c] = p.qx[i]; st.qiy[c] = p.qy[i]; st.qiz[c] = p.qz[i];
          st.qjw[c] = p.qw[j]; st.qjx[c] = p.qx[j]; st.qjy[c] = p.qy[j]; st.qjz[c] = p.qz[j];
          same_types &= (s.contact_type[i] == type_i0) & (s.contact_type[j] == type_j0);
          st.busy[c] = static_cast<double>(std::max(1, std::max(s.contacts[i], s.contacts[j])));
          st.dT[c] = p.temperature[j] - p.temperature[i];
          if (reference_law)  // eqs 5.31, 5.37: the mean of the two particles' nominal areas
            st.anom[c] = ContactFriction::pair_mean(
                ContactFriction::nominal_area(types[s.contact_type[i]].radius(), s.contacts[i]),
                ContactFriction::nominal_area(types[s.contact_type[j]].radius(), s.contacts[j]));
        }
        // the constants of both particles from their types (a particle that does not turn on
        // its own, fixed or in a rigid body, adds no compliance: its inverse moments are 0 there);
        // staged per pair only where the block joins more than one pair of types
        auto pair_types = [&](std::uint32_t a, std::uint32_t b) {
          const ForceScratch::ContactType& ti = types[a];
          const ForceScratch::ContactType& tj = types[b];
          // the stick masses of the law: the pair's reduced mass (the viscosity's), and the
          // smaller mass for the minimum rule (only that rule reads it)
          return PairTypes{ti.inv_inertial_mass, tj.inv_inertial_mass, ti.iix, ti.iiy, ti.iiz, tj.iix, tj.iiy, tj.iiz,
                           0.5 * (ti.tau0 + tj.tau0),  // eq 5.36
                           ContactFriction::stick_mass(StickMass::effective, ti.inertial_mass, tj.inertial_mass),
                           minimum_stick ? ContactFriction::stick_mass(StickMass::minimum, ti.inertial_mass, tj.inertial_mass) : 0.0};
        };
        const PairTypes uniform = pair_types(type_i0, type_j0);
        if (!same_types) {
          for (std::size_t c = 0; c < n; ++c) {
            const PairTypes t = pair_types(s.contact_type[rec[c].i], s.contact_type[rec[c].j]);
            st.imi[c] = t.imi; st.imj[c] = t.imj;
            st.iix[c] = t.iix; st.iiy[c] = t.iiy; st.iiz[c] = t.iiz;
            st.ijx[c] = t.ijx; st.ijy[c] = t.ijy; st.ijz[c] = t.ijz;
            st.tau0[c] = t.tau0;
            st.mred[c] = t.mred;
            st.mmin[c] = t.mmin;
          }
        }
        // 2. Every pair of the block in one vectorised loop, padded to whole vectors with copies
        //    of the first pair, so every pair takes the same (vector) path and rounds the same
        //    wherever it falls in its block.
        const std::size_t padded = (n + kLanes - 1) / kLanes * kLanes;
        for (std::size_t c = n; c < padded; ++c) st.copy(0, c);
        auto block = [&]<bool kMinimum, bool kUniform>() {
          if (reference_law) contact_block<kMinimum, kUniform, true>(L, st, padded, uniform);
          else contact_block<kMinimum, kUniform, false>(L, st, padded, uniform);
        };
        if (same_types) {
          if (minimum_stick) block.template operator()<true, true>();
          else block.template operator()<false, true>();
        } else {
          if (minimum_stick) block.template operator()<true, false>();
          else block.template operator()<false, false>();
        }
        // 3. The results into the records.
        for (std::size_t c = 0; c < n; ++c) {
          ForceScratch::PairRecord& ps = rec[c];
          ps.fx = static_cast<float>(st.fx[c]); ps.fy = static_cast<float>(st.fy[c]); ps.fz = static_cast<float>(st.fz[c]);
          ps.tix = static_cast<float>(st.oix[c]); ps.tiy = static_cast<float>(st.oiy[c]);
          ps.tiz = static_cast<float>(st.oiz[c]);
          ps.tjx = static_cast<float>(st.ojx[c]); ps.tjy = static_cast<float>(st.ojy[c]);
          ps.tjz = static_cast<float>(st.ojz[c]);
          ps.kc = static_cast<float>(st.kc[c]);
          ps.heat = static_cast<float>(st.heat[c]);
          ps.conducted = static_cast<float>(st.conducted[c]);
          ps.friction_heat = 0;
          ps.frx = static_cast<float>(st.frx[c]);  // for the heat (compute_friction_heat)
          ps.fry = static_cast<float>(st.fry[c]);
          ps.frz = static_cast<float>(st.frz[c]);
          ps.nx = static_cast<float>(st.nx[c]); ps.ny = static_cast<float>(st.ny[c]); ps.nz = static_cast<float>(st.nz[c]);
          ps.lev_i = static_cast<float>(st.lev_i[c]);
          ps.lev_j = static_cast<float>(st.lev_j[c]);
        }
      }
    });
  }
  // Each free particle gathers its pairs: the heat all to it when its partner is fixed, half
  // otherwise; conduction only between free particles.
#pragma omp parallel
  deal_shares(s, narenas, 1, [&](const int sh) {
    const auto [g0, g1] = nl.share(sh, narenas);
    for (std::size_t i = g0; i < g1; ++i) {
      s.heat_viscous[i] = s.heat_conduction[i] = 0;
      if (p.fixed[i] || s.pair_count[i] == 0) continue;  // (most of the fabric: no contact to add)
      const std::int32_t self = static_cast<std::int32_t>(i);
      Vec3 f{}, t{};
      double stiff = 0, heat = 0, conducted = 0;
      for (int m = 0; m < s.pair_count[i]; ++m) {
        const ForceScratch::PairRecord& rec = s.pair(nl, i, m);
        // Which end of the pair i is, as arithmetic rather than a branch (as in partner()).
        const double lower = rec.i == self ? 1.0 : 0.0;  // i is the record's i
        const std::int32_t j = rec.partner(self);
        const double sign = 2.0 * lower - 1.0;
        f += Vec3{rec.fx, rec.fy, rec.fz} * sign;
        t += Vec3{rec.tix, rec.tiy, rec.tiz} * lower + Vec3{rec.tjx, rec.tjy, rec.tjz} * (1.0 - lower);
        stiff += rec.kc;
        heat += (p.fixed[j] ? 1.0 : 0.5) * rec.heat;
        if (!p.fixed[j]) conducted += sign * rec.conducted;
      }
      p.fx[i] += f.x; p.fy[i] += f.y; p.fz[i] += f.z;
      p.tx[i] += t.x; p.ty[i] += t.y; p.tz[i] += t.z;
      p.stiffness[i] += stiff;
      s.heat_viscous[i] = heat;
      s.heat_conduction[i] = conducted;
    }
  });
}

void compute_friction_heat(const SlipVelocities& v, double dt, ForceScratch& s) {
  // Each sliding pair once: its friction force times the slip it works against, the mean over
  // the coming step (the same from either particle: both flip sign), at the contact point where
  // pass 2 applied it (the positions have not moved since).
  for_each_pair(s, [&](ForceScratch::PairRecord& rec) {
    const Vec3 f{rec.frx, rec.fry, rec.frz};
    if (f.x == 0 && f.y == 0 && f.z == 0) return;
    const std::int32_t i = rec.i, j = rec.j;
    const ContactPoint cp = stored_contact_point(rec);
    const Vec3 gbar = contact_slip(cp, Vec3{v.vx[i], v.vy[i], v.vz[i]}, Vec3{v.wx[i], v.wy[i], v.wz[i]},
                                   Vec3{v.vx[j], v.vy[j], v.vz[j]}, Vec3{v.wx[j], v.wy[j], v.wz[j]});
    rec.friction_heat = static_cast<float>(ContactFriction::dissipation(f, gbar, dt));  // eq 5.44
  });
}

void compute_bar_forces(ParticleState& p, const BondTable& bonds, const RotationalPenalty& penalty, ForceScratch& s) {
  const std::size_t nb = bonds.bars();
  if (s.bars.size() != nb) s.resize_bars(nb);
  // Pass A, once per bar: tension (eq 4.36), rotational penalty (eq 4.37), stored energies, and
  // the heat released by this step's damage increase (eq 4.40, eqs 4.48-4.49 with zeta = 1/2).
  // The bars run in the order of their first particle i; the second, j, is anywhere in the
  // particle order (a Morton curve, sort_particles_spatially, not the yarns), so j's entries are
  // fetched kBarAhead bars ahead: the hardware prefetcher follows i but cannot guess j.
  constexpr std::size_t kBarAhead = 32;
  const std::array<const double*, 9> j_arrays{p.x.data(),  p.y.data(),  p.z.data(),      p.qw.data(),
                                              p.qx.data(), p.qy.data(), p.qz.data(),     p.damage.data(),
                                              s.damage_increment.data()};
  // (one range of bars per thread, cut by the threads' speeds: ThreadSplit)
#pragma omp parallel
  {
    const SplitPart part(s.bar_split, nb);
    for (std::size_t b = part.first; b < part.last; ++b) {
      if (b + kBarAhead < nb) {
        const std::int32_t ja = bonds.bj[b + kBarAhead];
        for (const double* a : j_arrays) __builtin_prefetch(a + ja);
      }
      const std::int32_t i = bonds.bi[b], j = bonds.bj[b];
      const Vec3 d{p.x[j] - p.x[i], p.y[j] - p.y[i], p.z[j] - p.z[i]};
      const double l = norm(d);
      const double l0 = bonds.l0[b], V0 = bonds.V0[b], E = bonds.E[b], mu = bonds.mu[b];
      const double dmg = BondTable::damage_of(p.damage, i, j);  // eq 4.31
      const double eps = TensionBar::strain(l, l0);          // eq 4.30
      const double T = TensionBar::tension(V0, E, dmg, l, l0);
      const Vec3 f = d * (l > 0 ? T / l : 0.0);              // on i; -f on j (T >= 0)
      const Quat ei = p.orientation(i);
      const Quat ej = p.orientation(j);
      const Vec3 t = penalty.torque_on_i(V0, mu, dmg, ei, ej);  // on i; -t on j
      ForceScratch::BarRecord& out = s.bars[b];
      out.fx = f.x; out.fy = f.y; out.fz = f.z;
      out.tx = t.x; out.ty = t.y; out.tz = t.z;
      // eq 4.42's term: the bar's strain in tension (eq 4.32's bracket; section 4.5: "averaged
      // strain in tension"), and only for a bar along the chain: a pair bar carries almost no
      // strain, and with it in the average a particle with two chain bars and one pair bar would
      // see 2/3 of its yarn's strain (the yarn would break at 1.5 eps_f)
      out.strain = bonds.along_chain[b] ? std::max(eps, 0.0) : 0.0;
      const double dd = 0.5 * (s.damage_increment[i] + s.damage_increment[j]);
      double heat = 0.0;
      if (dd > 0) {
        const double rot0 = penalty.energy(V0, mu, 0.0, ei, ej);  // undamaged rotational energy
        heat = 0.5 * (TensionBar::energy_release_per_damage(V0, E, l, l0) + rot0) * dd;
      }
      out.heat = heat;
    }
  }
  s.bar_split.rebalance();
  // Pass B, per particle: gather its bars (each particle writes only itself), one record (one
  // line) per bar. The particles past the last one with a bar (a rigid body's) get what their
  // gather would give, in plain fills.
  const std::size_t n = std::min(p.size(), bonds.bonded_end);
#pragma omp parallel
  {
    for (std::vector<double>* a : {&p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz, &p.avg_strain, &s.heat_damage}) {
#pragma omp for schedule(static) nowait
      for (std::size_t i = n; i < p.size(); ++i) (*a)[i] = 0.0;
    }
#pragma omp for schedule(static) nowait
    for (std::size_t i = n; i < p.size(); ++i) p.stiffness[i] = s.bar_k[i];
    // (one range of particles per thread, cut by the threads' speeds: ThreadSplit)
    const SplitPart part(s.bar_gather_split, n);
    const ForceScratch::BarRecord* __restrict bars = s.bars.data();
    const std::int32_t* __restrict chain_bars = bonds.chain_bars.data();
    // The record of a bar whose first particle is elsewhere is fetched kGatherAhead half-bars
    // ahead: the records lie in the order of the bars' first particles, so the record of a bar
    // that i ends lies anywhere in that order, where the hardware prefetcher cannot follow.
    constexpr std::int32_t kGatherAhead = 16;
    const std::int32_t halves = n > 0 ? bonds.offset[n] : 0;
    for (std::size_t i = part.first; i < part.last; ++i) {
      const std::int32_t b0 = bonds.offset[i], b1 = bonds.offset[i + 1];
      Vec3 f{}, t{};
      double eps_sum = 0, heat = 0;
      for (std::int32_t h = b0; h < b1; ++h) {
        if (h + kGatherAhead < halves) __builtin_prefetch(bars + BondTable::bar_of(bonds.half_bar[h + kGatherAhead]));
        // (which end i is, from the half-bar itself: reading bi[b] would be one more line per
        // bar whose first particle is elsewhere)
        const std::int32_t half = bonds.half_bar[h];
        const ForceScratch::BarRecord& bar = bars[BondTable::bar_of(half)];
        const double sign = BondTable::first_end(half) ? 1.0 : -1.0;
        f += Vec3{bar.fx, bar.fy, bar.fz} * sign;
        t += Vec3{bar.tx, bar.ty, bar.tz} * sign;
        eps_sum += bar.strain;
        heat += bar.heat;
      }
      if (p.fixed[i]) f = t = Vec3{};
      p.fx[i] = f.x; p.fy[i] = f.y; p.fz[i] = f.z;
      p.tx[i] = t.x; p.ty[i] = t.y; p.tz[i] = t.z;
      p.stiffness[i] = s.bar_k[i];
      const std::int32_t nn = chain_bars[i];  // n_n of eq 4.42: the particle's chain bars
      p.avg_strain[i] = nn > 0 ? eps_sum / nn : 0.0;  // eq 4.42
      s.heat_damage[i] = heat;
    }
  }
  s.bar_gather_split.rebalance();
}

void init_bar_stiffness(ParticleState& p, const BondTable& bonds, const RotationalPenalty& penalty,
                        ForceScratch& s) {
  const std::size_t n = p.size();
  s.bar_k.assign(n, 0.0);
  p.rot_stiffness.assign(n, 0.0);
  for (std::size_t b = 0; b < bonds.bars(); ++b) {
    const double k = TensionBar::stiffness(bonds.V0[b], bonds.E[b], bonds.l0[b]);
    const double kr = penalty.stiffness(bonds.V0[b], bonds.mu[b]);
    for (const std::int32_t i : {bonds.bi[b], bonds.bj[b]}) {
      s.bar_k[i] += k;
      p.rot_stiffness[i] += kr;
    }
  }
}

BarEnergies bar_energies(const ParticleState& p, const BondTable& bonds, const RotationalPenalty& penalty) {
  const std::size_t nb = bonds.bars();
  double eb = 0, er = 0;
#pragma omp parallel for schedule(static) reduction(+ : eb, er)
  for (std::size_t b = 0; b < nb; ++b) {
    const std::int32_t i = bonds.bi[b], j = bonds.bj[b];
    const double l = norm(Vec3{p.x[j] - p.x[i], p.y[j] - p.y[i], p.z[j] - p.z[i]});
    const double dmg = BondTable::damage_of(p.damage, i, j);  // eq 4.31
    eb += TensionBar::energy(bonds.V0[b], bonds.E[b], dmg, l, bonds.l0[b]);
    er += penalty.energy(bonds.V0[b], bonds.mu[b], dmg, p.orientation(i), p.orientation(j));
  }
  return {eb, er};
}

}  // namespace weft
