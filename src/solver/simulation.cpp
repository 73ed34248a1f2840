#include "solver/simulation.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/units.hpp"
#include "geometry/projectile.hpp"

namespace weft {

// ---------------------------------------------------------------------------------------------
// Free rotor (norm-preserving quaternion update).
namespace {
// One sub-rotation about body axis `axis` by the Cayley angle 2 atan(t), t = L_axis invI_axis h / 2:
// L turns the other way, exactly (cos = (1 - t^2)/(1 + t^2), sin = 2t/(1 + t^2)), and q <- q (1, t e_axis),
// the products written out. The unit factor 1/sqrt(1 + t^2) of that quaternion is left out: the
// five factors only scale q, and rotate_free_scalar normalises q once at the end, so the rotor
// costs one division per sub-rotation and one square root in all, not two divisions and a square
// root per sub-rotation: these are the slowest operations of kick_drift's rotation loop. Plain
// scalars so the particle loop vectorises.
template <int axis>
[[gnu::always_inline]] inline void sub_rotate(double& qw, double& qx, double& qy, double& qz, double& Lx, double& Ly, double& Lz,
                       double iix, double iiy, double iiz, double h) {
  const double ow = qw, ox = qx, oy = qy, oz = qz;
  const double phi = axis == 0 ? Lx * iix * h : axis == 1 ? Ly * iiy * h : Lz * iiz * h;
  const double t = 0.5 * phi, t2 = t * t, inv = 1.0 / (1.0 + t2);
  const double c = (1.0 - t2) * inv, s = 2.0 * t * inv;
  if constexpr (axis == 0) {
    const double ly = c * Ly + s * Lz, lz = -s * Ly + c * Lz;
    Ly = ly; Lz = lz;
    qw = ow - ox * t; qx = ox + ow * t; qy = oy + oz * t; qz = oz - oy * t;
  } else if constexpr (axis == 1) {
    const double lx = c * Lx - s * Lz, lz = s * Lx + c * Lz;
    Lx = lx; Lz = lz;
    qw = ow - oy * t; qx = ox - oz * t; qy = oy + ow * t; qz = oz + ox * t;
  } else {
    const double lx = c * Lx + s * Ly, ly = -s * Lx + c * Ly;
    Lx = lx; Ly = ly;
    qw = ow - oz * t; qx = ox + oy * t; qy = oy - ox * t; qz = oz + ow * t;
  }
}
[[gnu::always_inline]] inline void rotate_free_scalar(double& qw, double& qx, double& qy, double& qz, double& Lx, double& Ly, double& Lz,
                               double iix, double iiy, double iiz, double h) {
  sub_rotate<0>(qw, qx, qy, qz, Lx, Ly, Lz, iix, iiy, iiz, 0.5 * h);
  sub_rotate<1>(qw, qx, qy, qz, Lx, Ly, Lz, iix, iiy, iiz, 0.5 * h);
  sub_rotate<2>(qw, qx, qy, qz, Lx, Ly, Lz, iix, iiy, iiz, h);
  sub_rotate<1>(qw, qx, qy, qz, Lx, Ly, Lz, iix, iiy, iiz, 0.5 * h);
  sub_rotate<0>(qw, qx, qy, qz, Lx, Ly, Lz, iix, iiy, iiz, 0.5 * h);
  // the unit quaternion of the five rotations (and no round-off drift)
  const double inv = 1.0 / std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  qw *= inv; qx *= inv; qy *= inv; qz *= inv;
}
// One free particle's rotational second half kick (kick, and the steps that continue,
// kick_into_next): L += h R^T tau in the body frame (tb = q^* t q); returns the change of the
// world angular velocity that goes with it for the friction heat: R diag(1/I) (L + R^T tau h) =
// omega + R (diag(1/I) R^T tau h) (omega as the drift left it, computed at q(n+1)).
[[gnu::always_inline]] inline Vec3 second_half_kick_rotation(const Quat& q, double tx, double ty, double tz, double iix,
                                                             double iiy, double iiz, double h, double& Lx, double& Ly,
                                                             double& Lz) {
  const Vec3 tb = rotate(q.conj(), {tx, ty, tz});
  Lx += h * tb.x;
  Ly += h * tb.y;
  Lz += h * tb.z;
  return rotate(q, {h * iix * tb.x, h * iiy * tb.y, h * iiz * tb.z});
}
// One free particle's rotational half kick and turn (kick_drift's rotation, and the steps that
// continue, kick_into_next): L += hk R^T tau in the body frame (tb = q^* t q written out:
// t + 2w (u x t) + 2 u x (u x t) with u = -vec(q)), then the free-rotor turn of q over hd with that
// L, and the world angular velocity at the new q (0 for a fixed particle). Returns the kicked
// L's sum, for the checksum of the state.
[[gnu::always_inline]] inline double half_kick_and_turn(double& qw, double& qx, double& qy, double& qz, double& Lx,
                                                        double& Ly, double& Lz, double tx, double ty, double tz,
                                                        double iix, double iiy, double iiz, double hk, double hd,
                                                        bool fixed, double& wx, double& wy, double& wz) {
  const double w = qw, ux = -qx, uy = -qy, uz = -qz;
  const double cx = uy * tz - uz * ty, cy = uz * tx - ux * tz, cz = ux * ty - uy * tx;
  const double tbx = tx + 2.0 * (w * cx + uy * cz - uz * cy);
  const double tby = ty + 2.0 * (w * cy + uz * cx - ux * cz);
  const double tbz = tz + 2.0 * (w * cz + ux * cy - uy * cx);
  Lx = Lx + hk * tbx; Ly = Ly + hk * tby; Lz = Lz + hk * tbz;
  const double sum = Lx + Ly + Lz;
  rotate_free_scalar(qw, qx, qy, qz, Lx, Ly, Lz, iix, iiy, iiz, hd);
  const Vec3 om = world_angular_velocity({qw, qx, qy, qz}, {Lx, Ly, Lz}, {iix, iiy, iiz});
  wx = fixed ? 0.0 : om.x; wy = fixed ? 0.0 : om.y; wz = fixed ? 0.0 : om.z;
  return sum;
}
}  // namespace

void rotate_free(Quat& q, Vec3& L, const Vec3& invI, double h) {
  rotate_free_scalar(q.w, q.x, q.y, q.z, L.x, L.y, L.z, invI.x, invI.y, invI.z, h);
}

namespace {
// Runs body<true> over each grain of [first, last) whose particles are alike (GrainConstants),
// body<false> over the others, in order, folding what each returns into acc.
template <class Grain, class Body, class Fold>
[[gnu::always_inline]] inline double over_grains(std::size_t first, std::size_t last, const Grain* like, double acc,
                                                 const Body& body, Fold fold) {
  for (std::size_t g0 = first; g0 < last; g0 += ThreadSplit::kGrain) {
    const std::size_t g1 = std::min(g0 + ThreadSplit::kGrain, last);
    const Grain& k = like[g0 / ThreadSplit::kGrain];
    acc = fold(acc, k.uniform ? body.template operator()<true>(g0, g1, k) : body.template operator()<false>(g0, g1, k));
  }
  return acc;
}
constexpr auto fold_sum = [](double a, double b) { return a + b; };
constexpr auto fold_max = [](double a, double b) { return std::max(a, b); };
}  // namespace

// omega^2 = 2 k / m of one particle, translational and rotational (Gershgorin bound for a particle
// and its springs; the larger of the two), for the stable time step.
inline double translational_omega2(double k, double inv_m) { return 2.0 * k * inv_m; }
inline double rotational_omega2(double k_rot, double iix, double iiy, double iiz) {
  return 2.0 * k_rot * std::max({iix, iiy, iiz});
}
inline double stable_omega2(double k, double k_rot, double inv_m, double iix, double iiy, double iiz) {
  return std::max(translational_omega2(k, inv_m), rotational_omega2(k_rot, iix, iiy, iiz));
}

// The integrator's particle loops are each split in two, translation and rotation: a loop
// that streams more than about a dozen arrays runs far below the memory's speed here (the
// hardware prefetcher and the L1 cache's ways, with every array at the same offset from a page),
// so two loops of 11 and 17 arrays run faster than one of all 27 (each kick alike;
// docs/performance.md, "Rules of thumb": loops of fewer arrays). The split changes no arithmetic.

// ---------------------------------------------------------------------------------------------
// Set-up from a scenario.
Simulation::Simulation(const Scenario& s) {
  // The fabric's material: neat Kevlar KM-2, or STF Kevlar (mixture EOS, Bingham yield stress on
  // its contacts; the yarn's elastic and strength constants stay Kevlar's).
  const bool stf = s.fabric.treatment == "stf";
  const StfComposition composition;
  Material fabric = stf ? stf_kevlar(composition, s.physics.bingham_yield_stress_mpa * units::mpa_to_mbar)
                        : kevlar_km2();
  // Neat fabric's contact shear stress (eq 5.36's tau^(i); the reference prints none, and its
  // chapter-4 model has no friction: 0 by default).
  if (!stf) fabric.friction_stress = s.physics.friction_stress_mpa * units::mpa_to_mbar;
  materials.push_back(fabric);
  materials.push_back(material_by_name(s.projectile.material));
  // STF fabric carries the fluid's mass (areal density x alpha; model.md), while the bars' V0
  // stays the Kevlar solid volume (WovenGeometry::derive).
  FabricSpec spec = s.fabric.spec;
  if (stf) spec.added_mass_ratio = composition.alpha;
  geometry = WovenGeometry::derive(spec, s.fabric.multilayer_as_one, s.fabric.yarn_scale);
  Fixture fx;
  fx.kind = s.target.fixture;
  fx.width = s.target.width_cm;
  fx.span = s.target.span_cm;
  fx.diameter = s.target.diameter_cm;
  fx.clamp = s.target.clamp_width_cm;
  fx.clamp_slips = s.target.clamp == "friction";
  weave = generate_weave(geometry, fx, s.fabric.layers, s.fabric.pair_bars, fabric, 0, particles, bonds);
  const ProjectileSpec ps = projectile_spec_of(s);
  bodies.push_back(build_projectile(ps, 1, 0, weave.top_z, s.projectile.standoff_cm, particles));

  params.contact.overlap_share = s.physics.overlap_share;
  params.contact.damping_ratio = s.physics.contact_damping_ratio;
  params.contact.friction.law = s.physics.friction_law == "reference" ? FrictionLaw::reference : FrictionLaw::coulomb;
  params.contact.friction.coulomb_coefficient = s.physics.friction_coefficient;
  params.contact.friction.stick = s.physics.friction_stick_mass == "minimum" ? StickMass::minimum : StickMass::effective;
  params.contact.conductivity = s.physics.thermal_conductivity_w_mk * 1e-13;
  params.penalty.kappa = s.physics.rotational_kappa;
  params.damage.n_hat = s.physics.damage_steps;
  params.failure.eps_f0 = s.physics.failure_strain;
  params.failure.eps_f_max = s.physics.failure_strain_max;
  params.failure.gamma_us = s.physics.strain_rate_gamma_us;
  params.failure.threshold_rate_per_us = s.physics.threshold_strain_rate_per_s * 1e-6;
  params.failure.enabled = s.physics.rate_dependent_failure;
  params.melt_failure = s.physics.melt_failure;
  params.initial_temperature = s.physics.initial_temperature_k;
  params.time_step_safety = s.run.time_step_safety;
  params.skin = s.run.skin_cm;
  params.skin_speed_steps = s.run.skin_speed_steps;
  if (s.physics.strength_scatter == "weibull") {  // (before the sort: draws follow generation order)
    params.strength = {s.physics.strength_weibull_modulus, s.physics.strength_gauge_length_cm};
    scatter_strength(static_cast<std::uint64_t>(s.physics.strength_seed), s.fabric.yarn_scale);
  }
  const bool friction_clamp = fx.clamp_slips;
  if (friction_clamp) {
    // The band's particles move, held by the plates' friction (materials/clamp_grip.hpp): the
    // springs as stiff as a flat chain bar (E V0 / l0^2), so they barely shorten the time step;
    // the capacity mu_c p_c A on both faces, A the fabric area per particle of one layer.
    const double E = materials[0].youngs_modulus;
    params.grip.stiffness = E * geometry.solid_volume / (geometry.flat_bar_length * geometry.flat_bar_length);
    params.grip.capacity = 2.0 * s.target.clamp_friction_coefficient * s.target.clamp_pressure_mpa *
                           units::mpa_to_mbar / geometry.particles_per_cm2;
  }
  sort_particles_spatially();
  if (friction_clamp) {
    for (std::size_t i = 0; i < particles.size(); ++i)
      if (particles.kind[i] == static_cast<std::uint8_t>(ParticleKind::fabric) &&
          fx.clamped(particles.x0[i], particles.y0[i]))
        gripped_.push_back(static_cast<std::int32_t>(i));
  }
  initialize();
}

// The friction clamp's springs on its particles, after every other force (their stiffness joins
// the time step's): an anchor's slide is friction work, capacity x slide, and becomes heat
// (ClampGrip).
void Simulation::apply_clamp_grip() {
  auto& p = particles;
  const ClampGrip grip = params.grip;
  double heat = 0;
  for (const std::int32_t k : gripped_) {
    const std::size_t i = static_cast<std::size_t>(k);
    const ClampGrip::Result r = grip.apply(p.x[i], p.y[i], p.z[i], p.grip_x[i], p.grip_y[i], p.z0[i]);
    p.fx[i] += r.fx; p.fy[i] += r.fy; p.fz[i] += r.fz;
    p.stiffness[i] += grip.stiffness;
    p.grip_x[i] = r.ax; p.grip_y[i] = r.ay;
    if (r.heat > 0) {
      add_heat(i, r.heat);
      heat += r.heat;
    }
  }
  c_.dissipated_friction += heat;
}

// Orders the free particles (those before the first rigid body) along a Morton curve of cells
// about one particle across, so particles near in space are near in memory: the contact loops then
// read their neighbours from cache. Bars and bodies are renumbered to match, and the bars put in
// the particles' order.
void Simulation::sort_particles_spatially() {
  auto& p = particles;
  std::size_t nfree = p.size();
  for (const auto& b : bodies) nfree = std::min(nfree, b.first);
  for (std::size_t i = 0; i < nfree; ++i)
    if (p.body[i] >= 0) return;  // unusual layout: leave it
  if (nfree < 2) return;
  double lo[3] = {1e300, 1e300, 1e300};
  double rmax = 0;
  for (std::size_t i = 0; i < nfree; ++i) {
    lo[0] = std::min(lo[0], p.x[i]); lo[1] = std::min(lo[1], p.y[i]); lo[2] = std::min(lo[2], p.z[i]);
    rmax = std::max({rmax, p.ax[i], p.ay[i], p.az[i]});
  }
  const double cell = std::max(2.0 * rmax, 1e-6);
  auto spread = [](std::uint64_t v) {  // 21 bits -> every third bit
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffull;
    v = (v | v << 16) & 0x1f0000ff0000ffull;
    v = (v | v << 8) & 0x100f00f00f00f00full;
    v = (v | v << 4) & 0x10c30c30c30c30c3ull;
    v = (v | v << 2) & 0x1249249249249249ull;
    return v;
  };
  std::vector<std::pair<std::uint64_t, std::int32_t>> key(nfree);
  for (std::size_t i = 0; i < nfree; ++i) {
    const auto c = [&](double v, double l) { return static_cast<std::uint64_t>(std::max(0.0, (v - l) / cell)); };
    key[i] = {spread(c(p.x[i], lo[0])) | spread(c(p.y[i], lo[1])) << 1 | spread(c(p.z[i], lo[2])) << 2,
              static_cast<std::int32_t>(i)};
  }
  std::stable_sort(key.begin(), key.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::int32_t> order(p.size()), where(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) order[k] = k < nfree ? key[k].second : static_cast<std::int32_t>(k);
  for (std::size_t k = 0; k < p.size(); ++k) where[order[k]] = static_cast<std::int32_t>(k);
  p.permute(order);
  for (std::size_t b = 0; b < bonds.bars(); ++b) {
    bonds.bi[b] = where[bonds.bi[b]];
    bonds.bj[b] = where[bonds.bj[b]];
  }
  bonds.sort_by_particle();
}

// Each fabric particle's strength factor (materials/strength_scatter.hpp): a Weibull draw for its
// yarn segment, whose length is the mean rest length of its chain bars. The gauge length defaults
// to the full-resolution chain bar: the generated mean divided by the yarn scale, so a coarse
// yarn's longer segments are weaker by weakest-link statistics, not by a different mean.
void Simulation::scatter_strength(std::uint64_t seed, int yarn_scale) {
  auto& p = particles;
  std::vector<double> length(p.size(), 0.0);
  std::vector<int> count(p.size(), 0);
  double sum = 0;
  std::size_t bars = 0;
  for (std::size_t b = 0; b < bonds.bars(); ++b) {
    if (!bonds.along_chain[b]) continue;
    for (const std::int32_t i : {bonds.bi[b], bonds.bj[b]}) {
      length[static_cast<std::size_t>(i)] += bonds.l0[b];
      ++count[static_cast<std::size_t>(i)];
    }
    sum += bonds.l0[b];
    ++bars;
  }
  WeibullStrength& w = params.strength;
  if (!(w.gauge_length_cm > 0)) w.gauge_length_cm = bars ? sum / static_cast<double>(bars) / yarn_scale : 1.0;
  const std::uint8_t fabric = static_cast<std::uint8_t>(ParticleKind::fabric);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.kind[i] != fabric || count[i] == 0) continue;
    p.strength[i] = w.factor(uniform_variate(seed, i), length[i] / count[i]);
  }
}

