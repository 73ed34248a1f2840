// Contact friction (eqs 5.30-5.42): the law's properties, a block stopping under a Bingham stress
// where the closed form says, the friction heat closing the energy ledger, and Newton's third law
// with friction and spin on a random cluster.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/units.hpp"
#include "materials/friction.hpp"
#include "solver/simulation.hpp"
#include "support/momentum_balance.hpp"

using namespace weft;

namespace {
Quat random_quat(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  return Quat{n(rng), n(rng), n(rng), n(rng)}.normalized();
}
// Relative slip of i against j after one step's impulse f dt on i (and -f dt on j).
Vec3 slip_after(const Vec3& v_t, const Vec3& f, double m_i, double m_j, double dt) {
  const double inv = (m_i > 0 ? 1.0 / m_i : 0.0) + (m_j > 0 ? 1.0 / m_j : 0.0);
  return v_t + f * (dt * inv);
}
}  // namespace

TEST(ContactFriction, ContinuousAtZeroSlipAndCappedAtTauA) {
  ContactFriction law;
  law.coulomb_coefficient = 0.23;
  const double A = 1e-4, p = 0.002, tau0 = 1e-4, m = 6.4e-6, dt = 1e-3;
  const double tau = law.shear_stress(p, tau0);
  EXPECT_NEAR(tau, 0.23 * 0.002 + 1e-4, 1e-18);
  EXPECT_NEAR(law.shear_stress(-0.01, tau0), tau0, 0);  // tension carries no Coulomb stress
  // zero slip: zero force; small slip: linear in the slip (eq 5.33), so f -> 0 continuously
  EXPECT_EQ(norm(law.evaluate(A, p, tau0, {0, 0, 0}, m, m, dt).force), 0.0);
  const double m_eff = 0.5 * m;
  for (double v : {1e-12, 1e-9, 1e-6}) {
    const FrictionResult r = law.evaluate(A, p, tau0, {v, 0, 0}, m, m, dt);
    EXPECT_FALSE(r.sliding);
    EXPECT_NEAR(r.force.x, -m_eff * v / dt, 1e-12 * m_eff * v / dt);
    EXPECT_NEAR(r.power, m_eff * v * v / dt, 1e-12 * m_eff * v * v / dt);
  }
  // above the critical slip v_c = tau A dt / m_eff, the force is tau A against the slip (eq 5.30)
  const double vc = tau * A * dt / m_eff;
  const Vec3 vt{3 * vc, -4 * vc, 0};
  const FrictionResult r = law.evaluate(A, p, tau0, vt, m, m, dt);
  EXPECT_TRUE(r.sliding);
  EXPECT_NEAR(norm(r.force), tau * A, 1e-15 * tau * A);
  EXPECT_NEAR(dot(r.force, vt), -norm(r.force) * norm(vt), 1e-12 * norm(r.force) * norm(vt));
  // continuity across v_c
  const double below = norm(law.evaluate(A, p, tau0, {vc * (1 - 1e-9), 0, 0}, m, m, dt).force);
  const double above = norm(law.evaluate(A, p, tau0, {vc * (1 + 1e-9), 0, 0}, m, m, dt).force);
  EXPECT_NEAR(below, above, 1e-8 * tau * A);
}

TEST(ContactFriction, NeverExceedsTauANeverReversesTheSlipAndIsAntisymmetric) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1), lg(-3, 3);
  ContactFriction law;
  law.coulomb_coefficient = 0.3;
  for (int trial = 0; trial < 2000; ++trial) {
    const double A = 1e-4 * std::pow(10.0, lg(rng)), p = std::abs(0.01 * u(rng)), tau0 = 1e-4 * std::abs(u(rng));
    double m_i = 6e-6 * std::pow(10.0, lg(rng)), m_j = 6e-6 * std::pow(10.0, lg(rng));
    if (trial % 7 == 0) m_j = 0;  // immovable partner
    const double dt = 1e-3 * std::pow(10.0, lg(rng));
    const Vec3 vt = Vec3{u(rng), u(rng), u(rng)} * std::pow(10.0, 2 * lg(rng) - 4);
    const FrictionResult r = law.evaluate(A, p, tau0, vt, m_i, m_j, dt);
    const double tauA = law.shear_stress(p, tau0) * A;
    EXPECT_LE(norm(r.force), tauA * (1 + 1e-14));
    const Vec3 after = slip_after(vt, r.force, m_i, m_j, dt);
    EXPECT_GE(dot(after, vt), -1e-12 * dot(vt, vt)) << "slip reversed, trial " << trial;
    EXPECT_LE(norm(after), norm(vt) * (1 + 1e-12));
    EXPECT_GE(r.power, 0.0);
    // j's view: its slip is -vt, the masses swap; the force is exactly minus i's
    const FrictionResult rj = law.evaluate(A, p, tau0, -vt, m_j, m_i, dt);
    EXPECT_EQ(rj.force.x, -r.force.x);
    EXPECT_EQ(rj.force.y, -r.force.y);
    EXPECT_EQ(rj.force.z, -r.force.z);
  }
  // Why the default stick mass is the pair's effective mass: eq 5.35's min(m_i, m_j) turns the
  // slip of two equal particles exactly around in one step.
  ContactFriction literal = law;
  literal.stick = StickMass::minimum;
  const Vec3 vt{1e-6, 0, 0};
  const FrictionResult r = literal.evaluate(1.0, 0.0, 1.0, vt, 1e-5, 1e-5, 1e-3);
  EXPECT_NEAR(slip_after(vt, r.force, 1e-5, 1e-5, 1e-3).x, -1e-6, 1e-18);
}

