#pragma once
// The clamp as friction (target.clamp = "friction"): the fabric in the clamp band is pressed
// between the clamp plates with a pressure p_c and held in its plane only by their friction, so it
// can slip, as the reference's experiments let it (its section 6 names the perfectly clamped
// boundary as an error source). Each gripped particle is tied to an anchor by a spring of
// stiffness k: along the plates' normal (z) the anchor is its initial height (the plates do not
// open); in the plane the spring's force is capped at the grip's capacity mu_c p_c A (both faces:
// 2 mu_c p_c A), and where the spring would pull harder the anchor slides after the particle
// until the force equals the capacity (regularised Coulomb friction, an elastic-perfectly-plastic
// spring). The friction's work, the capacity times the slide, is its heat (eq 5.44's channel):
// the particle moved the slide against the capacity while the spring stayed at its hold.
#include <cmath>

namespace weft {

struct ClampGrip {
  double stiffness = 0;  // k, Mbar cm (force per length): the anchor springs'
  double capacity = 0;   // largest in-plane force the plates' friction holds, Mbar cm^2

  struct Result {
    double fx = 0, fy = 0, fz = 0;  // the grip's force on the particle
    double ax = 0, ay = 0;          // the in-plane anchor after any slide
    double heat = 0;                // friction work of the slide, capacity x slide (>= 0)
  };
  // Particle at (x, y, z); anchor (ax, ay) in the plane, height z0.
  Result apply(double x, double y, double z, double ax, double ay, double z0) const {
    Result r;
    const double dx = x - ax, dy = y - ay;
    const double d = std::sqrt(dx * dx + dy * dy);
    const double hold = capacity / stiffness;  // the longest stretch the friction holds
    r.ax = ax; r.ay = ay;
    if (d > hold) {  // slip: the anchor slides after the particle, to the stretch it holds
      const double s = (d - hold) / d;
      r.ax = ax + s * dx;
      r.ay = ay + s * dy;
      r.heat = capacity * (d - hold);
    }
    r.fx = -stiffness * (x - r.ax);
    r.fy = -stiffness * (y - r.ay);
    r.fz = -stiffness * (z - z0);
    return r;
  }
  // Elastic energy of a particle's springs.
  double energy(double x, double y, double z, double ax, double ay, double z0) const {
    const double dx = x - ax, dy = y - ay, dz = z - z0;
    return 0.5 * stiffness * (dx * dx + dy * dy + dz * dz);
  }
};

}  // namespace weft