void Simulation::initialize() {
  const std::size_t n = particles.size();
  bonds.finalize(n);
  mobile_.assign(n, 0);
  mobile_end_ = fabric_end_ = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mobile_[i] = (!particles.fixed[i] && particles.body[i] < 0) ? 1 : 0;
    if (mobile_[i]) mobile_end_ = i + 1;
    if (particles.kind[i] == static_cast<std::uint8_t>(ParticleKind::fabric)) fabric_end_ = i + 1;
  }
  scratch.resize_particles(n);
  scratch.resize_bars(bonds.bars());
  grain_partial_.assign(3 * grains_of(n), 0.0);
  if (!splits_.kick.held()) {  // (hold_thread_shares holds every split or none)
    const int nt = omp_get_max_threads();
    for (const auto& [loop, split] : named_splits(*this)) split->reset(nt);
  }
  ForceScratch::ContactTypeIndex type_index;
  for (std::size_t i = 0; i < n; ++i) {
    scratch.reach[i] = std::max({particles.ax[i], particles.ay[i], particles.az[i]});
    // What the contact passes read of it, by type (ForceScratch::ContactType).
    const int b = particles.body[i];
    const double inertial_mass = particles.fixed[i] ? 0.0 : (b >= 0 ? bodies[b].mass : particles.mass[i]);
    // Whether the particle turns on its own at its contacts (friction's compliance): free
    // particles do; rigid-body particles turn with their (heavy) body, fixed ones not at all.
    const double turns = (particles.fixed[i] || b >= 0) ? 0.0 : 1.0;
    const ForceScratch::ContactType type{1.0 / (particles.ax[i] * particles.ax[i]),
                                         1.0 / (particles.ay[i] * particles.ay[i]),
                                         1.0 / (particles.az[i] * particles.az[i]),
                                         inertial_mass,
                                         inertial_mass > 0 ? 1.0 / inertial_mass : 0.0,
                                         turns * particles.inv_ix[i],
                                         turns * particles.inv_iy[i],
                                         turns * particles.inv_iz[i],
                                         materials.at(static_cast<std::size_t>(particles.material[i])).friction_stress};
    scratch.contact_type[i] = scratch.intern(type, type_index);
    particles.failure_strain[i] = params.failure.eps_f0;
    particles.temperature[i] = params.initial_temperature;
  }
  for (const auto& b : bodies) {
    if (b.count) direction_ = b.velocity / std::max(norm(b.velocity), 1e-300);
  }
  // Domain for the "particle escaped" check: ten times the initial extent around its centre.
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (std::size_t i = 0; i < n; ++i) {
    const double v[3] = {particles.x[i], particles.y[i], particles.z[i]};
    for (int d = 0; d < 3; ++d) { lo[d] = std::min(lo[d], v[d]); hi[d] = std::max(hi[d], v[d]); }
  }
  domain_center_ = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
  domain_limit_ = 10.0 * std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1.0});

  neighbors.skin = params.skin;
  neighbors.build(particles, bonds, scratch.reach, c_.time);
  scratch.resize_slots(neighbors.slots());
  // The as-woven state is stress free: reference volumes from the initial overlaps (model.md).
  update_angular_velocities(particles, scratch);
  compute_overlaps(particles, neighbors, params.contact, scratch);
  for (std::size_t i = 0; i < n; ++i) {
    particles.vol_ref[i] = particles.vol[i];
    particles.vol_prev[i] = particles.vol[i];
    particles.pressure[i] = 0;
  }
  update_eos_stiffness(particles, materials, scratch);
  init_bar_stiffness(particles, bonds, params.penalty, scratch);
  compute_forces();
  c_.dt = c_.fixed_dt > 0 ? c_.fixed_dt : stable_dt();
  rotational_omega2_max_ = largest_rotational_omega2();
  set_grain_constants();
  initialized_ = true;
}