namespace {
// A particle (radius r, mass m) resting stress-free on a large fixed sphere (radius R), sliding
// along x at v0 under a Bingham yield stress tau0 on the contact (no Coulomb part, no viscosity).
struct Slider {
  Simulation sim;
  double m = 6.4e-6, r = 0.01, R = 1.0, delta = 0.002, v0 = 1e-3, tau0 = 1e-4, dt = 5e-4;
  FrictionLaw law = FrictionLaw::coulomb;
  void build(bool spin) {
    Material mat = kevlar_km2();
    mat.friction_stress = tau0;
    sim.materials = {mat};
    sim.params.contact.damping_ratio = 0;
    sim.params.contact.friction.law = law;
    sim.params.contact.friction.coulomb_coefficient = 0;
    sim.params.skin = 0.02;
    ParticleInit big;
    big.semi_axes = {R, R, R};
    big.mass = 1.0;
    big.fixed = true;
    sim.particles.add(big);
    ParticleInit small;
    small.position = {0, 0, R + r - delta};
    small.semi_axes = {r, r, r};
    small.mass = m;
    small.velocity = {v0, 0, 0};
    sim.particles.add(small);
    if (!spin) sim.particles.inv_ix[1] = sim.particles.inv_iy[1] = sim.particles.inv_iz[1] = 0;
    sim.set_fixed_dt(dt);
    sim.initialize();  // stress free: the initial overlap is the reference
  }
  double kinetic() const {
    const EnergyLedger e = sim.energy();
    return e.target_kinetic + e.target_rotational;
  }
};
}  // namespace

TEST(ContactFriction, BlockStopsWhereTheClosedFormSays) {
  Slider s;
  s.build(false);
  ASSERT_EQ(s.sim.scratch.pair_count[1], 1);
  ASSERT_GT(s.sim.scratch.pair(s.sim.neighbors, 1, 0).ov, 0);
  const double A = s.sim.scratch.pair(s.sim.neighbors, 1, 0).area;
  const double F = s.tau0 * A;                                   // eq 5.30, constant
  const double expected = s.m * s.v0 * s.v0 / (2.0 * F);         // v0^2 m / (2 F)
  const double T = s.m * s.v0 / F;                               // stopping time
  ASSERT_GT(T / s.dt, 200);                                      // resolved in time
  const double x0 = s.sim.particles.x[1];
  int steps = 0;
  while (s.sim.particles.vx[1] > 1e-6 * s.v0 && steps < 20000) {  // (the unresisted normal part stays)
    s.sim.step();
    ++steps;
  }
  const double travelled = s.sim.particles.x[1] - x0;
  EXPECT_NEAR(travelled, expected, 0.01 * expected);
  EXPECT_NEAR(steps * s.dt, T, 0.01 * T);
  // it stays stopped (the stick regime holds it)
  for (int k = 0; k < 200; ++k) s.sim.step();
  EXPECT_NEAR(s.sim.particles.x[1] - x0, expected, 0.01 * expected);
  EXPECT_LT(std::abs(s.sim.particles.vx[1]), 1e-6 * s.v0);
}

