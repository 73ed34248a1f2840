#pragma once
// One compression step of a particle, eqs 4.45-4.46: its volume from V_prev to V, its internal
// energy by the trapezoidal predictor-corrector of dU = -P dV, its pressure P = max(0, EOS(mu, u))
// (particles only push: model.md "Contact and compression") and its bulk stiffness -dP/dV. Every
// law takes it through its affine form at the particle's compression (AffineInEnergy), so a step
// costs one evaluation of the law. compression_update (one particle) and the compression stage
// (a block's particles, forces.cpp) share it, so the two cannot drift apart.
#include <algorithm>
#include <cstddef>

#include "materials/affine_in_energy.hpp"

namespace weft {

struct CompressionStep {
  double U, P, stiffness;
};

// law_at(mu): the law at the particle's compression mu (AffineLawAt), with pressure(u), clipped
// at 0, and stiffness(u), dP/dmu.
template <class LawAt>
[[gnu::always_inline]] inline CompressionStep compression_step(double V, double V_prev, double V_ref, double mass,
                                                               double P0, double U0, const LawAt& law_at) {
  const double inv_V = 1.0 / V;
  const double dV = V - V_prev;
  const double mu = V_ref * inv_V - 1.0;
  const double inv_m = 1.0 / mass;
  const auto law = law_at(mu);
  const double Pstar = law.pressure((U0 - P0 * dV) * inv_m);
  const double U = U0 - 0.5 * (P0 + Pstar) * dV;
  const double u = U * inv_m;
  return {U, law.pressure(u), law.stiffness(u) * V_ref * inv_V * inv_V};  // -dP/dV = dP/dmu V_ref / V^2
}

// A law at one compression, from its affine form.
struct AffineLawAt {
  AffineInEnergy c;
  double pressure(double u) const { return std::max(0.0, c.a + c.b * u); }
  double stiffness(double u) const { return c.da + c.db * u; }
};

// A batch of compression steps as arrays of n entries (n a whole number of vectors: the stage pads
// with copies of its first entry, so a particle rounds the same wherever it falls): the inputs
// V .. U0, the outputs U, P and stiffness, and room for the law's compressions and affine
// coefficients (mu, a, b, da, db) where the law computes those for the whole batch first.
struct CompressionBatch {
  std::size_t n = 0;
  const double* V = nullptr;
  const double* V_prev = nullptr;
  const double* V_ref = nullptr;
  const double* mass = nullptr;
  const double* P0 = nullptr;
  const double* U0 = nullptr;
  double* U = nullptr;
  double* P = nullptr;
  double* stiffness = nullptr;
  double* mu = nullptr;
  double* a = nullptr;
  double* b = nullptr;
  double* da = nullptr;
  double* db = nullptr;
};

// The steps of a batch, law_at(c, mu) entry c's law at its compression mu: the one loop that every
// law's steps take (EosAdapter::compression_steps). The lambda that hands law_at its entry must be
// inlined for the loop to vectorise (otherwise it is an object in memory per lane, and GCC 12
// leaves the loop scalar for a law whose law_at reads arrays, MixtureEos's).
template <class LawAt>
[[gnu::always_inline]] inline void compression_steps(const CompressionBatch& s, const LawAt& law_at) {
  const std::size_t n = s.n;
  const double *V = s.V, *V_prev = s.V_prev, *V_ref = s.V_ref, *mass = s.mass, *P0 = s.P0, *U0 = s.U0;
  double *U = s.U, *P = s.P, *stiffness = s.stiffness;
#pragma omp simd simdlen(8)
  for (std::size_t c = 0; c < n; ++c) {
    const CompressionStep r = compression_step(V[c], V_prev[c], V_ref[c], mass[c], P0[c], U0[c],
                                               [&](double mu) __attribute__((always_inline)) { return law_at(c, mu); });
    U[c] = r.U;
    P[c] = r.P;
    stiffness[c] = r.stiffness;
  }
}

}  // namespace weft