// Every loop cut by the threads' speeds, by name: ThreadSplit* from a Simulation, const
// ThreadSplit* from a const one.
template <class Self>
auto Simulation::named_splits(Self& self) -> std::vector<std::pair<const char*, decltype(&self.splits_.kick)>> {
  return {{"kick_drift", &self.splits_.kick_drift},       {"damage", &self.splits_.damage},
          {"neighbor_check", &self.neighbors.check_split()}, {"bars", &self.scratch.bar_split},
          {"bar_gather", &self.scratch.bar_gather_split}, {"kick", &self.splits_.kick},
          {"heat", &self.splits_.heat}};
}

std::vector<std::pair<const char*, std::vector<double>>> Simulation::thread_shares() const {
  std::vector<std::pair<const char*, std::vector<double>>> out;
  for (const auto& [loop, split] : named_splits(*this)) out.emplace_back(loop, split->shares());
  return out;
}

void Simulation::hold_thread_shares(const std::vector<double>& shares) {
  for (const auto& [loop, split] : named_splits(*this)) {
    if (shares.empty()) split->release();
    else split->hold(shares);
  }
}

// ---------------------------------------------------------------------------------------------
// Forces.
void Simulation::compute_forces(PhaseClock* clock) {
  auto& p = particles;
  // Rigid bodies' particles turn with their body (friction's contact-point velocities).
  for (const auto& b : bodies) {
    const Vec3 w = b.angular_velocity_world();
#pragma omp parallel for schedule(static)
    for (std::size_t i = b.first; i < b.first + b.count; ++i) {
      scratch.wx[i] = w.x; scratch.wy[i] = w.y; scratch.wz[i] = w.z;
    }
  }
  compute_bar_forces(p, bonds, params.penalty, scratch);  // assigns forces, torques, stiffness
  if (clock) clock->lap(PhaseTimes::bars);
  compute_contact_forces(p, neighbors, params.contact, materials, c_.dt, scratch);
  if (!gripped_.empty()) apply_clamp_grip();
  if (clock) clock->lap(PhaseTimes::contacts);
  // Rigid bodies: sum their particles' forces and torques.
  c_.projectile_contacts = 0;
  for (auto& b : bodies) {
    Vec3 F{}, T{};
    int contacts = 0;
    for (std::size_t i = b.first; i < b.first + b.count; ++i) {
      const Vec3 f{p.fx[i], p.fy[i], p.fz[i]};
      F += f;
      T += cross(p.position(i) - b.position, f) + Vec3{p.tx[i], p.ty[i], p.tz[i]};
      contacts += (f.x != 0 || f.y != 0 || f.z != 0) ? 1 : 0;
    }
    b.force = F;
    b.torque = T;
    c_.projectile_contacts += contacts;
  }
  if (clock) clock->lap(PhaseTimes::bodies);
}