TEST(ContactFriction, DissipationAppearsAsHeatAndClosesTheLedger) {
  // With spin free, friction slows the slide and spins the particle up until it rolls; the
  // kinetic energy lost (translation + rotation) is the friction heat.
  Slider s;
  s.build(true);
  const double K0 = s.kinetic();
  for (int k = 0; k < 3000; ++k) s.sim.step();
  const EnergyLedger e = s.sim.energy();
  const double lost = K0 - s.kinetic();
  ASSERT_GT(lost, 0.2 * K0);  // a sphere that starts rolling keeps 5/7 of its energy
  EXPECT_GT(e.dissipated_friction, 0);
  EXPECT_NEAR(e.dissipated_friction, lost, 0.01 * lost);
  EXPECT_NEAR(e.dissipated_friction, e.dissipated(), 1e-18);
  // the heat sits in the sliding particle's internal energy (the fixed sphere takes none)
  EXPECT_NEAR(s.sim.particles.heat[1], e.dissipated_friction, 1e-15 * e.dissipated_friction);
  EXPECT_EQ(s.sim.particles.heat[0], 0.0);
  EXPECT_GT(s.sim.particles.temperature[1], 293.0);
  // Rolling: the contact point (the plane of the lens circle, a lever l below the centre) is at
  // rest, v = omega l, and angular momentum about it gives v / v0 = 1 / (1 + I / (m l^2)).
  const double d = s.R + s.r - s.delta;
  const double l = (d * d + s.r * s.r - s.R * s.R) / (2 * d);
  const double w = s.sim.scratch.wy[1];
  EXPECT_NEAR(s.sim.particles.vx[1], w * l, 2e-3 * s.v0);
  EXPECT_NEAR(s.sim.particles.vx[1] / s.v0, 1.0 / (1.0 + 0.4 * s.r * s.r / (l * l)), 0.01);
}

namespace {
// A compressed cluster as in test_forces.cpp's ClusterTest, now moving and spinning, with Coulomb
// friction and a Bingham stress on every contact.
struct Cluster {
  Simulation sim;
  void build(double mu_f, double tau0, bool fix_first = false, FrictionLaw law = FrictionLaw::coulomb) {
    Material m = kevlar_km2();
    m.friction_stress = tau0;
    sim.materials = {m};
    sim.params.contact.damping_ratio = 0;
    sim.params.contact.friction.law = law;
    sim.params.contact.friction.coulomb_coefficient = mu_f;
    sim.params.penalty.kappa = 0.3;
    sim.params.skin = 0.02;
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1, 1);
    const int n = 7;
    for (int i = 0; i < n; ++i) {
      ParticleInit pi;
      pi.position = {0.012 * i + 0.002 * u(rng), 0.006 * u(rng), 0.006 * u(rng)};
      pi.orientation = random_quat(rng);
      pi.semi_axes = {0.0095, 0.0085, 0.0071};
      pi.mass = 6.4e-6;
      pi.velocity = {0.002 * u(rng), 0.002 * u(rng), 0.002 * u(rng)};
      pi.fixed = fix_first && i == 0;
      sim.particles.add(pi);
    }
    sim.set_fixed_dt(2e-4);
    sim.initialize();
    for (int i = 0; i + 2 < n; i += 2) {
      const double l = norm(sim.particles.position(i + 2) - sim.particles.position(i));
      sim.bonds.add(i, i + 2, 0.8 * l, 4.4e-6, 0.64, 0.2574);
    }
    sim.initialize();
    for (std::size_t i = 0; i < sim.particles.size(); ++i) {
      sim.particles.x[i] = 0.036 + 0.88 * (sim.particles.x[i] - 0.036);
      sim.particles.y[i] *= 0.88;
      if (!sim.particles.fixed[i]) {  // spin: body-frame angular momentum
        sim.particles.lx[i] = 3e-10 * u(rng);
        sim.particles.ly[i] = 3e-10 * u(rng);
        sim.particles.lz[i] = 3e-10 * u(rng);
      }
    }
    sim.recompute();
  }
};
}  // namespace

TEST(ContactFriction, NewtonsThirdLawHoldsWithFrictionOnARandomCluster) {
  Cluster c;
  c.build(0.3, 2e-3);
  const auto& p = c.sim.particles;
  int sliding = 0;  // friction acts here: pairs that carry a friction force
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int m = 0; m < c.sim.scratch.pair_count[i]; ++m)
      if (const auto& r = c.sim.scratch.pair(c.sim.neighbors, i, m); r.i == static_cast<std::int32_t>(i) && (r.frx != 0 || r.fry != 0 || r.frz != 0)) ++sliding;
  ASSERT_GT(sliding, 0);
  const test::MomentumBalance b = test::momentum_balance(p);
  EXPECT_LT(norm(b.force), b.kForceBound * b.largest_force);
  EXPECT_LT(norm(b.moment), b.kMomentBound * b.moment_scale);
  // and friction changed the forces (the test is not passed by friction doing nothing)
  Cluster none;
  none.build(0.0, 0.0);
  double diff = 0;
  for (std::size_t i = 1; i < p.size(); ++i)
    diff = std::max(diff, norm(Vec3{p.fx[i] - none.sim.particles.fx[i], p.fy[i] - none.sim.particles.fy[i],
                                    p.fz[i] - none.sim.particles.fz[i]}));
  EXPECT_GT(diff, 1e-3 * b.largest_force);
}

