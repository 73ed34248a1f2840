#pragma once
// Scatter of the yarn's strength: each fabric particle's failure strain (eq 4.41, with eq 4.55's
// eps_f0 and cap) is scaled by a factor w drawn from a two-parameter Weibull distribution,
//
//   P(w) = 1 - exp(-(w / lambda)^m),   mean lambda Gamma(1 + 1/m),
//
// the weakest-link law of brittle fibre bundles: a yarn segment of length l survives a strain
// only if every one of its flaws does, so its strength distribution has the scale
// lambda(l) = lambda(l_g) (l_g / l)^(1/m). The factor's mean is 1 at the gauge length l_g, so a
// particle whose chain bars have the gauge length keeps today's failure strain on average, and
// a coarse-yarn particle (longer bars) is weaker by (l_g / l)^(1/m), as a longer yarn segment is.
// Source of the modulus: single Kevlar 49 yarns, m = 7.9 to 14.3 over gauge lengths of 50 to
// 425 mm (quasi-static tension, Weibull fits; ICF13, Beijing 2013, paper 389); docs/physics.md
// "Strength scatter".
#include <cmath>
#include <cstdint>

namespace weft {

struct WeibullStrength {
  double modulus = 12.0;         // m, the Weibull modulus (shape)
  double gauge_length_cm = 0.0;  // l_g: the length at which the mean factor is 1 (> 0)

  // Scale lambda for a segment of length l, so that the mean factor at l_g is 1.
  double scale(double length_cm) const {
    return std::pow(gauge_length_cm / length_cm, 1.0 / modulus) / std::tgamma(1.0 + 1.0 / modulus);
  }
  // The factor for a uniform variate u in (0, 1): the inverse of the CDF above.
  double factor(double u, double length_cm) const {
    return scale(length_cm) * std::pow(-std::log1p(-u), 1.0 / modulus);
  }
};

// A uniform variate in (0, 1) for draw `index` of stream `seed`: a counter-based hash
// (splitmix64's finaliser), so a particle's draw depends only on its generation index and the
// seed, never on threads, ranks or the order of other draws.
inline double uniform_variate(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed * 0x9e3779b97f4a7c15ull + (index + 1) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53;  // never 0 or 1
}

}  // namespace weft