// Heat q into particle i's internal energy (eqs 4.45, 4.48, 5.44); its temperature follows, and
// its pressure at the next compression update.
void Simulation::add_heat(std::size_t i, double q) {
  auto& p = particles;
  scratch.eos_current[i] = 0;
  p.internal_energy[i] += q;
  p.heat[i] += q;
  const Material& m = materials[p.material[i]];
  p.temperature[i] = params.initial_temperature + p.heat[i] / (p.mass[i] * m.specific_heat);
}

// Heat of this step: friction's (from v(n+1), so after the second half kick), then every
// dissipation's heat into the particles' internal energy (eqs 4.45, 4.48, 5.44).
void Simulation::deposit_heat(PhaseClock* clock) {
  auto& p = particles;
  const std::size_t n = p.size();
  // v(n+1) and omega(n+1): after kick(), the particles' own; after kick_into_next(), their copies
  const SlipVelocities v = drift_pending_
                               ? SlipVelocities{scratch.vx_end.data(), scratch.vy_end.data(), scratch.vz_end.data(),
                                                scratch.wx_end.data(), scratch.wy_end.data(), scratch.wz_end.data()}
                               : SlipVelocities{p.vx.data(), p.vy.data(), p.vz.data(), scratch.wx.data(),
                                                scratch.wy.data(), scratch.wz.data()};
  compute_friction_heat(v, c_.dt, scratch);
  if (clock) clock->lap(PhaseTimes::friction_heat);
  // The gather of each particle's friction heat waits on its pair records (the pair and its heat,
  // one cache line, as the record's fields are in the order the gathers read them; two for the
  // one record in eight that straddles a line); the first record of the particle 16 rows on is
  // fetched ahead. (Contact pass 2's gather does without such a fetch: there it does not pay.)
  constexpr std::size_t kAhead = 16;
  // Each thread a contiguous range balanced by the listed pairs (NeighborList::share), not an
  // equal count: a rigid body's particles come last and most take little here (a third of the
  // benchmark patch's particles: the thread that had them would wait for the other).
  // The range's cuts then move by the threads' measured speeds (ThreadSplit, in the same measure
  // of cost). The three sums are summed per grain of particles, then grain by grain.
  const std::size_t grains = grains_of(n);
  if (grain_partial_.size() < 3 * grains) grain_partial_.resize(3 * grains);  // (sized at initialize)
  double* __restrict grain_hd = grain_partial_.data();
  double* __restrict grain_hv = grain_hd + grains;
  double* __restrict grain_hf = grain_hv + grains;
#pragma omp parallel
  {
    const SplitPart part(splits_.heat, n, [&](double f) { return neighbors.split_at(f); });
    for (std::size_t g0 = part.first; g0 < part.last; g0 += ThreadSplit::kGrain) {
      const std::size_t g1 = std::min(g0 + ThreadSplit::kGrain, part.last);
      double damage = 0, viscous = 0, friction_sum = 0;
      for (std::size_t i = g0; i < g1; ++i) {
        if (i + kAhead < n && scratch.pair_count[i + kAhead] > 0) {
          const ForceScratch::PairRecord& r = scratch.pair(neighbors, i + kAhead, 0);
          __builtin_prefetch(&r.i);
          __builtin_prefetch(&r.friction_heat);
        }
        const double friction = scratch.pair_count[i] > 0 ? friction_heat_of(p, neighbors, scratch, i) : 0.0;
        const double q = scratch.heat_damage[i] + scratch.heat_viscous[i] + friction +
                         scratch.heat_conduction[i];  // conducted heat moves between particles (eq 4.47)
        damage += scratch.heat_damage[i];
        viscous += scratch.heat_viscous[i];
        friction_sum += friction;
        if (q != 0) add_heat(i, q);
      }
      const std::size_t g = g0 / ThreadSplit::kGrain;
      grain_hd[g] = damage;
      grain_hv[g] = viscous;
      grain_hf[g] = friction_sum;
    }
  }
  splits_.heat.rebalance();
  c_.dissipated_damage += grain_sum(grain_hd, grains);
  c_.dissipated_viscous += grain_sum(grain_hv, grains);
  c_.dissipated_friction += grain_sum(grain_hf, grains);
  if (clock) clock->lap(PhaseTimes::heat);
}


// Failure (section 4.5): the average strain above the (rate-dependent) failure strain, or the
// temperature above the melt/char temperature, switches damage on; it then grows by 1/n_hat per
// step (eq 4.43).
void Simulation::update_damage() {
  auto& p = particles;
  const std::size_t n = fabric_end_;  // (past it, no fabric: nothing to do)
  const double dt = c_.dt;
  // Each material's melt/char temperature, +inf where melt failure is off, from the current
  // materials and parameters (both may be changed between steps; no allocation once sized).
  melt_temperature_.resize(materials.size());
  for (std::size_t k = 0; k < materials.size(); ++k)
    melt_temperature_[k] = params.melt_failure ? materials[k].melt_temperature : std::numeric_limits<double>::infinity();
  const RateDependentFailureStrain failure = params.failure;  // (local copies: loads through a
  const DamageEvolution damage = params.damage;               // reference do not vectorise)
  const std::uint8_t fabric = static_cast<std::uint8_t>(ParticleKind::fabric);
  const std::uint8_t* __restrict kind = p.kind.data();
  const std::int32_t* __restrict material = p.material.data();
  const double* __restrict eps_now = p.avg_strain.data();
  const double* __restrict temperature = p.temperature.data();
  const double* __restrict melt = melt_temperature_.data();
  double* __restrict eps_prev = p.avg_strain_prev.data();
  double* __restrict eps_f = p.failure_strain.data();
  const double* __restrict strength = p.strength.data();  // scatter factor: eq 4.55 scaled per particle
  double* __restrict dmg = p.damage.data();
  double* __restrict increment = scratch.damage_increment.data();
  std::uint8_t* __restrict failing = p.failing.data();
  // Branch-free, so it vectorises: every value is computed and a particle that is not fabric
  // keeps its own.
  // (one range per thread, cut by the threads' speeds: ThreadSplit)
#pragma omp parallel firstprivate(failure, damage)
  {
    const SplitPart part(splits_.damage, n);
#pragma omp simd simdlen(8)
    for (std::size_t i = part.first; i < part.last; ++i) {
      const bool is_fabric = kind[i] == fabric;
      const double eps = eps_now[i];
      const double rate = (eps - eps_prev[i]) / dt;
      eps_prev[i] = is_fabric ? eps : eps_prev[i];
      const double ef = failure.advance(eps_f[i], rate, dt);  // eq 4.55
      eps_f[i] = is_fabric ? ef : eps_f[i];
      // eq 4.41, or the melt/char temperature (melt: +inf where melt failure is off)
      // (bitwise, not short-circuit, operators: no branch)
      const bool fails =
          (failing[i] != 0) | (is_fabric & ((eps > ef * strength[i]) | (temperature[i] >= melt[material[i]])));
      failing[i] = fails ? 1 : 0;
      const bool grows = is_fabric & fails & (dmg[i] < 1.0);
      const double d = damage.advance(dmg[i]);  // eq 4.43
      increment[i] = grows ? d - dmg[i] : 0.0;
      dmg[i] = grows ? d : dmg[i];
    }
  }
  splits_.damage.rebalance();
}