TEST(ContactFriction, EnergyIsConservedWithCoulombFrictionInAMovingCluster) {
  // The compressed cluster springs apart, spinning and sliding under Coulomb friction (one
  // particle fixed): kinetic + strain + internal + dissipated stays constant.
  Cluster c;
  c.build(0.3, 0.0, true);
  const double E0 = c.sim.energy().total();
  const double Q0 = c.sim.energy().dissipated_friction;
  for (int k = 0; k < 1500; ++k) c.sim.step();
  const EnergyLedger e = c.sim.energy();
  EXPECT_GT(e.dissipated_friction - Q0, 1e-3 * E0);
  EXPECT_NEAR(e.total(), E0, 2e-3 * E0);
}

// Two equal free spheres (radius r, mass m) touching along x with overlap delta, stress free,
// sliding past each other along y at +-v0, not yet turning; a Bingham yield stress far above the
// stick force (no Coulomb part, no viscosity).
struct SlidingSpheres {
  Simulation sim;
  double r = 0.01, delta = 0.002, v0 = 1e-3, m = 6.4e-6, dt = 5e-4;
  double tau = 1.0;        // Mbar: the cap tau A is far above the stick force
  double mass_ratio = 1;   // of the second sphere to the first
  FrictionLaw law = FrictionLaw::coulomb;
  void build(StickMass rule = StickMass::effective) {
    Material mat = kevlar_km2();
    mat.friction_stress = tau;
    sim.materials = {mat};
    sim.params.contact.damping_ratio = 0;
    sim.params.contact.friction.law = law;
    sim.params.contact.friction.coulomb_coefficient = 0;
    sim.params.contact.friction.stick = rule;
    sim.params.skin = 0.02;
    for (int k = 0; k < 2; ++k) {
      ParticleInit pi;
      pi.position = {k * (2 * r - delta), 0, 0};
      pi.semi_axes = {r, r, r};
      pi.mass = k == 0 ? m : m * mass_ratio;
      pi.velocity = {0, k == 0 ? v0 : -v0, 0};
      sim.particles.add(pi);
    }
    sim.set_fixed_dt(dt);
    sim.initialize();  // stress free: the initial overlap is the reference
  }
};

// The stick impulse uses the pair's full compliance: both particles' translation and rotation
// (compute_contact_forces, K). Two equal free spheres touching along x slide past each other
// along y, slowly enough to stick: the contact-point slip must fall towards zero without turning
// round. Leaving out one particle's rotational compliance (K = 4.5/m instead of 7/m) makes the
// impulse 1.56 times too large and the slip rings, changing sign every step.
TEST(ContactFriction, StickImpulseUsesBothParticlesRotationalCompliance) {
  SlidingSpheres c;
  c.build();
  const Simulation& sim = c.sim;
  const double r = c.r, delta = c.delta, v0 = c.v0;
  const auto& p = sim.particles;
  auto slip = [&] {  // of particle 0 relative to 1 at the contact point (midway), along y
    Vec3 w[2];
    for (int k = 0; k < 2; ++k)
      w[k] = world_angular_velocity(p.orientation(k), {p.lx[k], p.ly[k], p.lz[k]}, {p.inv_ix[k], p.inv_iy[k], p.inv_iz[k]});
    const Vec3 rc0{0.5 * (2 * r - delta), 0, 0}, rc1 = rc0 * -1.0;
    return (p.velocity(0) + cross(w[0], rc0) - p.velocity(1) - cross(w[1], rc1)).y;
  };
  const double s0 = slip();
  ASSERT_NEAR(s0, 2 * v0, 1e-15);
  // The first step takes half of the first force's impulse (velocity Verlet); from the second on,
  // the exact compliance holds the contact point: the slip stays at zero to rounding (measured
  // below 1e-7 s0), where an impulse 1.56 times too large would leave -0.03 s0, then +0.016 s0...
  for (int step = 0; step < 10; ++step) {
    c.sim.step();
    const double s = slip();
    if (step == 0) {
      EXPECT_GT(s, 0.0);
      EXPECT_LT(s, s0);
    } else {
      EXPECT_LT(std::abs(s), 1e-5 * s0) << "step " << step;
    }
  }
}

