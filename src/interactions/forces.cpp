#include "interactions/forces.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

#include <omp.h>

#include "core/units.hpp"
#include "interactions/ellipsoid_overlap.hpp"
#include "materials/tension_bar.hpp"

namespace weft {

namespace {
// Every per-particle and per-bar double array of the scratch, in one place for sizing and for the
// memory count (S is ForceScratch or const ForceScratch).
template <class S>
auto bar_arrays(S& s) {
  return std::array{&s.bar_fx, &s.bar_fy, &s.bar_fz, &s.bar_tx, &s.bar_ty, &s.bar_tz, &s.bar_strain, &s.bar_heat};
}
template <class S>
auto particle_arrays(S& s) {
  return std::array{&s.inv_a2, &s.inv_b2, &s.inv_c2, &s.reach, &s.inertial_mass,
                    &s.damage_increment, &s.heat_damage, &s.heat_viscous, &s.heat_conduction,
                    &s.wx, &s.wy, &s.wz, &s.inv_rot, &s.eos_stiffness, &s.bar_k};
}
}  // namespace

void ForceScratch::resize_particles(std::size_t n) {
  for (auto* v : particle_arrays(*this)) v->assign(n, 0.0);
  contacts.assign(n, 0);
  pair_count.assign(n, 0);
  eos_current.assign(n, 0);
}
std::size_t ForceScratch::bytes() const {
  std::size_t b = 0;
  for (const auto* v : particle_arrays(*this)) b += v->capacity() * sizeof(double);
  for (const auto* v : bar_arrays(*this)) b += v->capacity() * sizeof(double);
  for (const auto& a : arenas) b += a.capacity() * sizeof(PairRecord);
  for (const auto& st : stages) b += st.bytes();
  return b + eos_current.capacity() + (contacts.capacity() + pair_count.capacity()) * sizeof(std::int32_t) +
         (slot_record.capacity() + arena_used.capacity()) * sizeof(std::uint32_t);
}

void ForceScratch::resize_bars(std::size_t n) {
  for (auto* v : bar_arrays(*this)) v->assign(n, 0.0);
}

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
// Inverse squared semi-axes (1/a^2, 1/b^2, 1/c^2) of particle i, for its directional radius.
inline Vec3 inverse_square_axes(const ForceScratch& s, std::size_t i) { return {s.inv_a2[i], s.inv_b2[i], s.inv_c2[i]}; }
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
// From the separation d = c_j - c_i and its length (already at hand in the contact pass).
inline ContactPoint contact_point(const Vec3& d, double dist, const ForceScratch::PairRecord& rec) {
  const double ri = rec.rdi, rj = rec.rdj, d2 = dist * dist;
  return contact_point_at(d / dist, (d2 + ri * ri - rj * rj) / (2.0 * dist), (d2 + rj * rj - ri * ri) / (2.0 * dist));
}
// The contact point pass 2 stored with the friction force (single precision).
inline ContactPoint stored_contact_point(const ForceScratch::PairRecord& rec) {
  return contact_point_at(Vec3{rec.nx, rec.ny, rec.nz}, rec.lev_i, rec.lev_j);
}
// Slip of i relative to j at the contact point, for the given velocities (eqs 5.38-5.40 with the
// rotational velocities at the contact point).
inline Vec3 contact_slip(const ContactPoint& c, const Vec3& vi, const Vec3& wi, const Vec3& vj, const Vec3& wj) {
  const Vec3 vrel = (vi + cross(wi, c.rci)) - (vj + cross(wj, c.rcj));
  return vrel - c.n * dot(vrel, c.n);
}
}  // namespace

namespace {
// Bulk stiffness -dP/dV = dP/dmu V_ref / V^2 of particle i at specific internal energy u.
inline double bulk_stiffness(const ParticleState& p, std::size_t i, const EquationOfState& eos, double mu, double u) {
  return eos.stiffness(mu, u) * p.vol_ref[i] / (p.vol[i] * p.vol[i]);
}
}  // namespace