// ---------------------------------------------------------------------------------------------
// Integrator: velocity Verlet for translation, split free-rotor for rotation.
double Simulation::kick(double h) {
  auto& p = particles;
  const std::size_t n = mobile_end_;  // (past it, only fixed or rigid-body particles: the bodies' loop below)
  // Raw restrict pointers: stores to one array cannot alias another, so the compiler keeps the
  // array addresses in registers (the std::vector members could otherwise alias the stores).
  double* __restrict vx = p.vx.data(); double* __restrict vy = p.vy.data(); double* __restrict vz = p.vz.data();
  double* __restrict lx = p.lx.data(); double* __restrict ly = p.ly.data(); double* __restrict lz = p.lz.data();
  double* __restrict wx = scratch.wx.data(); double* __restrict wy = scratch.wy.data();
  double* __restrict wz = scratch.wz.data();
  const double* __restrict fx = p.fx.data(); const double* __restrict fy = p.fy.data(); const double* __restrict fz = p.fz.data();
  const double* __restrict tx = p.tx.data(); const double* __restrict ty = p.ty.data(); const double* __restrict tz = p.tz.data();
  const double* __restrict qw = p.qw.data(); const double* __restrict qx = p.qx.data();
  const double* __restrict qy = p.qy.data(); const double* __restrict qz = p.qz.data();
  const double* __restrict inv_m = p.inv_mass.data();
  const std::uint8_t* __restrict mobile = mobile_.data();
  const double* __restrict m = p.mass.data();
  const double* __restrict stiff = p.stiffness.data(); const double* __restrict rstiff = p.rot_stiffness.data();
  const double* __restrict iix = p.inv_ix.data(); const double* __restrict iiy = p.inv_iy.data();
  const double* __restrict iiz = p.inv_iz.data();
  double ke = 0, wt2 = 0, wr2 = 0;
  // Branch-free so they vectorise: a particle that does not move (fixed, or carried by a rigid
  // body) kicks by 0 and adds nothing to the sums (its scratch.w* are set elsewhere). Each loop
  // takes its part of the stable step's omega^2 (stable_dt) while the particle is at hand.
  // One range of particles per thread, cut by the threads' speeds (ThreadSplit), for both loops;
  // the kinetic energy summed per grain of particles, then grain by grain (the same sum for any
  // cut and any number of threads).
  const std::size_t grains = grains_of(n);
  if (grain_partial_.size() < 3 * grains) grain_partial_.resize(3 * grains);  // (sized at initialize)
  double* __restrict grain_ke = grain_partial_.data();
  if (grain_constants_.size() != grains) set_grain_constants();
  const GrainConstants* like = grain_constants_.data();
#pragma omp parallel reduction(max : wt2, wr2)
  {
    const SplitPart part(splits_.kick, n);
    // Translation (10 arrays; 7 in a grain of like particles, GrainConstants, as kick_into_next):
    const auto translation = [=]<bool kLike>(std::size_t g0, std::size_t g1, const GrainConstants& k)
                                 __attribute__((always_inline)) {
      double sum = 0, w2 = 0;
#pragma omp simd reduction(+ : sum) reduction(max : w2)
      for (std::size_t i = g0; i < g1; ++i) {
        const double on = kLike ? 1.0 : static_cast<double>(mobile[i]);  // mobile is 0 or 1
        const double im = kLike ? k.inv_mass : inv_m[i], mi = kLike ? k.mass : m[i];
        w2 = std::max(w2, on * translational_omega2(stiff[i], im));
        const double a = h * on * im;
        vx[i] += a * fx[i];
        vy[i] += a * fy[i];
        vz[i] += a * fz[i];
        sum += on * mi * (vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]);
      }
      grain_ke[g0 / ThreadSplit::kGrain] = sum;
      return w2;
    };
    // Rotation (18 arrays; 14 in a grain of like particles):
    const auto rotation = [=]<bool kLike>(std::size_t g0, std::size_t g1, const GrainConstants& k)
                              __attribute__((always_inline)) {
      double w2 = 0;
#pragma omp simd reduction(max : w2)
      for (std::size_t i = g0; i < g1; ++i) {
        const double on = kLike ? 1.0 : static_cast<double>(mobile[i]);
        const double ix = kLike ? k.inv_ix : iix[i], iy = kLike ? k.inv_iy : iiy[i], iz = kLike ? k.inv_iz : iiz[i];
        w2 = std::max(w2, on * rotational_omega2(rstiff[i], ix, iy, iz));
        double Lx = lx[i], Ly = ly[i], Lz = lz[i];
        const Vec3 dw = second_half_kick_rotation({qw[i], qx[i], qy[i], qz[i]}, tx[i], ty[i], tz[i], ix, iy, iz, h * on,
                                                  Lx, Ly, Lz);
        lx[i] = Lx; ly[i] = Ly; lz[i] = Lz;
        wx[i] += dw.x;
        wy[i] += dw.y;
        wz[i] += dw.z;
      }
      return w2;
    };
    wt2 = over_grains(part.first, part.last, like, wt2, translation, fold_max);
    wr2 = over_grains(part.first, part.last, like, wr2, rotation, fold_max);
  }
  splits_.kick.rebalance();
  ke = grain_sum(grain_ke, grains);
  const double wmax2 = std::max(wt2, wr2);
  ke += kick_bodies(h, vx, vy, vz, wx, wy, wz);
  translational_kinetic_ = 0.5 * ke;
  return wmax2;
}

double Simulation::kick_bodies(double h, double* __restrict vx, double* __restrict vy, double* __restrict vz,
                               double* __restrict wx, double* __restrict wy, double* __restrict wz) {
  const double* __restrict x = particles.x.data(); const double* __restrict y = particles.y.data();
  const double* __restrict z = particles.z.data();
  double twice_ke = 0;
  for (auto& b : bodies) {
    b.velocity += b.force * (h / b.mass);
    b.angular_momentum += rotate(b.orientation.conj(), b.torque) * h;
    twice_ke += 2.0 * b.kinetic_translational();
    // Its particles move with it: v(n+1) and omega(n+1) for the friction heat (sync_bodies sets
    // them again after the next drift).
    const Vec3 W = b.angular_velocity_world(), V = b.velocity, c = b.position;
    const std::size_t first = b.first, last = b.first + b.count;  // (locals: the loop vectorises)
#pragma omp parallel for simd schedule(static)
    for (std::size_t i = first; i < last; ++i) {
      const Vec3 v = V + cross(W, Vec3{x[i], y[i], z[i]} - c);
      vx[i] = v.x; vy[i] = v.y; vz[i] = v.z;
      wx[i] = W.x; wy[i] = W.y; wz[i] = W.z;
    }
  }
  return twice_ke;
}

double Simulation::largest_omega2() const {
  const auto& p = particles;
  const std::size_t n = mobile_end_;
  const std::uint8_t* __restrict mobile = mobile_.data();
  const double* __restrict inv_m = p.inv_mass.data();
  const double* __restrict stiff = p.stiffness.data();
  double wt2 = 0;
  // (as kick's loop takes it: a particle that does not move adds 0)
#pragma omp parallel for simd schedule(static) reduction(max : wt2)
  for (std::size_t i = 0; i < n; ++i) {
    const double on = static_cast<double>(mobile[i]);
    wt2 = std::max(wt2, on * translational_omega2(stiff[i], inv_m[i]));
  }
  return std::max(wt2, rotational_omega2_max_);
}

double Simulation::largest_rotational_omega2() const {
  const auto& p = particles;
  double wr2 = 0;
  for (std::size_t i = 0; i < mobile_end_; ++i)
    wr2 = std::max(wr2, static_cast<double>(mobile_[i]) *
                            rotational_omega2(p.rot_stiffness[i], p.inv_ix[i], p.inv_iy[i], p.inv_iz[i]));
  return wr2;
}

void Simulation::set_grain_constants() {
  const auto& p = particles;
  const std::size_t n = mobile_end_, grains = grains_of(n);
  grain_constants_.assign(grains, GrainConstants{});
  // (the same bits, not only equal values: -0.0 and 0.0, or NaN payloads, are not alike)
  const auto same = [](double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); };
  for (std::size_t g = 0; g < grains; ++g) {
    const std::size_t i0 = g * ThreadSplit::kGrain, i1 = std::min(n, i0 + ThreadSplit::kGrain);
    GrainConstants k{p.inv_mass[i0], p.mass[i0], p.inv_ix[i0], p.inv_iy[i0], p.inv_iz[i0], true};
    for (std::size_t i = i0; i < i1 && k.uniform; ++i)
      k.uniform = mobile_[i] && !p.fixed[i] && same(p.inv_mass[i], k.inv_mass) && same(p.mass[i], k.mass) &&
                  same(p.inv_ix[i], k.inv_ix) && same(p.inv_iy[i], k.inv_iy) && same(p.inv_iz[i], k.inv_iz);
    grain_constants_[g] = k;
  }
}

