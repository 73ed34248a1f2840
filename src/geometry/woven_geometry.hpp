#pragma once
// Derived woven geometry of a plain-weave fabric, reference section 4.2 (eqs 4.2-4.20) and
// model.md "Woven geometry". All lengths cm.
#include <string>

namespace weft {

struct FabricSpec {
  std::string name = "style706";
  double thickness_cm = 0.023;           // t (Table 2.1)
  double crimp = 0.023;                  // C (Table 4.1, 2.3 %)
  double porosity = 0.5;                 // phi (section 4.2.2)
  double areal_density_g_cm2 = 0.0180;   // measured areal density (Table 2.1)
  double fiber_density_g_cm3 = 1.45;     // KM-2 fibre density (Table 2.1 / 4.1)
  double real_yarns_per_inch = 34;       // for the report only
  // "areal_density": particle mass chosen so the model's areal density equals the fabric's
  // (model.md default); "ellipsoid": mass = ellipsoid volume x fibre density (literal reference).
  std::string mass_model = "areal_density";
  // Mass of the treated fabric over that of the neat fabric (alpha of eq 5.1): 1 for neat fabric,
  // 1.25 for the reference's STF Kevlar. It scales the particle mass (the fluid's mass travels
  // with the yarn) but not the solid volume V_s, the bars' V0: the fluid adds no tensile stiffness.
  double added_mass_ratio = 1.0;
};

struct WovenGeometry {
  double phi = 0;               // Phi = l1/l2 (eq 4.8)
  double l1 = 0, l2 = 0, l3 = 0;  // half separations of particle centres (eqs 4.2, 4.7)
  double h1 = 0, h2 = 0, h3 = 0;  // ellipsoid semi-axes: h1 along the chain, h2 through the
                                  // thickness, h3 across the yarn (eqs 4.13, 4.20)
  double yarn_pitch = 0;        // 6 l1
  double yarns_per_inch = 0;
  double particles_per_cm2 = 0; // per layer: 12 particles per pitch x pitch cell
  double particle_mass = 0;     // g
  double areal_density = 0;     // g/cm^2 of the model (one layer)
  double particle_volume = 0;   // ellipsoid volume 4/3 pi h1 h2 h3, cm^3
  double solid_volume = 0;      // V_s = m_fibre / rho_fibre: the bar's V0 (model.md); m_fibre = m / alpha
  double flat_bar_length = 0;   // 2 l1
  double diagonal_bar_length = 0;  // sqrt(4 l1^2 + l2^2)... see woven_geometry.cpp
  double layer_spacing = 0;     // centre-plane distance of stacked layers, no initial overlap

  // Derive everything from the fabric description. `layers_as_one` = n physical layers modelled
  // as one layer of thickness n t (section 5.7.3): areal density n times one layer's.
  // `yarn_scale` = k: a coarser discretisation of the same fabric (model.md "other resolutions"):
  // every length of the weave k times larger (k^2 fewer particles per area) while the areal
  // density stays that of the n physical layers, so the mass per area and the bars' axial
  // stiffness per width (V_s follows the mass) are the real fabric's. k = 1 is the reference.
  static WovenGeometry derive(const FabricSpec& spec, int layers_as_one = 1, int yarn_scale = 1);
};

}  // namespace weft