void compression_update(ParticleState& p, std::size_t i, const EquationOfState& eos, ForceScratch& s) {
  const double V = p.vol[i];
  const double inv_V = 1.0 / V;
  const double dV = V - p.vol_prev[i];
  const double mu = p.vol_ref[i] * inv_V - 1.0;
  const double inv_m = 1.0 / p.mass[i];
  const double P0 = p.pressure[i];
  const double U0 = p.internal_energy[i];
  // The law at this mu: evaluated once where it is affine in the energy.
  const bool affine = eos.affine_in_energy();
  const AffineInEnergy c = affine ? eos.affine(mu) : AffineInEnergy{};
  auto pressure = [&](double u) { return affine ? std::max(0.0, c.a + c.b * u) : eos.clipped_pressure(mu, u); };
  const double Pstar = pressure((U0 - P0 * dV) * inv_m);
  const double U = U0 - 0.5 * (P0 + Pstar) * dV;
  const double u = U * inv_m;
  p.internal_energy[i] = U;
  p.pressure[i] = pressure(u);
  p.vol_prev[i] = V;
  const double dP_dmu = affine ? c.da + c.db * u : eos.stiffness(mu, u);
  s.eos_stiffness[i] = dP_dmu * p.vol_ref[i] * inv_V * inv_V;  // -dP/dV = dP/dmu V_ref / V^2
  s.eos_current[i] = 1;
}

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
  if (static_cast<int>(s.arenas.size()) < nthreads) s.arenas.resize(nthreads);
  if (static_cast<int>(s.stages.size()) < nthreads) s.stages.resize(nthreads);
  if (nthreads > (1 << (32 - ForceScratch::kArenaBits)) - 1)
    throw std::runtime_error("contact records: more threads than the record index can name");
  s.arena_used.assign(s.arenas.size(), 0);  // (no allocation once sized)
  // The gather reads a record for every slot, a real one or this empty one (no branch).
  static const ForceScratch::PairRecord no_pair{};
  bool full = false;
#pragma omp parallel reduction(|| : full)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    std::vector<ForceScratch::PairRecord>& arena = s.arenas[t];
    ForceScratch::OverlapStage& st = s.stages[t];
    std::uint32_t used = 0;
    const std::uint32_t tag = static_cast<std::uint32_t>(t) << ForceScratch::kArenaBits;
    // Each pair once, from its lower particle's row; both of its slots name the record. Each
    // thread takes a contiguous share of the rows, balanced by their listed entries
    // (NeighborList::share), the same share in every pass: its records sit in its arena in
    // particle order, and the later passes find them, and its particles, in its cache.
    const auto [i0, i1] = nl.share(t, nt);
    // No record yet for any slot of the share's rows; a touching pair then names its record in
    // both of its slots (the mirror may be in another thread's rows, hence the barrier).
    std::fill(s.slot_record.begin() + static_cast<std::ptrdiff_t>(nl.slot(i0, 0)),
              s.slot_record.begin() + static_cast<std::ptrdiff_t>(nl.slot(i1, 0)), ForceScratch::kNoRecord);
    // Each particle's volume from all of its pairs (both halves of its row), and its row packed
    // to the records it touches, for the gathers of the later passes.
    auto gather = [&](std::size_t i) {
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
      // (with no change of volume since an update at this energy, the update would give the
      // same: dU = 0, and the same pressure and stiffness; most of the fabric touches nothing)
      if (materials && (p.vol[i] != p.vol_prev[i] || !s.eos_current[i]))
        compression_update(p, i, (*materials)[p.material[i]].eos, s);
    };
    // A particle whose pairs all have their lower particle in this share has all its records
    // once its own row is done: it is gathered right after its block of rows, while the block's
    // records are in cache. The few whose lowest partner is in an earlier share wait for the
    // barrier (rows are sorted, so row(i)[0] is the lowest partner).
    auto ready = [&](std::size_t i) { return nl.count(i) == 0 || static_cast<std::size_t>(nl.row(i)[0]) >= i0; };
    constexpr std::size_t kBlock = 256;
    constexpr std::size_t kOverlapLanes = 8;
    const std::int32_t* up_i = nl.upper_i();
    const std::int32_t* up_j = nl.upper_j();
    const std::uint32_t* up_slot = nl.upper_slot();
