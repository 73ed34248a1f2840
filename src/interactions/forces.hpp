#pragma once
// The loops that apply the material laws over bars and contacts. Each loop runs over particles
// (OpenMP), reads its neighbours and writes only its own particle's entries.
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <vector>

#include "state/bond_table.hpp"
#include "interactions/neighbor_list.hpp"
#include "materials/failure.hpp"
#include "materials/friction.hpp"
#include "materials/material.hpp"
#include "materials/rotational_penalty.hpp"
#include "state/particle_state.hpp"

namespace weft {

// Per-step scratch that must not be reallocated in the time-step loop.
struct ForceScratch {
  // The cuts of the bar passes among the threads, A over the bars and B over the particles, by
  // the threads' measured speeds (ThreadSplit; they change no result).
  ThreadSplit bar_split, bar_gather_split;
  std::vector<double> reach;                          // max semi-axis
  std::vector<double> damage_increment;               // this step's damage increase per particle
  std::vector<double> heat_damage, heat_viscous;      // this step's heat per particle (friction's: friction_heat_of)
  std::vector<double> heat_conduction;                // this step's conducted heat (signed)
  // Per bar: force and torque on its first particle (minus on the second), its term of the
  // failure average (eq 4.42: its strain in tension for a chain bar, 0 for a pair bar) and this
  // step's damage heat per end, in one record of one cache line: pass B gathers each bar from
  // both of its ends, and the end that is not its first is anywhere in the bar order, where eight
  // arrays cost eight lines. (Stored energies are computed on demand: bar_energies().)
  struct alignas(64) BarRecord {
    double fx, fy, fz, tx, ty, tz, strain, heat;
  };
  std::vector<BarRecord> bars;
  // Per particle: the undamaged translational stiffness of its bars (the time step bound; damage
  // only lowers it, so this is conservative). The rotational one is ParticleState::rot_stiffness.
  std::vector<double> bar_k;
  std::vector<double> wx, wy, wz;                     // world angular velocity (rigid body's for its particles)
  // The velocities and world angular velocities at the end of a step, v(n+1) and omega(n+1), for
  // its friction heat, where the step ended with the next step's first half kick and drift
  // already done (Simulation::step(StepEnd::continues)), so p.v* and w* are of the next step.
  std::vector<double> vx_end, vy_end, vz_end, wx_end, wy_end, wz_end;
  std::vector<double> eos_stiffness;                  // dP/dV-based bulk stiffness per particle, this step
  std::vector<std::int32_t> contacts;                 // contacts with a contact area, per particle
  // 1 where the particle's pressure, internal energy and bulk stiffness are those of its current
  // volume and energy (compression_update sets it; deposited heat and recompute() clear it): a
  // particle whose volume has not changed is then left as it is, exactly as its update would.
  std::vector<std::uint8_t> eos_current;
  // Touching pairs: one record per touching pair, written from the row of its lower particle
  // (i < j in the record) and read by both particles: the pair loops evaluate each pair once, over
  // the records, and each particle gathers its share (the partner's share of a force is exactly
  // its negative). Only about a third of the listed pairs touch, so the records live in per-thread
  // arenas (one per share of the rows, NeighborList::share, filled by whichever thread takes it).
  struct PairRecord {
    // (in the order the gathers read them: the pair and its heats first, then its force and
    // torques, so the per-particle gathers of pass 2 and of the heat, whose records are anywhere
    // in memory, touch the fewest cache lines; the rest is read in record order)
    std::int32_t i, j;        // the pair, i < j
    // Single precision where the value is only summed into a per-particle total: both particles
    // read the same rounded value, so the pair's shares stay exactly balanced.
    float friction_heat;      // the friction's dissipation this step (compute_friction_heat; 0: none)
    float kc;                 // contact stiffness (the time step bound)
    float heat;               // viscous heat of the pair this step
    float conducted;          // heat conducted from j to i this step
    // pass 1 (compute_overlaps): the overlap and its lens
    double ov;                // overlap volume (> 0)
    double area;              // contact (lens) area
    // pass 2 (compute_contact_forces): what the pair does this step, in single precision. The
    // force is applied as +f and -f from the one rounded value, so linear momentum stays exact;
    // the two torques and the force's moment are rounded apart, so angular momentum holds to
    // 2^-24 of the pair's moments (tests/test_friction.cpp). The overlap's gradients and the lens
    // radius, pass 1's inputs to pass 2, are single precision too, so a record is 160 bytes and
    // the gathers that read it touch fewer lines (docs/performance.md, "Memory layout").
    float fx, fy, fz;        // force on i (on j: minus it)
    float tix, tiy, tiz;     // torque on i
    float tjx, tjy, tjz;     // torque on j
    // pass 1: the lens's radius and the overlap's gradients, for pass 2
    float reff;              // contact (lens) radius
    float gx, gy, gz;        // dO/dc_j
    float ttix, ttiy, ttiz;  // dO/dtheta_i
    float ttjx, ttjy, ttjz;  // dO/dtheta_j
    float rdi, rdj;           // directional radii of i and j (they place the contact point)
    float frx, fry, frz;      // the friction force on i (0: none), for its heat
    float nx, ny, nz;         // with it, where it acts: the unit line of centres i -> j and the
    float lev_i, lev_j;       // levers from c_i and c_j (positions do not change before the heat)
    // The other particle of the pair, seen from self (i or j), by arithmetic, not a branch: a
    // particle's lower and upper partners alternate in its row, and a branch would mispredict.
    std::int32_t partner(std::int32_t self) const { return static_cast<std::int32_t>(std::int64_t{i} + j - self); }
  };
  static constexpr std::uint32_t kNoRecord = 0xffffffffu;
  static constexpr int kArenaBits = 24;  // record index within its share's arena
  // The contact passes cut the rows into this many shares for nthreads threads, one arena each,
  // in blocks of kSharesPerThread (deal_shares): more shares than threads, for balance.
  static constexpr int kSharesPerThread = 8;
  static int pair_shares(int nthreads) {
    return std::min(nthreads * kSharesPerThread, (1 << (32 - kArenaBits)) - 1);
  }
  // Each block's next share, for deal_shares: two sets (pass 1 deals twice in one parallel
  // region), each counter on its own cache line.
  struct alignas(64) ShareCounter {
    std::atomic<int> next{0};
  };
  std::unique_ptr<ShareCounter[]> share_counters;
  int share_counter_count = 0;
  // Before a parallel region that deals the shares: every counter of both sets to 0 (allocates
  // only when the share count grows).
  void reset_share_counters(int nshares);
  std::vector<std::vector<PairRecord>> arenas;
  std::vector<std::uint32_t> arena_used;  // records in use per arena, this step
  // Per slot of the neighbour list: during pass 1, the record of the slot's pair or kNoRecord
  // (both slots of a pair name its record). Pass 1 then packs each row: the first pair_count[i]
  // entries of row i name particle i's records, in the row's order.
  std::vector<std::uint32_t> slot_record;
  std::vector<std::int32_t> pair_count;  // touching pairs per particle
  const PairRecord& ref(std::uint32_t r) const { return arenas[r >> kArenaBits][r & ((1u << kArenaBits) - 1)]; }
  PairRecord& ref(std::uint32_t r) { return arenas[r >> kArenaBits][r & ((1u << kArenaBits) - 1)]; }
  // The m-th touching pair of particle i (m < pair_count[i]), after compute_overlaps.
  const PairRecord& pair(const NeighborList& nl, std::size_t i, int m) const { return ref(slot_record[nl.slot(i, m)]); }
  std::size_t touching_pairs() const {
    std::size_t t = 0;
    for (const std::uint32_t u : arena_used) t += u;
    return t;
  }
  // Per thread: pass 1's candidate pairs of one block of rows (those within reach), staged as
  // arrays of their inputs and outputs, so their overlaps are one loop that vectorises (the
  // directional radii, the lens and the gradients, for 8 pairs at once with AVX-512).
  struct OverlapStage {
    std::vector<std::uint32_t> pair;  // the upper pair (NeighborList::upper_i etc.)
    std::vector<std::uint32_t> touching;  // the staged pairs that overlap (their places in the stage)
    // inputs: d = c_j - c_i, both orientations, both particles' 1/a^2, 1/b^2, 1/c^2
    std::vector<double> dx, dy, dz, qiw, qix, qiy, qiz, qjw, qjx, qjy, qjz, ia, ib, ic, ja, jb, jc;
    // outputs: PairOverlap's volume, area, r_eff and gradients, and the two directional radii
    std::vector<double> ov, area, reff, gx, gy, gz, tix, tiy, tiz, tjx, tjy, tjz, rdi, rdj;
    // every double array (S: OverlapStage or const OverlapStage)
    template <class S>
    static auto arrays(S& st) {
      return std::array{&st.dx, &st.dy, &st.dz, &st.qiw, &st.qix, &st.qiy, &st.qiz, &st.qjw, &st.qjx, &st.qjy,
                        &st.qjz, &st.ia, &st.ib, &st.ic, &st.ja, &st.jb, &st.jc, &st.ov, &st.area, &st.reff, &st.gx,
                        &st.gy, &st.gz, &st.tix, &st.tiy, &st.tiz, &st.tjx, &st.tjy, &st.tjz, &st.rdi, &st.rdj};
    }
    std::size_t size() const { return pair.size(); }
    void resize(std::size_t n) {  // (grows rarely: kept between steps)
      pair.resize(n);
      touching.resize(n);
      for (auto* v : arrays(*this)) v->resize(n);
    }
    void copy(std::size_t from, std::size_t to) {
      pair[to] = pair[from];
      for (auto* v : arrays(*this)) (*v)[to] = (*v)[from];
    }
    std::size_t bytes() const {
      std::size_t b = (pair.capacity() + touching.capacity()) * sizeof(std::uint32_t);
      for (const auto* v : arrays(*this)) b += v->capacity() * sizeof(double);
      return b;
    }
  };
  std::vector<OverlapStage> stages;
  // Per thread: contact pass 2's records of one block, staged the same way (each pair's inputs
  // from its record and its two particles, and its outputs, as arrays).
  struct ContactStage {
    static constexpr std::size_t kBlock = 256;  // records per block (plus padding to whole vectors)
    // inputs: the overlap's gradients, area, radius and directional radii (from the record); the
    // pair's pressure w (P_i + P_j) and bulk stiffness w^2 (K_i + K_j); d = c_j - c_i; both
    // velocities, angular velocities and orientations; inverse masses and inverse principal
    // moments (0: immovable, does not turn); the pair's mean material stress (eq 5.36), the
    // larger contact count, the reduced mass, the smaller mass (for StickMass::minimum only), the
    // temperature difference T_j - T_i, and the pair's nominal area (eqs 5.31, 5.37; for
    // FrictionLaw::reference only).
    std::vector<double> gx, gy, gz, tix, tiy, tiz, tjx, tjy, tjz, area, reff, rdi, rdj, peff, bulk, dx, dy, dz;
    std::vector<double> vix, viy, viz, vjx, vjy, vjz, wix, wiy, wiz, wjx, wjy, wjz;
    std::vector<double> qiw, qix, qiy, qiz, qjw, qjx, qjy, qjz, imi, imj, iix, iiy, iiz, ijx, ijy, ijz;
    std::vector<double> tau0, busy, mred, mmin, dT, anom;
    // outputs: force on i, torques on i and j, stiffness, viscous and conducted heat, the friction
    // force on i and where it acts (unit normal, levers)
    std::vector<double> fx, fy, fz, oix, oiy, oiz, ojx, ojy, ojz, kc, heat, conducted, frx, fry, frz, nx, ny, nz,
        lev_i, lev_j;
    template <class S>
    static auto arrays(S& st) {
      return std::array{&st.gx, &st.gy, &st.gz, &st.tix, &st.tiy, &st.tiz, &st.tjx, &st.tjy, &st.tjz, &st.area,
                        &st.reff, &st.rdi, &st.rdj, &st.peff, &st.bulk, &st.dx, &st.dy, &st.dz, &st.vix, &st.viy,
                        &st.viz, &st.vjx, &st.vjy, &st.vjz, &st.wix, &st.wiy, &st.wiz, &st.wjx, &st.wjy, &st.wjz,
                        &st.qiw, &st.qix, &st.qiy, &st.qiz, &st.qjw, &st.qjx, &st.qjy, &st.qjz, &st.imi, &st.imj,
                        &st.iix, &st.iiy, &st.iiz, &st.ijx, &st.ijy, &st.ijz, &st.tau0, &st.busy, &st.mred, &st.mmin,
                        &st.dT, &st.anom, &st.fx, &st.fy, &st.fz, &st.oix, &st.oiy, &st.oiz, &st.ojx, &st.ojy, &st.ojz, &st.kc,
                        &st.heat, &st.conducted, &st.frx, &st.fry, &st.frz, &st.nx, &st.ny, &st.nz, &st.lev_i,
                        &st.lev_j};
    }
    void resize(std::size_t n) {
      for (auto* v : arrays(*this)) v->resize(n);
    }
    void copy(std::size_t from, std::size_t to) {
      for (auto* v : arrays(*this)) (*v)[to] = (*v)[from];
    }
    std::size_t bytes() const {
      std::size_t b = 0;
      for (const auto* v : arrays(*this)) b += v->capacity() * sizeof(double);
      return b;
    }
  };
  std::vector<ContactStage> contact_stages;
  // The constants the pair passes read of a particle, per type: a run has a few kinds of particle
  // (each fabric's, the projectile's, fixed ones), so a pair's far particle, anywhere in memory,
  // costs its type index and lines of a small table that stays in cache, not a line in each of
  // nine per-particle arrays (docs/performance.md, "Memory layout"). Set once, at set-up
  // (Simulation::initialize).
  struct ContactType {
    double inv_a2, inv_b2, inv_c2;  // 1/a^2, 1/b^2, 1/c^2 of the body-frame semi-axes
    double inertial_mass;           // own mass, rigid body mass, or 0 (= infinite: fixed)
    double inv_inertial_mass;       // 1 / inertial_mass, 0 for an immovable particle
    double iix, iiy, iiz;           // inverse principal moments; 0 for a particle that does not
                                    // turn on its own at its contacts (fixed, in a rigid body)
    double tau0;                    // its material's contact shear stress (Material::friction_stress)
    // Its radius h for the nominal contact area of eq 5.31: the largest semi-axis (a fabric
    // particle's in-plane h1 = h3, whose pi h^2 is its section in the fabric's plane).
    double radius() const { return 1.0 / std::sqrt(std::min({inv_a2, inv_b2, inv_c2})); }
    // All of it, for comparing types by value.
    std::array<double, 9> key() const { return {inv_a2, inv_b2, inv_c2, inertial_mass, inv_inertial_mass, iix, iiy, iiz, tau0}; }
  };
  std::vector<std::uint32_t> contact_type;  // per particle: its row of contact_types
  std::vector<ContactType> contact_types;
  using ContactTypeIndex = std::map<std::array<double, 9>, std::uint32_t>;
  // The row of t in contact_types, added if new (index: the rows so far, by value; the same bits,
  // the same row).
  std::uint32_t intern(const ContactType& t, ContactTypeIndex& index);
  void resize_particles(std::size_t n);
  std::size_t bytes() const;  // heap memory held
  void resize_slots(std::size_t s);
  std::size_t slots() const { return slot_record.size(); }
  void resize_bars(std::size_t n);
};

struct ContactLaw {
  double overlap_share = 0.5;   // fraction of a pair's overlap charged to each particle (model.md)
  double damping_ratio = 0.2;   // pairwise artificial viscosity in compression, fraction of critical
  // Velocity-dependent friction on every contact (eqs 5.30-5.42): the law, the Coulomb
  // coefficient and the stick rule here, each material's shear stress in Material::friction_stress.
  ContactFriction friction;
  // Pairwise heat conduction between particles in contact (eq 4.47): the heat flow from j to i is
  // k A (T_j - T_i) / |c_j - c_i|, k in energy/(us cm K) (1 W/(m K) = 1e-13). Not to clamped particles.
  double conductivity = 0.0;
};

// World angular velocity R (L_body * inv_I) of a particle turning on its own, from its orientation
// and body-frame angular momentum.
inline Vec3 world_angular_velocity(const Quat& q, const Vec3& L_body, const Vec3& inv_inertia) {
  return rotate(q, Vec3{L_body.x * inv_inertia.x, L_body.y * inv_inertia.y, L_body.z * inv_inertia.z});
}
// The free particles' world angular velocities (the integrator computes them in its own loop,
// Simulation::kick_drift). Rigid bodies' particles get their body's angular velocity from the
// caller (Simulation::compute_forces); fixed particles have none. The overlap pass takes each
// ellipsoid's shape from its quaternion directly (directional_radius).
void update_angular_velocities(const ParticleState& p, ForceScratch& s);
// Pass 1: overlaps of every listed pair, and each particle's current volume (model.md):
//   V_i = V_free_i - share * sum_j O_ij.
// With materials given, each particle's compression work, pressure and bulk stiffness follow at
// once from its new volume (compression_update's step, for a block's particles at once), in the
// same loop.
void compute_overlaps(ParticleState& p, const NeighborList& nl, const ContactLaw& law, ForceScratch& s,
                      const std::vector<Material>* materials = nullptr);
// Compression work of particle i: dU = -P dV, trapezoidal in P (predictor-corrector), then the
// new pressure from the equation of state (eqs 4.46, 4.50), clipped at zero; and its bulk
// stiffness -dP/dV for the contact stiffness.
void compression_update(ParticleState& p, std::size_t i, const EquationOfState& eos, ForceScratch& s);
// The bulk stiffness alone, for every particle (initial state).
void update_eos_stiffness(const ParticleState& p, const std::vector<Material>& materials, ForceScratch& s);
// Pass 2: contact forces and torques from the pressures, F_i = share (P_i + P_j) dO/dc_j, plus the
// pairwise viscosity and the contact friction (eqs 5.30-5.42: the Coulomb law with its torques
// r_c x f, or the reference law at the centres; friction.hpp); adds to
// p.fx..p.tz and the per-particle stiffness, sets this step's viscous heat and each slot's
// friction force (its heat follows in compute_friction_heat, once all forces are known).
void compute_contact_forces(ParticleState& p, const NeighborList& nl, const ContactLaw& law,
                            const std::vector<Material>& materials, double dt, ForceScratch& s);
// The heat of this step's friction (eqs 5.43-5.44): each pair's friction force times the pair's
// mean slip over the coming step, at the contact point pass 2 stored with the force (the centres
// for the reference law: its levers are 0; each
// particle's share: friction_heat_of). Runs after the second half kick, on v(n+1) and the
// matching angular velocities (Simulation::kick): in velocity Verlet,
// v(n+3/2) = v(n+1/2) + F(n+1) dt / m exactly, so v(n+1) is the mean velocity of the coming step
// and this is the work the force does. The ledger then closes.
// The velocities it reads: p.v* and s.w* after Simulation::kick, or the step end's s.v*_end and
// s.w*_end where the step also did the next one's first half kick and drift.
struct SlipVelocities {
  const double *vx, *vy, *vz, *wx, *wy, *wz;
};
void compute_friction_heat(const SlipVelocities& v, double dt, ForceScratch& s);
// Particle i's share of this step's friction heat, after compute_friction_heat: half of each of
// its pairs', all of it when the partner is fixed (0 for a fixed particle). Gathered where the
// heat is deposited, in the same loop.
inline double friction_heat_of(const ParticleState& p, const NeighborList& nl, const ForceScratch& s, std::size_t i) {
  if (p.fixed[i]) return 0.0;
  const std::int32_t self = static_cast<std::int32_t>(i);
  double heat = 0;
  for (int m = 0; m < s.pair_count[i]; ++m) {
    const ForceScratch::PairRecord& rec = s.pair(nl, i, m);
    heat += (p.fixed[rec.partner(self)] ? 1.0 : 0.5) * rec.friction_heat;
  }
  return heat;
}
// Bars: tension (eq 4.36), rotational penalty (eq 4.37), average strain in tension over each
// particle's chain bars (eq 4.42; BondTable::along_chain), and the heat
// released by this step's damage increase (eqs 4.40, 4.48, 4.49, zeta = 1/2).
// Pass B assigns (not adds) each particle's force, torque and stiffness, so it runs first.
void compute_bar_forces(ParticleState& p, const BondTable& bonds, const RotationalPenalty& penalty, ForceScratch& s);
// Once, after the bars exist: each particle's undamaged bar stiffness (s.bar_k, p.rot_stiffness).
void init_bar_stiffness(ParticleState& p, const BondTable& bonds, const RotationalPenalty& penalty,
                        ForceScratch& s);
// Stored energies of all bars at the current state: tension (eq 4.36) and rotational penalty
// (eq 4.37), damage included.
struct BarEnergies {
  double strain = 0, rotational = 0;
};
BarEnergies bar_energies(const ParticleState& p, const BondTable& bonds, const RotationalPenalty& penalty);

}  // namespace weft