// The friction force of contact pass 2, for both stick rules (each runs its own instance of the
// vectorised loop): two equal free spheres touching along x slide along y at 2 v0, not yet
// turning; the cap tau A is far above, so the force is the stick force m_stick |v_t| / dt, with
// m_stick the pair's effective mass for sliding, 1 / (2/m + 2 l^2 / I) (translation and rotation
// of both, lever l from each centre to the contact point, I = 2/5 m r^2), or min(m_i, m_j) = m.
TEST(ContactFriction, PassTwoGivesTheStickForceOfEitherRule) {
  for (const StickMass rule : {StickMass::effective, StickMass::minimum}) {
    SlidingSpheres c;
    c.build(rule);
    const Simulation& sim = c.sim;
    const double r = c.r, delta = c.delta, v0 = c.v0, m = c.m, dt = c.dt;
    ASSERT_EQ(sim.scratch.touching_pairs(), 1u);
    const auto& rec = sim.scratch.pair(sim.neighbors, 0, 0);
    const double lever = r - 0.5 * delta, inertia = 0.4 * m * r * r;
    const double m_stick = rule == StickMass::minimum ? m : 1.0 / (2.0 / m + 2.0 * lever * lever / inertia);
    const double expected = m_stick * 2 * v0 / dt;
    EXPECT_NEAR(rec.fry, -expected, 1e-6 * expected) << static_cast<int>(rule);  // against i's slip (+y)
    EXPECT_EQ(rec.frx, 0.0f);
    EXPECT_LT(std::abs(rec.frz), 1e-6 * expected);
  }
}

namespace {
// Contact pass 2 stages the particles' type constants per pair only in a block that joins more
// than one pair of types (compute_contact_forces). Particle 0 (radius r) touches particle 1 along
// +x and particle 2 along -x, both records in its row, so in one block; each pair's friction must
// be the same, to the bit, as in a block that joins only its own pair of types: the same pair
// beside a partner of the other's type. At set-up every pressure is zero, so a pair's force is its
// friction alone (no viscosity), which reads only the pair's own inputs and the contact counts
// (2 for particle 0 in every system).
struct ThreeSpheres {
  Simulation sim;
  double r = 0.01, delta = 0.002, v0 = 1e-3;
  // the radius of the +x and of the -x partner
  void build(double r_plus, double r_minus) {
    Material mat = kevlar_km2();
    mat.friction_stress = 1.0;  // Mbar: the stick force, far below the cap tau A
    sim.materials = {mat};
    sim.params.contact.damping_ratio = 0;
    sim.params.contact.friction.coulomb_coefficient = 0;
    sim.params.skin = 0.02;
    const double radius[3] = {r, r_plus, r_minus};
    const double x[3] = {0, r + r_plus - delta, -(r + r_minus - delta)};
    const double vy[3] = {v0, -v0, -2 * v0};
    for (int k = 0; k < 3; ++k) {
      ParticleInit pi;
      pi.position = {x[k], 0, 0};
      pi.semi_axes = {radius[k], radius[k], radius[k]};
      pi.mass = 6.4e-6 * std::pow(radius[k] / r, 3);
      pi.velocity = {0, vy[k], 0};
      sim.particles.add(pi);
    }
    sim.set_fixed_dt(5e-4);
    sim.initialize();
  }
  const ForceScratch::PairRecord& pair_with(int j) const {
    for (int m = 0; m < sim.scratch.pair_count[0]; ++m) {
      const auto& rec = sim.scratch.pair(sim.neighbors, 0, m);
      if (rec.partner(0) == j) return rec;
    }
    ADD_FAILURE() << "no record of the pair (0, " << j << ")";
    return sim.scratch.pair(sim.neighbors, 0, 0);
  }
};

void expect_same_friction(const ForceScratch::PairRecord& a, const ForceScratch::PairRecord& b, const char* what) {
  EXPECT_NE(a.fry, 0.0f) << what;  // (it slides: there is a friction force to compare)
  EXPECT_EQ(a.frx, b.frx) << what; EXPECT_EQ(a.fry, b.fry) << what; EXPECT_EQ(a.frz, b.frz) << what;
  EXPECT_EQ(a.fx, b.fx) << what; EXPECT_EQ(a.fy, b.fy) << what; EXPECT_EQ(a.fz, b.fz) << what;
  EXPECT_EQ(a.tix, b.tix) << what; EXPECT_EQ(a.tiy, b.tiy) << what; EXPECT_EQ(a.tiz, b.tiz) << what;
  EXPECT_EQ(a.tjx, b.tjx) << what; EXPECT_EQ(a.tjy, b.tjy) << what; EXPECT_EQ(a.tjz, b.tjz) << what;
}
}  // namespace

TEST(ContactFriction, ABlockOfMixedParticleTypesGivesEachPairWhatABlockOfItsOwnTypesGives) {
  const double r = 0.01, big = 0.013;
  ThreeSpheres mixed, same_plus, same_minus;
  mixed.build(r, big);       // (0, 1): two of one type; (0, 2): one of another: one mixed block
  same_plus.build(r, r);     // (0, 1) beside a partner of its own type: a block of one pair of types
  same_minus.build(big, big);  // (0, 2) beside a partner of the same other type
  for (const ThreeSpheres* s : {&mixed, &same_plus, &same_minus}) {
    ASSERT_EQ(s->sim.scratch.touching_pairs(), 2u);
    ASSERT_EQ(s->sim.scratch.contacts[0], 2);
  }
  expect_same_friction(mixed.pair_with(1), same_plus.pair_with(1), "the pair of one type");
  expect_same_friction(mixed.pair_with(2), same_minus.pair_with(2), "the pair of two types");
  // and the two types do differ where the friction reads them (the compliance of the stick)
  EXPECT_NE(mixed.pair_with(1).fry, mixed.pair_with(2).fry);
}

