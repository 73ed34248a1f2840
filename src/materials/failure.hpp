#pragma once
// Failure of the yarn (reference section 4.5, eqs 4.41-4.43, and section 4.8 / appendix B).
#include <algorithm>

namespace weft {

// Damage evolution, eq 4.43: once a particle's failure criterion is met (Lambda = 1) its damage
// grows by 1/n_hat per step until it reaches 1.
struct DamageEvolution {
  int n_hat = 10;  // steps over which stored strain energy is released (documented parameter)
  constexpr double increment() const { return 1.0 / static_cast<double>(n_hat); }
  // Saturates at exactly 1 on the n_hat-th step (round-off of k/n_hat must not add a step).
  constexpr double advance(double d) const {
    const double next = d + increment();
    return next >= 1.0 - 0.5 * increment() ? 1.0 : next;
  }
};

// Rate-dependent failure strain, eq 4.55 (= appendix B eq B.8):
//   d eps_f/dt = [gamma eps_dot / (1 + gamma eps_dot)] <eps_dot> u(eps_f_max - eps_f)
// for eps_dot above a threshold rate. Under a constant strain rate this gives failure at
// eps_f = eps_f0 (1 + gamma eps_dot) (eq B.5), up to the cap eps_f_max.
struct RateDependentFailureStrain {
  double eps_f0 = 0.045;          // static failure strain (yield stress / E)
  double gamma_us = 1.0;          // gamma, us (Table 4.1)
  double eps_f_max = 0.0533;      // cap: KM-2 fibre strength 3.41 GPa / E (Table 4.2)
  double threshold_rate_per_us = 0.0;  // eps_dot_0 of eq 4.55, 1/us
  bool enabled = true;

  // (computed, then selected: no branch, so the per-particle damage loop vectorises)
  constexpr double rate(double eps_f, double eps_dot) const {
    const bool on = enabled && eps_dot > threshold_rate_per_us && eps_dot > 0 && eps_f < eps_f_max;
    const double g = gamma_us * eps_dot;
    const double r = g / (1.0 + g) * eps_dot;
    return on ? r : 0.0;
  }
  constexpr double advance(double eps_f, double eps_dot, double dt) const {
    return std::min(eps_f_max, eps_f + rate(eps_f, eps_dot) * dt);
  }
};

}  // namespace weft