// kick(h), then kick_drift(hk, hd) of the next step, in one pass over the particles for
// translation and one for rotation, each value computed as those two compute it (so the numbers
// are the same to the bit); v(n+1) and omega(n+1) go to scratch.v*_end, w*_end for the friction
// heat. Run apart, the two passes would read 49 arrays and write 25 between them; this one reads
// 27 and writes 22, and the omega^2 pass before it reads 3.
void Simulation::kick_into_next(double h, double hk, double hd) {
  auto& p = particles;
  const std::size_t n = mobile_end_;
  double* __restrict x = p.x.data(); double* __restrict y = p.y.data(); double* __restrict z = p.z.data();
  double* __restrict vx = p.vx.data(); double* __restrict vy = p.vy.data(); double* __restrict vz = p.vz.data();
  double* __restrict qw = p.qw.data(); double* __restrict qx = p.qx.data();
  double* __restrict qy = p.qy.data(); double* __restrict qz = p.qz.data();
  double* __restrict lx = p.lx.data(); double* __restrict ly = p.ly.data(); double* __restrict lz = p.lz.data();
  double* __restrict wx = scratch.wx.data(); double* __restrict wy = scratch.wy.data(); double* __restrict wz = scratch.wz.data();
  double* __restrict vx1 = scratch.vx_end.data(); double* __restrict vy1 = scratch.vy_end.data();
  double* __restrict vz1 = scratch.vz_end.data();
  double* __restrict wx1 = scratch.wx_end.data(); double* __restrict wy1 = scratch.wy_end.data();
  double* __restrict wz1 = scratch.wz_end.data();
  const double* __restrict fx = p.fx.data(); const double* __restrict fy = p.fy.data(); const double* __restrict fz = p.fz.data();
  const double* __restrict tx = p.tx.data(); const double* __restrict ty = p.ty.data(); const double* __restrict tz = p.tz.data();
  const double* __restrict inv_m = p.inv_mass.data();
  const double* __restrict m = p.mass.data();
  const double* __restrict iix = p.inv_ix.data(); const double* __restrict iiy = p.inv_iy.data();
  const double* __restrict iiz = p.inv_iz.data();
  const std::uint8_t* __restrict mobile = mobile_.data();
  const std::uint8_t* __restrict fixed = p.fixed.data();
  const std::size_t grains = grains_of(n);
  if (grain_partial_.size() < 3 * grains) grain_partial_.resize(3 * grains);  // (sized at initialize)
  double* __restrict grain_ke = grain_partial_.data();
  if (grain_constants_.size() != grains) set_grain_constants();
  const GrainConstants* like = grain_constants_.data();
  double checksum = 0;
#pragma omp parallel reduction(+ : checksum)
  {
    const SplitPart part(splits_.kick, n);
    // Translation (15 arrays; 12 in a grain of like particles, GrainConstants):
    const auto translation = [=]<bool kLike>(std::size_t g0, std::size_t g1, const GrainConstants& k)
                                 __attribute__((always_inline)) {
      double sum = 0, cs = 0;
#pragma omp simd reduction(+ : sum, cs)
      for (std::size_t i = g0; i < g1; ++i) {
        const double on = kLike ? 1.0 : static_cast<double>(mobile[i]);  // mobile is 0 or 1
        const double im = kLike ? k.inv_mass : inv_m[i], mi = kLike ? k.mass : m[i];
        // kick: v(n+1)
        const double a = h * on * im;
        const double ux = vx[i] + a * fx[i], uy = vy[i] + a * fy[i], uz = vz[i] + a * fz[i];
        vx1[i] = ux; vy1[i] = uy; vz1[i] = uz;
        sum += on * mi * (ux * ux + uy * uy + uz * uz);
        // the next step's kick_drift: v(n+3/2), x(n+2)
        const double an = hk * on * im;
        const double nx = ux + an * fx[i], ny = uy + an * fy[i], nz = uz + an * fz[i];
        vx[i] = nx; vy[i] = ny; vz[i] = nz;
        const double hi = hd * on;
        x[i] += hi * nx;
        y[i] += hi * ny;
        z[i] += hi * nz;
        cs += x[i] + y[i] + z[i];
      }
      grain_ke[g0 / ThreadSplit::kGrain] = sum;
      return cs;
    };
    // Rotation (21 arrays; 16 in a grain of like particles):
    const auto rotation = [=]<bool kLike>(std::size_t g0, std::size_t g1, const GrainConstants& k)
                              __attribute__((always_inline)) {
      double cs = 0;
#pragma omp simd reduction(+ : cs)
      for (std::size_t i = g0; i < g1; ++i) {
        const double on = kLike ? 1.0 : static_cast<double>(mobile[i]);
        const double ix = kLike ? k.inv_ix : iix[i], iy = kLike ? k.inv_iy : iiy[i], iz = kLike ? k.inv_iz : iiz[i];
        // kick: L(n+1), omega(n+1)
        double Lx = lx[i], Ly = ly[i], Lz = lz[i];
        const Vec3 dw = second_half_kick_rotation({qw[i], qx[i], qy[i], qz[i]}, tx[i], ty[i], tz[i], ix, iy, iz, h * on,
                                                  Lx, Ly, Lz);
        wx1[i] = wx[i] + dw.x;
        wy1[i] = wy[i] + dw.y;
        wz1[i] = wz[i] + dw.z;
        // the next step's kick_drift: L(n+3/2), q(n+2), and the world angular velocity there
        double qw_ = qw[i], qx_ = qx[i], qy_ = qy[i], qz_ = qz[i], owx, owy, owz;
        cs += half_kick_and_turn(qw_, qx_, qy_, qz_, Lx, Ly, Lz, tx[i], ty[i], tz[i], ix, iy, iz, hk * on, hd * on,
                                 kLike ? false : fixed[i] != 0, owx, owy, owz);
        qw[i] = qw_; qx[i] = qx_; qy[i] = qy_; qz[i] = qz_;
        lx[i] = Lx; ly[i] = Ly; lz[i] = Lz;
        wx[i] = owx; wy[i] = owy; wz[i] = owz;
      }
      return cs;
    };
    checksum = over_grains(part.first, part.last, like, checksum, translation, fold_sum);
    checksum = over_grains(part.first, part.last, like, checksum, rotation, fold_sum);
  }
  splits_.kick.rebalance();
  double ke = grain_sum(grain_ke, grains);
  // The bodies' second half kick, their particles' v(n+1) and omega(n+1) aside (as kick() sets
  // them); their next half kick and drift wait for the next step (kick_drift_bodies).
  ke += kick_bodies(h, vx1, vy1, vz1, wx1, wy1, wz1);
  translational_kinetic_ = 0.5 * ke;
  pending_checksum_ = checksum;
}

