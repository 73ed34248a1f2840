#pragma once
// Material records used by particles and bars. Values and sources live in material_library.cpp.
#include <string>

#include "materials/equation_of_state.hpp"
#include "materials/mie_gruneisen.hpp"

namespace weft {

struct Material {
  std::string name;
  double density = 0;           // g/cm^3 (a mixture's: eq 5.28)
  double sound_speed = 0;       // cm/us
  double hugoniot_slope = 0;    // s
  double shear_modulus = 0;     // Mbar
  double youngs_modulus = 0;    // Mbar
  double yield_stress = 0;      // Mbar
  double melt_temperature = 0;  // K
  double specific_heat = 0;     // energy/(g K) = Mbar cm^3/(g K) (a mixture's: eq 5.15)
  double thermal_expansion = 0; // 1/K
  // Mbar: the shear stress tau^(i) of this material's contacts (eq 5.36): STF's Bingham yield
  // stress tau0 (eq 5.41, eta = 0), neat Kevlar's physics.friction_stress_mpa, 0 for the metals
  double friction_stress = 0;
  EquationOfState eos;
};

// Isotropic elasticity: bulk modulus K = rho c0^2, shear modulus G -> E = 9 K G / (3 K + G)
// (model.md: E = 0.640 Mbar for KM-2 from Table 4.1).
double youngs_modulus_from(double bulk_modulus, double shear_modulus);

Material kevlar_km2();   // Table 4.1
Material steel_4340();   // Table 4.1
Material aluminium_6061_t6();  // Steinberg (1996), via reference/data/materials.csv
Material silica();       // Table 5.2, polynomial EOS of Table 5.1
Material peg200();       // Table 5.2
// STF composition of the reference (section 3.3, Table 5.2): STF adds 25 % to the fabric's mass
// (alpha = 1.25), silica : PEG 200 = 2 : 1 by mass (beta = PEG / silica = 0.5).
struct StfComposition {
  double alpha = 1.25;  // treated / neat mass (eq 5.1)
  double beta = 0.5;    // PEG 200 / silica mass (eq 5.2)
};
// STF-treated Kevlar: mixture EOS of Kevlar, silica and PEG 200 (eqs 5.1-5.28); the yarn's
// elastic and strength properties are Kevlar's (the fluid carries no tension).
Material stf_kevlar(const StfComposition& c = {}, double bingham_yield_stress_mbar = 0.0);
// Look up by name ("kevlar_km2", "steel_4340", "al_6061_t6", "silica", "peg200", "stf_kevlar");
// throws std::invalid_argument.
Material material_by_name(const std::string& name);

}  // namespace weft