#pragma omp barrier
    for (std::size_t b0 = i0; b0 < i1; b0 += kBlock) {
      const std::size_t b1 = std::min(i1, b0 + kBlock);
      const std::size_t u0 = nl.upper_begin(b0), u1 = nl.upper_begin(b1);
      if (st.size() < u1 - u0 + kOverlapLanes) st.resize(u1 - u0 + (u1 - u0) / 2 + 256);
      // 1. The block's pairs within reach (the sum of the two largest semi-axes), without a
      //    branch: each is written, and counted only if it passes.
      std::uint32_t* cand = st.pair.data();
      std::size_t nc = 0;
      for (std::size_t u = u0; u < u1; ++u) {
        const std::int32_t i = up_i[u], j = up_j[u];
        const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], dz = p.z[j] - p.z[i];
        const double dist2 = dx * dx + dy * dy + dz * dz;
        const double reach = s.reach[i] + s.reach[j];
        cand[nc] = static_cast<std::uint32_t>(u);
        nc += (dist2 < reach * reach) & (dist2 > 0) ? 1 : 0;
      }
      // 2. Their inputs, staged.
      for (std::size_t c = 0; c < nc; ++c) {
        const std::int32_t i = up_i[cand[c]], j = up_j[cand[c]];
        st.dx[c] = p.x[j] - p.x[i]; st.dy[c] = p.y[j] - p.y[i]; st.dz[c] = p.z[j] - p.z[i];
        st.qiw[c] = p.qw[i]; st.qix[c] = p.qx[i]; st.qiy[c] = p.qy[i]; st.qiz[c] = p.qz[i];
        st.qjw[c] = p.qw[j]; st.qjx[c] = p.qx[j]; st.qjy[c] = p.qy[j]; st.qjz[c] = p.qz[j];
        st.ia[c] = s.inv_a2[i]; st.ib[c] = s.inv_b2[i]; st.ic[c] = s.inv_c2[i];
        st.ja[c] = s.inv_a2[j]; st.jb[c] = s.inv_b2[j]; st.jc[c] = s.inv_c2[j];
      }
      // 3. Their overlaps, one vectorised loop: the directional radii along the line of centres,
      //    their gradients, the lens and its gradients (ellipsoid_overlap.hpp). Padded to whole
      //    vectors with copies of the first pair, so every pair takes the vector path: a pair's
      //    rounding must not depend on where it falls in the block (a resumed run, whose list
      //    holds other non-touching pairs, would round differently).
      const std::size_t padded = (nc + kOverlapLanes - 1) / kOverlapLanes * kOverlapLanes;
      for (std::size_t c = nc; c < padded; ++c) st.copy(0, c);
      overlap_block(st, padded);
      // 4. A record for each pair that overlaps, named in both of its slots.
      for (std::size_t c = 0; c < nc; ++c) {
        if (!(st.ov[c] > 0)) continue;
        if (used >= (1u << ForceScratch::kArenaBits)) { full = true; continue; }
        // grows rarely (kept between steps)
        if (used == arena.size()) arena.resize(std::min<std::size_t>(arena.size() + arena.size() / 4 + 4096, 1u << ForceScratch::kArenaBits));
        const std::uint32_t u = cand[c];
        const std::size_t slot = up_slot[u];
        s.slot_record[slot] = s.slot_record[nl.mirror(slot)] = tag | used;
        ForceScratch::PairRecord& ps = arena[used++];
        ps.i = up_i[u];
        ps.j = up_j[u];
        ps.ov = st.ov[c];
        ps.area = st.area[c];
        ps.reff = st.reff[c];
        ps.gx = st.gx[c]; ps.gy = st.gy[c]; ps.gz = st.gz[c];
        ps.ttix = st.tix[c]; ps.ttiy = st.tiy[c]; ps.ttiz = st.tiz[c];
        ps.ttjx = st.tjx[c]; ps.ttjy = st.tjy[c]; ps.ttjz = st.tjz[c];
        ps.rdi = static_cast<float>(st.rdi[c]);
        ps.rdj = static_cast<float>(st.rdj[c]);
        ps.frx = ps.fry = ps.frz = 0;
      }
      for (std::size_t i = b0; i < b1; ++i)
        if (ready(i)) gather(i);
    }
    s.arena_used[t] = used;
