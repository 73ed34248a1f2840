#pragma once
// Tension-only bar element between two bonded particles, reference eqs 4.27-4.32 and 4.36.
//   strain       eps = l/l0 - 1                                   (eq 4.30)
//   energy       V0 psi = V0 (1/2) E (1 - d) <eps>^2              (eqs 4.25, 4.27)
//   force on i   f_i = -(1 - d) V0 E / l0 <l/l0 - 1> (c_i - c_j)/l  (eq 4.36, as minus the gradient)
// with <x> = x u(x) (eq 4.32), V0, E and d the averages of eqs 4.28, 4.29 and 4.31.
#include <algorithm>

namespace weft {

struct TensionBar {
  static constexpr double strain(double l, double l0) { return l / l0 - 1.0; }
  // (a max, not a comparison: near zero strain the bars flip between tension and compression at
  // random, so the branch of a comparison would mispredict)
  static constexpr double tensile(double eps) { return std::max(eps, 0.0); }
  // Stored strain energy of the bar (energy units).
  static constexpr double energy(double V0, double E, double d, double l, double l0) {
    const double e = tensile(strain(l, l0));
    return 0.5 * V0 * E * (1.0 - d) * e * e;
  }
  // Magnitude of the tensile force (positive pulls the particles together).
  static constexpr double tension(double V0, double E, double d, double l, double l0) {
    return (1.0 - d) * V0 * E / l0 * tensile(strain(l, l0));
  }
  // Axial stiffness dF/dl of the undamaged bar, for the stable time step.
  static constexpr double stiffness(double V0, double E, double l0) { return V0 * E / (l0 * l0); }
  // Strain energy released per unit of damage, the bar's share of eq 4.40 (d psi / d d).
  static constexpr double energy_release_per_damage(double V0, double E, double l, double l0) {
    const double e = tensile(strain(l, l0));
    return 0.5 * V0 * E * e * e;
  }
};

}  // namespace weft
