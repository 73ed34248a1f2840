#pragma once
// Rotational penalty between bonded particles, reference eqs 4.33 and 4.37:
//   V0 phi = V0 (1 - d) kappa mu (e_i - e_j)^T (e_i - e_j)
// e are unit quaternions (Euler parameters). e and -e are the same rotation, so e_j is taken with
// the sign that minimises |e_i - e_j| (model.md). kappa is a dimensionless penalty stiffness.
#include <cmath>

#include "core/vec3.hpp"

namespace weft {

struct RotationalPenalty {
  double kappa = 0.1;

  // (copysign, not a comparison: the compiler makes that a branch, which the random signs of the
  // integrated quaternions mispredict; at ei . ej = 0 both signs give the same energy.)
  static Quat aligned(const Quat& ei, const Quat& ej) {
    const double s = std::copysign(1.0, ei.dot(ej));
    return {s * ej.w, s * ej.x, s * ej.y, s * ej.z};
  }
  // Energy V0 phi of one bond.
  double energy(double V0, double mu, double d, const Quat& ei, const Quat& ej_raw) const {
    const Quat ej = aligned(ei, ej_raw);
    const double dw = ei.w - ej.w, dx = ei.x - ej.x, dy = ei.y - ej.y, dz = ei.z - ej.z;
    return V0 * (1.0 - d) * kappa * mu * (dw * dw + dx * dx + dy * dy + dz * dz);
  }
  // World-frame torque on particle i from the bond. The generalized force of eq 4.37 is
  // G = dV/de_i = 2 V0 (1-d) kappa mu (e_i - e_j); for a world-frame rotation dtheta,
  // de_i = (1/2) [0, dtheta] e_i, so the torque is -(1/2) vec(G e_i^*) = (1/2) c vec(e_j e_i^*)
  // with c = 2 V0 (1-d) kappa mu (the e_i e_i^* term has no vector part).
  // The sign of the alignment is folded into c; vec(e_j e_i^*) = w_i v_j - w_j v_i - v_j x v_i.
  Vec3 torque_on_i(double V0, double mu, double d, const Quat& ei, const Quat& ej_raw) const {
    const double c = std::copysign(V0 * (1.0 - d) * kappa * mu, ei.dot(ej_raw));
    const Quat& ej = ej_raw;
    return {c * (ei.w * ej.x - ej.w * ei.x - (ej.y * ei.z - ej.z * ei.y)),
            c * (ei.w * ej.y - ej.w * ei.y - (ej.z * ei.x - ej.x * ei.z)),
            c * (ei.w * ej.z - ej.w * ei.z - (ej.x * ei.y - ej.y * ei.x))};
  }
  // Small-angle torsional stiffness dTorque/dangle of one bond (for the stable time step):
  // |e_i - e_j|^2 ~ theta^2 / 4 so the energy is c theta^2 / 4 and the stiffness c / 2.
  double stiffness(double V0, double mu) const { return 0.5 * V0 * kappa * mu; }
};

}  // namespace weft
