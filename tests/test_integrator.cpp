// Time integration: free rotation, and energy conservation of small systems.
#include <gtest/gtest.h>

#include <cmath>

#include "solver/simulation.hpp"

using namespace weft;

TEST(FreeRotor, AsymmetricEllipsoidConservesAngularMomentumAndEnergy) {
  // Torque-free asymmetric top spinning near its unstable middle axis: the body-frame motion is
  // far from trivial, yet world angular momentum and kinetic energy are invariants.
  const Vec3 I{2.0, 3.0, 5.0};
  const Vec3 invI{1 / I.x, 1 / I.y, 1 / I.z};
  Quat q = Quat::from_axis_angle({0.3, 0.2, 0.9}, 0.7);
  Vec3 Lb{0.05, 3.0, 0.1};
  const Vec3 Lw0 = rotate(q, Lb);
  auto ke = [&](const Vec3& L) { return 0.5 * (L.x * L.x / I.x + L.y * L.y / I.y + L.z * L.z / I.z); };
  const double E0 = ke(Lb);
  double max_dE = 0;
  for (int k = 0; k < 20000; ++k) {
    rotate_free(q, Lb, invI, 0.01);
    max_dE = std::max(max_dE, std::abs(ke(Lb) - E0) / E0);
  }
  const Vec3 Lw = rotate(q, Lb);
  EXPECT_LT(norm(Lw - Lw0) / norm(Lw0), 1e-9);
  EXPECT_LT(max_dE, 1e-3);
  EXPECT_NEAR(std::sqrt(q.dot(q)), 1.0, 1e-14);
  // the body did tumble (the middle axis is unstable)
  EXPECT_LT(Lb.y, 2.0);
}

TEST(FreeRotor, SpinAboutOneBodyAxisTurnsByTheCayleyAngle) {
  // Angular momentum along one body axis: only that axis's sub-rotations turn the body (the
  // others have zero angle), so one step is q <- q (cos(a/2), sin(a/2) e) with L unchanged and a the
  // Cayley angles summed: 2 atan(phi/2) for the middle (z) sub-rotation over the whole step,
  // 2 x 2 atan(phi/4) for the outer (x, y) ones over half steps each, phi = L invI h. A closed
  // form independent of the split's products (each axis's written out by hand).
  const Vec3 invI{1.0 / 2.0, 1.0 / 3.0, 1.0 / 5.0};
  const double h = 0.05;
  const Quat q0 = Quat::from_axis_angle({0.3, -0.5, 0.8}, 1.1);
  for (int axis = 0; axis < 3; ++axis) {
    const Vec3 e{axis == 0 ? 1.0 : 0.0, axis == 1 ? 1.0 : 0.0, axis == 2 ? 1.0 : 0.0};
    const double L = 40.0;  // phi = 0.4-1: the Cayley angle differs from phi by 5e-3 to 2e-2
    Vec3 Lb = e * L;
    Quat q = q0;
    rotate_free(q, Lb, invI, h);
    const double phi = L * (axis == 0 ? invI.x : axis == 1 ? invI.y : invI.z) * h;
    const double angle = axis == 2 ? 2.0 * std::atan(0.5 * phi) : 4.0 * std::atan(0.25 * phi);
    const Quat expect = q0 * Quat::from_axis_angle(e, angle);
    EXPECT_NEAR(q.w, expect.w, 1e-14) << "axis " << axis;
    EXPECT_NEAR(q.x, expect.x, 1e-14) << "axis " << axis;
    EXPECT_NEAR(q.y, expect.y, 1e-14) << "axis " << axis;
    EXPECT_NEAR(q.z, expect.z, 1e-14) << "axis " << axis;
    EXPECT_NEAR(norm(Lb - e * L), 0.0, 1e-13) << "axis " << axis;
    EXPECT_GT(std::abs(angle - phi), 1e-3);  // (the test tells the Cayley angle from phi)
  }
}

TEST(FreeRotor, SpinningParticleInASimulation) {
  // One free ellipsoid with angular momentum: Simulation::step keeps L and E.
  Simulation sim;
  sim.materials = {kevlar_km2()};
  ParticleInit pi;
  pi.semi_axes = {0.0095, 0.0085, 0.0071};
  pi.mass = 6.4e-6;
  pi.orientation = Quat::from_axis_angle({1, 1, 0}, 0.4);
  sim.particles.add(pi);
  sim.particles.lx[0] = 1e-10;
  sim.particles.ly[0] = 3e-9;
  sim.particles.lz[0] = 2e-11;
  sim.set_fixed_dt(1e-3);
  sim.initialize();
  const Vec3 L0 = rotate(sim.particles.orientation(0), {sim.particles.lx[0], sim.particles.ly[0], sim.particles.lz[0]});
  const double E0 = sim.energy().target_rotational;
  for (int k = 0; k < 5000; ++k) sim.step();
  const Vec3 L = rotate(sim.particles.orientation(0), {sim.particles.lx[0], sim.particles.ly[0], sim.particles.lz[0]});
  EXPECT_LT(norm(L - L0) / norm(L0), 1e-9);
  EXPECT_NEAR(sim.energy().target_rotational / E0, 1.0, 1e-3);
}

TEST(BarChain, OscillationConservesEnergyAndMomentum) {
  // A free chain of particles joined by bars, stretched 1 % and released: the bars snap slack,
  // the particles collide through contact and rebound, and the bars pull taut again. Total energy
  // (kinetic + bar strain + compression energy) and momentum are conserved by velocity Verlet at a
  // fixed step of a quarter of the estimated stable step.
  Simulation sim;
  sim.materials = {kevlar_km2()};
  sim.params.contact.damping_ratio = 0;
  const int n = 6;
  for (int i = 0; i < n; ++i) {
    ParticleInit pi;
    pi.position = {0.0217 * i * 1.01, 0, 0};
    pi.semi_axes = {0.0095, 0.0095, 0.0071};
    pi.mass = 6.4e-6;
    sim.particles.add(pi);
  }
  for (int i = 0; i + 1 < n; ++i) sim.bonds.add(i, i + 1, 0.0217, 4.4e-6, 0.64, 0.2574);
  sim.initialize();
  sim.set_fixed_dt(0.25 * sim.dt());
  const double E0 = sim.energy().total();
  double max_err = 0;
  double max_contact = 0;
  for (int k = 0; k < 4000; ++k) {
    sim.step();
    const EnergyLedger e = sim.energy();
    max_err = std::max(max_err, std::abs(e.total() - E0) / E0);
    max_contact = std::max(max_contact, e.internal / E0);
  }
  EXPECT_GT(max_contact, 0.05);  // collisions did happen
  double px = 0;
  for (int i = 0; i < n; ++i) px += sim.particles.mass[i] * sim.particles.vx[i];
  EXPECT_LT(max_err, 0.01);
  EXPECT_NEAR(px, 0.0, 1e-18);
  EXPECT_GT(sim.steps(), 0);
}