#pragma omp barrier
    for (std::size_t i = i0; i < i1; ++i)
      if (!ready(i)) gather(i);
  }
  if (full) throw std::runtime_error("contact records: more touching pairs per thread than the record index can name");
}

namespace {
// Runs body(record) over every record in use, each arena by the thread that filled it (when
// the thread count is that of compute_overlaps), so a thread works on the records, and the
// particles, that it has in its cache. (Dealing the records out in chunks of 64 instead, for
// balance, was measured slower: contact pass 14.6 -> 17.7 ns on `weft bench --size-cm 7`.)
template <class Body>
inline void for_each_pair(ForceScratch& s, Body&& body) {
  const int narenas = static_cast<int>(s.arena_used.size());
#pragma omp parallel
  {
    const int th = omp_get_thread_num(), nt = omp_get_num_threads();
    for (int a = th; a < narenas; a += nt) {
      ForceScratch::PairRecord* rec = s.arenas[a].data();
      const std::uint32_t used = s.arena_used[a];
      for (std::uint32_t r = 0; r < used; ++r) body(rec[r]);
    }
  }
}
}  // namespace

void compute_contact_forces(ParticleState& p, const NeighborList& nl, const ContactLaw& law,
                            const std::vector<Material>& materials, double dt, ForceScratch& s) {
  const double w = law.overlap_share;
  // (s.eos_stiffness, each particle's bulk stiffness, comes from compute_overlaps.)
  const ContactFriction& fr = law.friction;
  bool any_yield = false;
  for (const Material& m : materials) any_yield = any_yield || m.bingham_yield_stress > 0;
  const bool friction_on = dt > 0 && (fr.coulomb_coefficient > 0 || any_yield);
  // Rotational compliance of particle k at lever r for a unit tangential impulse along t:
  // (r x t) . I_world^-1 (r x t) = sum_m (R^T (r x t))_m^2 / I_m, from k's orientation (0 for
  // fixed particles and rigid-body particles).
  auto rot_compliance = [&](std::size_t k, const Vec3& r, const Vec3& t_dir) {
    if (s.inv_rot[k] == 0) return 0.0;
    const Vec3 b = rotate(p.orientation(k).conj(), cross(r, t_dir));
    return p.inv_ix[k] * b.x * b.x + p.inv_iy[k] * b.y * b.y + p.inv_iz[k] * b.z * b.z;
  };
  auto inverse_mass = [&](std::size_t k) { return s.inertial_mass[k] > 0 ? 1.0 / s.inertial_mass[k] : 0.0; };
  // Each pair once: its force on i (minus it on j), the torques on both, its stiffness and heats.
  for_each_pair(s, [&](ForceScratch::PairRecord& ps) {
    const std::int32_t i = ps.i, j = ps.j;
    ps.frx = ps.fry = ps.frz = 0;
    ps.friction_heat = 0;
    const double peff = w * (p.pressure[i] + p.pressure[j]);
    Vec3 f = Vec3{ps.gx, ps.gy, ps.gz} * peff;
    Vec3 ti = Vec3{ps.ttix, ps.ttiy, ps.ttiz} * (-peff);
    Vec3 tj = Vec3{ps.ttjx, ps.ttjy, ps.ttjz} * (-peff);
    // Contact stiffness dF/d(dist): the pressure rise of both particles on the contact area,
    // plus the growth of the contact area under the current pressure.
    const double A = ps.area;
    const double kc = w * w * (s.eos_stiffness[i] + s.eos_stiffness[j]) * A * A + peff * 2.0 * units::pi * ps.reff;
    const Vec3 vi{p.vx[i], p.vy[i], p.vz[i]}, vj{p.vx[j], p.vy[j], p.vz[j]};
    const Vec3 d{p.x[j] - p.x[i], p.y[j] - p.y[i], p.z[j] - p.z[i]};  // separation and distance, once per pair
    const double dist = std::sqrt(dot(d, d));
    double heat = 0, conducted = 0;
    // Pairwise artificial viscosity in compression: c = 2 zeta sqrt(k m_red), only while the
    // pair closes; its work becomes heat shared by the pair.
    if (law.damping_ratio > 0) {
      const Vec3 nrm = d / dist;
      const double vn = dot(vj - vi, nrm);
      if (vn < 0) {
        const double mred = ContactFriction::stick_mass(StickMass::effective, s.inertial_mass[i], s.inertial_mass[j]);
        const double c = 2.0 * law.damping_ratio * std::sqrt(kc * mred);
        f += nrm * (c * vn);
        heat = c * vn * vn * dt;
      }
    }
    if (law.conductivity > 0) conducted = law.conductivity * A / dist * (p.temperature[j] - p.temperature[i]) * dt;
    // Contact friction (eqs 5.30-5.42) on i; minus it on j, at the same contact point.
    if (friction_on && A > 0) {
      const double tau0 = 0.5 * (materials[p.material[i]].bingham_yield_stress + materials[p.material[j]].bingham_yield_stress);  // eq 5.36
      const double tau = fr.shear_stress(peff, tau0);
      const ContactPoint cp = contact_point(d, dist, ps);
      const Vec3 vt = tau > 0 ? contact_slip(cp, vi, Vec3{s.wx[i], s.wy[i], s.wz[i]}, vj, Vec3{s.wx[j], s.wy[j], s.wz[j]})
                              : Vec3{};
      const double vt_norm = norm(vt);
      if (vt_norm > 0) {
        // The pair's compliance K: the change of the contact-point slip per unit tangential
        // impulse along it, from the translation and rotation of both particles (1 / K is the
        // pair's effective mass for sliding).
        const Vec3 t_dir = vt / vt_norm;
        const double K = (inverse_mass(i) + inverse_mass(j)) + (rot_compliance(i, cp.rci, t_dir) + rot_compliance(j, cp.rcj, t_dir));
        double m_stick;
        if (fr.stick == StickMass::minimum) {
          m_stick = ContactFriction::stick_mass(StickMass::minimum, s.inertial_mass[i], s.inertial_mass[j]);
        } else {  // shared by the busier particle's contacts so their stick impulses cannot overshoot
          m_stick = 1.0 / (K * std::max(1, std::max(s.contacts[i], s.contacts[j])));
        }
        const FrictionResult r = ContactFriction::force(tau, A, vt, m_stick, dt);
        if (r.power > 0) {
          f += r.force;
          ti += cross(cp.rci, r.force);
          tj -= cross(cp.rcj, r.force);
          ps.frx = static_cast<float>(r.force.x);  // for the heat (compute_friction_heat)
          ps.fry = static_cast<float>(r.force.y);
          ps.frz = static_cast<float>(r.force.z);
          ps.nx = static_cast<float>(cp.n.x); ps.ny = static_cast<float>(cp.n.y); ps.nz = static_cast<float>(cp.n.z);
          ps.lev_i = static_cast<float>(cp.lev_i);
          ps.lev_j = static_cast<float>(cp.lev_j);
        }
      }
    }
    ps.fx = f.x; ps.fy = f.y; ps.fz = f.z;
    ps.tix = ti.x; ps.tiy = ti.y; ps.tiz = ti.z;
    ps.tjx = tj.x; ps.tjy = tj.y; ps.tjz = tj.z;
    ps.kc = static_cast<float>(kc);
    ps.heat = static_cast<float>(heat);
    ps.conducted = static_cast<float>(conducted);
  });
  // Each free particle gathers its pairs: the heat all to it when its partner is fixed, half
  // otherwise; conduction only between free particles.
#pragma omp parallel
  {
    const auto [g0, g1] = nl.share(omp_get_thread_num(), omp_get_num_threads());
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
  }
}