// The reference law (FrictionLaw::reference, eqs 5.30-5.40 as printed) against its closed forms:
// the nominal area of eq 5.31, the means of eqs 5.36-5.37, the centres' tangential velocity of
// eqs 5.38-5.40; tau A above the critical slip, min(m_i, m_j) v_t / dt below it, against the slip,
// continuous at v_c, and exactly minus itself from j's side.
TEST(ReferenceFriction, TheLawsPartsAreThePrintedOnes) {
  const double h = 0.0095, pi = units::pi;
  EXPECT_NEAR(ContactFriction::nominal_area(h, 6), pi * h * h / 3.0, 1e-20);  // eq 5.31, N = 6
  EXPECT_NEAR(ContactFriction::nominal_area(h, 2), pi * h * h, 1e-20);
  EXPECT_NEAR(ContactFriction::nominal_area(h, 1), pi * h * h, 1e-20);  // N at least 2
  EXPECT_EQ(ContactFriction::pair_mean(2.0, 4.0), 3.0);
  // eqs 5.38-5.40: the normal part removed along the line of centres, whatever its length
  const Vec3 v{0.3, -0.2, 0.5}, d{0.01, 0.004, -0.002};
  const Vec3 vt = ContactFriction::centre_slip(v, d);
  EXPECT_NEAR(dot(vt, d), 0.0, 1e-15);
  const Vec3 vn = d * (dot(v, d) / dot(d, d));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(vt[k], v[k] - vn[k], 1e-15);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(ContactFriction::centre_slip(v, d * 3.0)[k], vt[k], 1e-15);  // (any |d|)

  ContactFriction law;
  law.law = FrictionLaw::reference;
  law.stick = StickMass::minimum;
  law.coulomb_coefficient = 0.5;  // (not the reference law's: shear_stress ignores it)
  EXPECT_EQ(law.shear_stress(0.01, 2e-4), 2e-4);
  ContactFriction::Particle a{2e-4, 0.0095, 3, 6.4e-6, {0.001, 0.002, 0}, {0, 0, 0}};
  ContactFriction::Particle b{0.0, 0.0150, 1, 9.0e-6, {0, -0.001, 0.0005}, {0.02, 0, 0.001}};
  const double tau = 1e-4;                                                       // (2e-4 + 0) / 2
  const double A = 0.5 * (pi * a.h * a.h / 1.5 + pi * b.h * b.h);                // N = 3 and 1 (-> 2)
  const Vec3 slip = ContactFriction::centre_slip(a.velocity - b.velocity, a.centre - b.centre);
  const double dt = 1e-3, m_min = 6.4e-6;
  const double vc = ContactFriction::critical_slip(tau, A, m_min, dt);
  EXPECT_NEAR(vc, tau * A * dt / m_min, 1e-20);  // eqs 5.30, 5.32
  ASSERT_GT(norm(slip), vc);  // sliding: tau A against the slip (eq 5.34)
  const FrictionResult r = law.reference(a, b, dt);
  EXPECT_TRUE(r.sliding);
  EXPECT_NEAR(norm(r.force), tau * A, 1e-14 * tau * A);
  EXPECT_NEAR(dot(r.force, slip), -norm(r.force) * norm(slip), 1e-12 * norm(r.force) * norm(slip));
  EXPECT_NEAR(r.power, tau * A * norm(slip), 1e-14 * r.power);  // force times slip (eq 5.44)
  EXPECT_NEAR(ContactFriction::dissipation(r.force, slip, dt), tau * A * norm(slip) * dt, 1e-14 * r.power * dt);
  // j's view: exactly minus i's force (Newton's third law)
  const FrictionResult rj = law.reference(b, a, dt);
  EXPECT_EQ(rj.force.x, -r.force.x);
  EXPECT_EQ(rj.force.y, -r.force.y);
  EXPECT_EQ(rj.force.z, -r.force.z);
  // stick: below v_c, min(m_i, m_j) v_t / dt (eq 5.35)
  ContactFriction::Particle slow = b;
  slow.velocity = a.velocity - slip * (0.3 * vc / norm(slip));  // (b's velocity: a's less 0.3 v_c of slip)
  const Vec3 slip_slow = ContactFriction::centre_slip(a.velocity - slow.velocity, a.centre - slow.centre);
  const FrictionResult s = law.reference(a, slow, dt);
  EXPECT_FALSE(s.sliding);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(s.force[k], -m_min * slip_slow[k] / dt, 1e-12 * m_min * norm(slip_slow) / dt);
  // continuous at v_c
  auto at = [&](double f) {
    ContactFriction::Particle q = b;
    q.velocity = a.velocity - slip * (f * vc / norm(slip));
    return norm(law.reference(a, q, dt).force);
  };
  EXPECT_NEAR(at(1 - 1e-9), at(1 + 1e-9), 1e-8 * tau * A);
}