// The first half kick and the drift, fused in one pass over the particles for translation and
// one for rotation (velocity Verlet's v(n+1/2) = v(n) + hk F/m, then x(n+1) = x(n) + hd v(n+1/2);
// L(n+1/2) = L(n) + hk R^T tau, then the free-rotor update of q with L(n+1/2)). Branch-free so
// the loops vectorise: a particle that does not move (fixed, or carried by a rigid body) kicks,
// drifts and turns by 0, which leaves it exactly where it is.
void Simulation::kick_drift(double hk, double hd) {
  auto& p = particles;
  // Past mobile_end_ only fixed or rigid-body particles, which would kick, drift and turn by 0:
  // sync_bodies places the bodies' particles, and compute_forces sets their angular velocities.
  const std::size_t n = mobile_end_;
  double* __restrict x = p.x.data(); double* __restrict y = p.y.data(); double* __restrict z = p.z.data();
  double* __restrict vx = p.vx.data(); double* __restrict vy = p.vy.data(); double* __restrict vz = p.vz.data();
  double* __restrict qw = p.qw.data(); double* __restrict qx = p.qx.data();
  double* __restrict qy = p.qy.data(); double* __restrict qz = p.qz.data();
  double* __restrict lx = p.lx.data(); double* __restrict ly = p.ly.data(); double* __restrict lz = p.lz.data();
  const double* __restrict fx = p.fx.data(); const double* __restrict fy = p.fy.data(); const double* __restrict fz = p.fz.data();
  const double* __restrict tx = p.tx.data(); const double* __restrict ty = p.ty.data(); const double* __restrict tz = p.tz.data();
  const double* __restrict inv_m = p.inv_mass.data();
  const double* __restrict iix = p.inv_ix.data(); const double* __restrict iiy = p.inv_iy.data();
  const double* __restrict iiz = p.inv_iz.data();
  const std::uint8_t* __restrict mobile = mobile_.data();
  const std::uint8_t* __restrict fixed = p.fixed.data();
  double* __restrict wx = scratch.wx.data(); double* __restrict wy = scratch.wy.data(); double* __restrict wz = scratch.wz.data();
  double checksum = 0;  // NaN or infinity anywhere in the new positions or momenta shows here
  // One range of particles per thread, cut by the threads' speeds (ThreadSplit), for both loops
  // (a thread goes from the one to the other without waiting).
  if (grain_constants_.size() != grains_of(n)) set_grain_constants();
  const GrainConstants* like = grain_constants_.data();
#pragma omp parallel reduction(+ : checksum)
  {
    const SplitPart part(splits_.kick_drift, n);
    // Translation (11 arrays; 9 in a grain of like particles, GrainConstants, as kick_into_next):
    const auto translation = [=]<bool kLike>(std::size_t g0, std::size_t g1, const GrainConstants& k)
                                 __attribute__((always_inline)) {
      double cs = 0;
#pragma omp simd reduction(+ : cs)
      for (std::size_t i = g0; i < g1; ++i) {
        const double on = kLike ? 1.0 : static_cast<double>(mobile[i]);  // mobile is 0 or 1
        const double a = hk * on * (kLike ? k.inv_mass : inv_m[i]);
        vx[i] += a * fx[i];
        vy[i] += a * fy[i];
        vz[i] += a * fz[i];
        const double hi = hd * on;
        x[i] += hi * vx[i];
        y[i] += hi * vy[i];
        z[i] += hi * vz[i];
        cs += x[i] + y[i] + z[i];
      }
      return cs;
    };
    // Rotation (17 arrays; 12 in a grain of like particles), and with the new orientation at
    // hand, the world angular velocities (body particles get their body's in compute_forces):
    const auto rotation = [=]<bool kLike>(std::size_t g0, std::size_t g1, const GrainConstants& k)
                              __attribute__((always_inline)) {
      double cs = 0;
#pragma omp simd reduction(+ : cs)
      for (std::size_t i = g0; i < g1; ++i) {
        const double on = kLike ? 1.0 : static_cast<double>(mobile[i]);
        const double ix = kLike ? k.inv_ix : iix[i], iy = kLike ? k.inv_iy : iiy[i], iz = kLike ? k.inv_iz : iiz[i];
        double qw_ = qw[i], qx_ = qx[i], qy_ = qy[i], qz_ = qz[i], Lx = lx[i], Ly = ly[i], Lz = lz[i], owx, owy, owz;
        cs += half_kick_and_turn(qw_, qx_, qy_, qz_, Lx, Ly, Lz, tx[i], ty[i], tz[i], ix, iy, iz, hk * on, hd * on,
                                 kLike ? false : fixed[i] != 0, owx, owy, owz);
        qw[i] = qw_; qx[i] = qx_; qy[i] = qy_; qz[i] = qz_;
        lx[i] = Lx; ly[i] = Ly; lz[i] = Lz;
        wx[i] = owx; wy[i] = owy; wz[i] = owz;
      }
      return cs;
    };
    checksum = over_grains(part.first, part.last, like, checksum, translation, fold_sum);
    checksum = over_grains(part.first, part.last, like, checksum, rotation, fold_sum);
  }
  splits_.kick_drift.rebalance();
  kick_drift_bodies(hk, hd, checksum);
}

void Simulation::kick_drift_bodies(double hk, double hd, double checksum) {
  for (auto& b : bodies) {
    b.velocity += b.force * (hk / b.mass);
    b.angular_momentum += rotate(b.orientation.conj(), b.torque) * hk;
    b.position += b.velocity * hd;
    const Vec3 invI{1.0 / b.inertia.x, 1.0 / b.inertia.y, 1.0 / b.inertia.z};
    rotate_free(b.orientation, b.angular_momentum, invI, hd);
    checksum += b.position.x + b.position.y + b.position.z;
  }
  state_finite_ = std::isfinite(checksum);
  sync_bodies();
}

void Simulation::sync_bodies() {
  auto& p = particles;
  for (auto& b : bodies) {
    // (local copies and restrict pointers, so the loop vectorises: through b and the vectors the
    // compiler saw possible aliasing)
    const Mat3 R = rotation_matrix(b.orientation);
    const Vec3 w = b.angular_velocity_world(), c = b.position, V = b.velocity;
    const Quat q = b.orientation;
    const Vec3* __restrict off = b.offsets.data();
    double* __restrict x = p.x.data() + b.first; double* __restrict y = p.y.data() + b.first;
    double* __restrict z = p.z.data() + b.first;
    double* __restrict vx = p.vx.data() + b.first; double* __restrict vy = p.vy.data() + b.first;
    double* __restrict vz = p.vz.data() + b.first;
    double* __restrict qw = p.qw.data() + b.first; double* __restrict qx = p.qx.data() + b.first;
    double* __restrict qy = p.qy.data() + b.first; double* __restrict qz = p.qz.data() + b.first;
    const std::size_t count = b.count;
#pragma omp parallel for simd schedule(static)
    for (std::size_t k = 0; k < count; ++k) {
      const Vec3 r = R * off[k];
      const Vec3 v = V + cross(w, r);
      x[k] = c.x + r.x; y[k] = c.y + r.y; z[k] = c.z + r.z;
      vx[k] = v.x; vy[k] = v.y; vz[k] = v.z;
      qw[k] = q.w; qx[k] = q.x; qy[k] = q.y; qz[k] = q.z;
    }
  }
}

// Stable step of explicit integration: omega_i^2 = 2 k_i / m_i (Gershgorin bound for a particle
// and its springs), translational and rotational, times the safety factor.
double Simulation::stable_dt() const {
  const auto& p = particles;
  const std::size_t n = p.size();
  double wmax2 = 0;
#pragma omp parallel for schedule(static) reduction(max : wmax2)
  for (std::size_t i = 0; i < n; ++i) {
    if (!mobile_[i]) continue;
    wmax2 = std::max(wmax2, stable_omega2(p.stiffness[i], p.rot_stiffness[i], p.inv_mass[i], p.inv_ix[i],
                                          p.inv_iy[i], p.inv_iz[i]));
  }
  return step_from_omega2(wmax2);
}

double Simulation::step_from_omega2(double wmax2) const {
  if (!(wmax2 > 0)) return 1e-3;
  return params.time_step_safety * 2.0 / std::sqrt(wmax2);
}

void Simulation::rebuild_neighbors() {
  neighbors.horizon = params.skin_speed_steps * c_.dt;
  neighbors.build(particles, bonds, scratch.reach, c_.time);
  if (scratch.slots() != neighbors.slots()) scratch.resize_slots(neighbors.slots());
}

void Simulation::after_restore() {
  drift_pending_ = false;
  rotational_omega2_max_ = largest_rotational_omega2();
  set_grain_constants();
  std::fill(scratch.eos_current.begin(), scratch.eos_current.end(), 0);
  rebuild_neighbors();
}