void compute_friction_heat(const ParticleState& p, double dt, ForceScratch& s) {
  // Each sliding pair once: its friction force times the slip it works against, the mean over
  // the coming step (the same from either particle: both flip sign), at the contact point where
  // pass 2 applied it (the positions have not moved since).
  for_each_pair(s, [&](ForceScratch::PairRecord& rec) {
    const Vec3 f{rec.frx, rec.fry, rec.frz};
    if (f.x == 0 && f.y == 0 && f.z == 0) return;
    const std::int32_t i = rec.i, j = rec.j;
    const ContactPoint cp = stored_contact_point(rec);
    const Vec3 gbar = contact_slip(cp, Vec3{p.vx[i], p.vy[i], p.vz[i]}, Vec3{s.wx[i], s.wy[i], s.wz[i]},
                                   Vec3{p.vx[j], p.vy[j], p.vz[j]}, Vec3{s.wx[j], s.wy[j], s.wz[j]});
    rec.friction_heat = static_cast<float>(-dot(f, gbar) * dt);
  });
}

void compute_bar_forces(ParticleState& p, BondTable& bonds, const RotationalPenalty& penalty, ForceScratch& s) {
  const std::size_t nb = bonds.bars();
  if (s.bar_fx.size() != nb) s.resize_bars(nb);
  // Pass A, once per bar: tension (eq 4.36), rotational penalty (eq 4.37), stored energies, and
  // the heat released by this step's damage increase (eq 4.40, eqs 4.48-4.49 with zeta = 1/2).
#pragma omp parallel for schedule(static)
  for (std::size_t b = 0; b < nb; ++b) {
    const std::int32_t i = bonds.bi[b], j = bonds.bj[b];
    const Vec3 d{p.x[j] - p.x[i], p.y[j] - p.y[i], p.z[j] - p.z[i]};
    const double l = norm(d);
    const double l0 = bonds.l0[b], V0 = bonds.V0[b], E = bonds.E[b], mu = bonds.mu[b];
    const double dmg = 0.5 * (p.damage[i] + p.damage[j]);  // eq 4.31
    const double eps = TensionBar::strain(l, l0);          // eq 4.30
    const double T = TensionBar::tension(V0, E, dmg, l, l0);
    const Vec3 f = d * (l > 0 ? T / l : 0.0);              // on i; -f on j (T >= 0)
    const Quat ei = p.orientation(i);
    const Quat ej = p.orientation(j);
    const Vec3 t = penalty.torque_on_i(V0, mu, dmg, ei, ej);  // on i; -t on j
    s.bar_fx[b] = f.x; s.bar_fy[b] = f.y; s.bar_fz[b] = f.z;
    s.bar_tx[b] = t.x; s.bar_ty[b] = t.y; s.bar_tz[b] = t.z;
    s.bar_strain[b] = eps;
    const double dd = 0.5 * (s.damage_increment[i] + s.damage_increment[j]);
    double heat = 0.0;
    if (dd > 0) {
      const double rot0 = penalty.energy(V0, mu, 0.0, ei, ej);  // undamaged rotational energy
      heat = 0.5 * (TensionBar::energy_release_per_damage(V0, E, l, l0) + rot0) * dd;
    }
    s.bar_heat[b] = heat;
    bonds.damage[b] = dmg;
  }
  // Pass B, per particle: gather its bars (each particle writes only itself).
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t b0 = bonds.offset[i], b1 = bonds.offset[i + 1];
    Vec3 f{}, t{};
    double eps_sum = 0, heat = 0;
    for (std::int32_t h = b0; h < b1; ++h) {
      const std::int32_t b = bonds.half_bar[h];
      const double sign = bonds.bi[b] == static_cast<std::int32_t>(i) ? 1.0 : -1.0;
      f += Vec3{s.bar_fx[b], s.bar_fy[b], s.bar_fz[b]} * sign;
      t += Vec3{s.bar_tx[b], s.bar_ty[b], s.bar_tz[b]} * sign;
      eps_sum += s.bar_strain[b];
      heat += s.bar_heat[b];
    }
    if (p.fixed[i]) f = t = Vec3{};
    p.fx[i] = f.x; p.fy[i] = f.y; p.fz[i] = f.z;
    p.tx[i] = t.x; p.ty[i] = t.y; p.tz[i] = t.z;
    p.stiffness[i] = s.bar_k[i];
    p.avg_strain[i] = b1 > b0 ? eps_sum / (b1 - b0) : 0.0;  // eq 4.42
    s.heat_damage[i] = heat;
  }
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
    const double dmg = 0.5 * (p.damage[i] + p.damage[j]);  // eq 4.31
    eb += TensionBar::energy(bonds.V0[b], bonds.E[b], dmg, l, bonds.l0[b]);
    er += penalty.energy(bonds.V0[b], bonds.mu[b], dmg, p.orientation(i), p.orientation(j));
  }
  return {eb, er};
}

}  // namespace weft
