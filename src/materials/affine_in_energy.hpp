#pragma once

namespace weft {

// An equation of state that is affine in the specific internal energy u at a fixed compression
// mu: P = a + b u and dP/dmu = da + db u (Mie-Grueneisen, the polynomial law, and each
// constituent of the STF mixture). A caller that needs several energies at one compression
// evaluates the law once.
struct AffineInEnergy {
  double a, b, da, db;
};

}  // namespace weft