void Simulation::recompute() {
  if (drift_pending_) throw std::logic_error("recompute: the last step already did the next one's drift (StepEnd::continues)");
  rotational_omega2_max_ = largest_rotational_omega2();
  set_grain_constants();
  std::fill(scratch.eos_current.begin(), scratch.eos_current.end(), 0);  // the state may have been changed from outside
  rebuild_neighbors();
  update_angular_velocities(particles, scratch);
  compute_overlaps(particles, neighbors, params.contact, scratch, &materials);
  compute_forces();
}

// ---------------------------------------------------------------------------------------------
// The time step (ARCHITECTURE.md "One time step").
void Simulation::step(StepEnd end) {
  const double dt = c_.dt;
  PhaseClock clock(times_);
  if (drift_pending_) {
    // (the free particles' first half kick and drift were done with the last step's second half
    // kick: kick_into_next)
    drift_pending_ = false;
    kick_drift_bodies(0.5 * dt, dt, pending_checksum_);
  } else {
    kick_drift(0.5 * dt, dt);     // v(n+1/2), L(n+1/2); x(n+1), q(n+1); omega at q(n+1); rigid bodies carry their particles
  }
  clock.lap(PhaseTimes::kick_drift_shape);
  update_damage();                // criteria from the last strains, eq 4.41-4.43, 4.55
  clock.lap(PhaseTimes::damage);
  const bool rebuild = neighbors.needs_rebuild(particles, c_.time);
  clock.lap(PhaseTimes::neighbor_check);
  if (rebuild) {
    rebuild_neighbors();
    clock.lap(PhaseTimes::neighbor_build);
  }
  compute_overlaps(particles, neighbors, params.contact, scratch, &materials);  // volumes; dU = -P dV, P = EOS
  clock.lap(PhaseTimes::overlaps_pressures);
  compute_forces(&clock);         // bars, contact, rigid-body sums
  // The next step's dt first where this step ends with its first half kick and drift (the same
  // largest omega^2 as kick() finds; a dt that collapsed is left to the plain path's check).
  const double estimate = end == StepEnd::continues && c_.fixed_dt <= 0 ? step_from_omega2(largest_omega2()) : 0.0;
  if (end == StepEnd::continues && (c_.fixed_dt > 0 || (estimate > 0 && std::isfinite(estimate)))) {
    const double next = c_.fixed_dt > 0 ? c_.dt : std::min(estimate, c_.dt * params.max_dt_growth);
    kick_into_next(0.5 * dt, 0.5 * next, next);  // v(n+1) aside; v(n+3/2), L(n+3/2); x(n+2), q(n+2)
    drift_pending_ = true;
    clock.lap(PhaseTimes::kick_time_step);
    deposit_heat(&clock);         // friction heat from v(n+1); all heat into the particles
    c_.time += dt;
    ++c_.steps;
    c_.dt = next;
    return;
  }
  const double omega2 = kick(0.5 * dt);  // v(n+1), and the largest omega^2 for the next step
  clock.lap(PhaseTimes::kick_time_step);
  deposit_heat(&clock);           // friction heat from v(n+1); all heat into the particles
  c_.time += dt;
  ++c_.steps;
  if (c_.fixed_dt > 0) return;
  const double next = step_from_omega2(omega2);
  if (!(next > 0) || !std::isfinite(next))
    throw RunFailure(fmt::format("time step collapsed at t = {:.4f} us (estimate {})", c_.time, next));
  c_.dt = std::min(next, c_.dt * params.max_dt_growth);
}

// ---------------------------------------------------------------------------------------------
// Diagnostics.
EnergyLedger Simulation::energy() const {
  const auto& p = particles;
  const std::size_t n = p.size();
  double ke = 0, kr = 0, U = 0, Q = 0;
  const BarEnergies bars = bar_energies(p, bonds, params.penalty);
  double eb = bars.strain;
  const double er = bars.rotational;
  for (const std::int32_t k : gripped_) {  // the friction clamp's springs count as strain
    const std::size_t i = static_cast<std::size_t>(k);
    eb += params.grip.energy(p.x[i], p.y[i], p.z[i], p.grip_x[i], p.grip_y[i], p.z0[i]);
  }
#pragma omp parallel for schedule(static) reduction(+ : ke, kr, U, Q)
  for (std::size_t i = 0; i < n; ++i) {
    U += p.internal_energy[i];
    Q += p.heat[i];
    if (p.fixed[i] || p.body[i] >= 0) continue;
    ke += 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
    kr += 0.5 * (p.lx[i] * p.lx[i] * p.inv_ix[i] + p.ly[i] * p.ly[i] * p.inv_iy[i] + p.lz[i] * p.lz[i] * p.inv_iz[i]);
  }
  EnergyLedger e;
  e.target_kinetic = ke;
  e.target_rotational = kr;
  e.bar_strain = eb;
  e.rotational_strain = er;
  e.internal = U - Q;
  e.dissipated_damage = c_.dissipated_damage;
  e.dissipated_viscous = c_.dissipated_viscous;
  e.dissipated_friction = c_.dissipated_friction;
  for (const auto& b : bodies) {
    e.projectile_kinetic += b.kinetic_translational();
    e.projectile_rotational += b.kinetic_rotational();
  }
  return e;
}

double Simulation::projectile_axial_velocity() const {
  if (bodies.empty()) return 0;
  return dot(bodies[0].velocity, direction_);
}

double Simulation::projectile_nose_depth() const {
  if (bodies.empty()) return 0;
  const auto& b = bodies[0];
  double best = -1e300;
  for (std::size_t i = b.first; i < b.first + b.count; ++i) {
    best = std::max(best, dot(particles.position(i) - Vec3{particles.x0[i], particles.y0[i], particles.z0[i]}, direction_));
  }
  return best;
}

int Simulation::failed_particles() const {
  int c = 0;
  for (std::size_t i = 0; i < particles.size(); ++i) c += particles.damage[i] >= 1.0 ? 1 : 0;
  return c;
}

void Simulation::check_state() const {
  const auto& p = particles;
  const std::size_t n = p.size();
  const long none = std::numeric_limits<long>::max();
  long bad_pos = none, bad = none, far = none;
  // A non-finite position names the particle where the fault arose (its neighbours' velocities
  // may already be contaminated within the same step, their positions not yet).
#pragma omp parallel for schedule(static) reduction(min : bad_pos, bad, far)
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(p.x[i] + p.y[i] + p.z[i])) bad_pos = std::min(bad_pos, static_cast<long>(i));
    const double s = p.vx[i] + p.vy[i] + p.vz[i] + p.internal_energy[i] + p.lx[i] + p.ly[i] + p.lz[i];
    if (!std::isfinite(s)) bad = std::min(bad, static_cast<long>(i));
    const double dx = p.x[i] - domain_center_.x, dy = p.y[i] - domain_center_.y, dz = p.z[i] - domain_center_.z;
    if (dx * dx + dy * dy + dz * dz > domain_limit_ * domain_limit_) far = std::min(far, static_cast<long>(i));
  }
  if (bad_pos != none) bad = bad_pos;
  if (bad == none) bad = -1;
  if (far == none || bad >= 0) far = -1;
  auto describe = [&](long i) {
    return fmt::format("particle {} ({}, layer {}, yarn {}) at ({:.4g}, {:.4g}, {:.4g}) cm, velocity ({:.4g}, {:.4g}, {:.4g}) m/s, "
                       "internal energy {:.4g} J",
                       i, p.kind[i] == 0 ? "fabric" : "projectile", p.layer[i], p.yarn[i], p.x[i], p.y[i], p.z[i],
                       p.vx[i] * units::cm_us_to_m_s, p.vy[i] * units::cm_us_to_m_s, p.vz[i] * units::cm_us_to_m_s,
                       p.internal_energy[i] * units::energy_to_joule);
  };
  if (bad >= 0) throw RunFailure(fmt::format("non-finite state at t = {:.4f} us: {}", c_.time, describe(bad)));
  if (far >= 0)
    throw RunFailure(fmt::format("particle left the domain (more than {:.3g} cm from its centre) at t = {:.4f} us: {}",
                                 domain_limit_, c_.time, describe(far)));
}

}  // namespace weft