// Contact pass 2 with the reference law: two free spheres touching along x, sliding along y and
// spinning (about z, which adds slip along y at a contact point but not at the centres): the
// sliding force is tau A with the nominal area (each sphere has one contact: N = 2, A = pi r^2),
// acting at the centres (no torque), and its heat over the step is the force times the centres'
// slip. In the stick regime, with the second sphere three times heavier: min(m) v_t / dt.
TEST(ReferenceFriction, PassTwoSlidesWithTauAAndSticksWithTheSmallerMassAtTheCentres) {
  for (const bool sliding : {true, false}) {
    SlidingSpheres c;
    c.law = FrictionLaw::reference;
    c.mass_ratio = 3;
    const double A = units::pi * c.r * c.r;  // eqs 5.31, 5.37: pi r^2 / (2 / 2), both
    const double stick = c.m * 2 * c.v0 / c.dt;  // min(m_i, m_j) |v_t| / dt
    c.tau = sliding ? 0.01 * stick / A : 100 * stick / A;
    c.build(StickMass::minimum);
    for (int k = 0; k < 2; ++k) c.sim.particles.lz[k] = 1e-12;  // spin about z: 2-5 % more slip at the contact point
    c.sim.recompute();
    const Simulation& sim = c.sim;
    ASSERT_EQ(sim.scratch.touching_pairs(), 1u);
    const auto& rec = sim.scratch.pair(sim.neighbors, 0, 0);
    const double expected = sliding ? c.tau * A : stick;
    EXPECT_NEAR(rec.fry, -expected, 1e-6 * expected) << sliding;  // against i's slip (+y)
    EXPECT_EQ(rec.frx, 0.0f);
    EXPECT_EQ(rec.frz, 0.0f);
    for (const float t : {rec.tix, rec.tiy, rec.tiz, rec.tjx, rec.tjy, rec.tjz}) EXPECT_EQ(t, 0.0f);
    EXPECT_EQ(rec.lev_i, 0.0f);
    EXPECT_EQ(rec.lev_j, 0.0f);
    if (!sliding) continue;
    // the heat (eq 5.44): the force times the centres' slip at v(n+1), the step's mean
    c.sim.step();
    const auto& after = c.sim.scratch.pair(c.sim.neighbors, 0, 0);
    const auto& p = c.sim.particles;
    const Vec3 g = ContactFriction::centre_slip(p.velocity(0) - p.velocity(1), p.position(0) - p.position(1));
    const double f = norm(Vec3{after.frx, after.fry, after.frz});
    EXPECT_NEAR(f, c.tau * A, 1e-6 * c.tau * A);
    EXPECT_NEAR(after.friction_heat, f * norm(g) * c.dt, 1e-6 * f * norm(g) * c.dt);
  }
}

// With three contacts, a particle's nominal area is pi h^2 / (3 / 2) (eq 5.31), and each pair
// takes the mean of its two particles' (eq 5.37): particle 0 touches three smaller ones (two
// beside it, one above), each with no other contact (N = 1, taken as 2), all sliding against it:
// each pair's force is tau (pi r0^2 / 1.5 + pi r^2) / 2.
TEST(ReferenceFriction, EachPairTakesTheMeanOfItsParticlesNominalAreas) {
  Simulation sim;
  const double r0 = 0.01, r = 0.008, delta = 0.002, v0 = 1e-3, tau = 1e-6;
  Material mat = kevlar_km2();
  mat.friction_stress = tau;
  sim.materials = {mat};
  sim.params.contact.damping_ratio = 0;
  sim.params.contact.friction.law = FrictionLaw::reference;
  sim.params.contact.friction.stick = StickMass::minimum;
  sim.params.skin = 0.02;
  const double gap = r0 + r - delta;
  const Vec3 at[4] = {{0, 0, 0}, {gap, 0, 0}, {-gap, 0, 0}, {0, 0, gap}};
  for (int k = 0; k < 4; ++k) {
    ParticleInit pi;
    pi.position = at[k];
    const double rk = k == 0 ? r0 : r;
    pi.semi_axes = {rk, rk, rk};
    pi.mass = 6.4e-6 * std::pow(rk / r0, 3);
    pi.velocity = {0, k == 0 ? v0 : -v0, 0};
    sim.particles.add(pi);
  }
  sim.set_fixed_dt(5e-4);
  sim.initialize();
  ASSERT_EQ(sim.scratch.contacts[0], 3);
  const double A = 0.5 * (units::pi * r0 * r0 / 1.5 + units::pi * r * r);  // N = 3 and 1 (-> 2)
  ASSERT_LT(tau * A, 1e-3 * 6.4e-6 * std::pow(r / r0, 3) * 2 * v0 / 5e-4);  // sliding
  for (int m = 0; m < 3; ++m) {
    const auto& rec = sim.scratch.pair(sim.neighbors, 0, m);
    EXPECT_NEAR(norm(Vec3{rec.frx, rec.fry, rec.frz}), tau * A, 1e-6 * tau * A) << "pair " << m;
    EXPECT_LT(rec.fry * (rec.i == 0 ? 1 : -1), 0.0f);  // against 0's slip (+y)
  }
}

// The block of BlockStopsWhereTheClosedFormSays under the reference law: free to spin, it does
// not roll (the force acts at its centre), it slides to rest on the constant force tau A with A
// the mean nominal area of the two particles, and all its kinetic energy becomes friction heat.
TEST(ReferenceFriction, BlockStopsOnTauAAndItsEnergyBecomesHeat) {
  Slider s;
  s.law = FrictionLaw::reference;
  const double A = 0.5 * (units::pi * s.r * s.r + units::pi * s.R * s.R);  // each has one contact
  const double T_wanted = 0.5;                                               // us: 1000 steps
  s.tau0 = s.m * s.v0 / (T_wanted * A);
  s.build(true);
  const double F = s.tau0 * A;
  const double expected = s.m * s.v0 * s.v0 / (2.0 * F);
  const double K0 = s.kinetic();
  const double x0 = s.sim.particles.x[1];
  int steps = 0;
  while (s.sim.particles.vx[1] > 1e-6 * s.v0 && steps < 20000) {
    s.sim.step();
    ++steps;
  }
  EXPECT_NEAR(s.sim.particles.x[1] - x0, expected, 0.01 * expected);
  EXPECT_NEAR(steps * s.dt, T_wanted, 0.01 * T_wanted);
  for (int k = 0; k < 200; ++k) s.sim.step();  // and stays stopped
  EXPECT_LT(std::abs(s.sim.particles.vx[1]), 1e-6 * s.v0);
  EXPECT_LT(s.kinetic(), 1e-6 * K0);  // no rolling: nothing left
  const EnergyLedger e = s.sim.energy();
  EXPECT_NEAR(e.dissipated_friction, K0, 0.01 * K0);
  EXPECT_NEAR(s.sim.particles.heat[1], e.dissipated_friction, 1e-15 * e.dissipated_friction);
}

// Newton's third law with the reference law on the random spinning cluster: the forces balance,
// and the law exerts no torque (the torques are those of the cluster without friction). (It does
// not conserve angular momentum: each sliding pair's forces, at the two centres, are a couple.)
TEST(ReferenceFriction, NewtonsThirdLawHoldsAndTheLawExertsNoTorque) {
  Cluster c, none;
  c.build(0.0, 2e-3, false, FrictionLaw::reference);
  none.build(0.0, 0.0, false, FrictionLaw::reference);
  const auto& p = c.sim.particles;
  const auto& q = none.sim.particles;
  int sliding = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int m = 0; m < c.sim.scratch.pair_count[i]; ++m)
      if (const auto& r = c.sim.scratch.pair(c.sim.neighbors, i, m); r.i == static_cast<std::int32_t>(i) && (r.frx != 0 || r.fry != 0 || r.frz != 0)) ++sliding;
  ASSERT_GT(sliding, 0);
  Vec3 total{}, total_none{};
  double largest = 0, diff = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    total += Vec3{p.fx[i], p.fy[i], p.fz[i]};
    total_none += Vec3{q.fx[i], q.fy[i], q.fz[i]};
    largest = std::max(largest, norm(Vec3{p.fx[i], p.fy[i], p.fz[i]}));
    diff = std::max(diff, norm(Vec3{p.fx[i] - q.fx[i], p.fy[i] - q.fy[i], p.fz[i] - q.fz[i]}));
    EXPECT_EQ(p.tx[i], q.tx[i]) << i;
    EXPECT_EQ(p.ty[i], q.ty[i]) << i;
    EXPECT_EQ(p.tz[i], q.tz[i]) << i;
  }
  EXPECT_LT(norm(total - total_none), 1e-6 * largest);
  EXPECT_GT(diff, 1e-3 * largest);  // (friction acted)
}
