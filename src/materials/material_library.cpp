#include <cmath>
#include <stdexcept>

#include "core/units.hpp"
#include "materials/material.hpp"

namespace weft {

double youngs_modulus_from(double K, double G) { return 9.0 * K * G / (3.0 * K + G); }

namespace {
Material make(const std::string& name, double rho, double c0, double s, double gamma, double G, double Y,
              double melt, double cv_per_kK, double alpha_per_kK) {
  Material m;
  m.name = name;
  m.density = rho;
  m.sound_speed = c0;
  m.hugoniot_slope = s;
  m.shear_modulus = G;
  m.youngs_modulus = youngs_modulus_from(rho * c0 * c0, G);
  m.yield_stress = Y;
  m.melt_temperature = melt;
  m.specific_heat = cv_per_kK * units::per_kilokelvin_to_per_kelvin;
  m.thermal_expansion = alpha_per_kK * units::per_kilokelvin_to_per_kelvin;
  m.eos = EquationOfState::of(MieGruneisen::from_shock_relation(rho, c0, s, gamma));
  return m;
}
}  // namespace

// Table 4.1, Kevlar KM-2 column.
Material kevlar_km2() { return make("kevlar_km2", 1.45, 0.5352, 1.0, 0.7666, 0.2574, 0.0288, 700, 0.0142, 0.038); }
// Table 4.1, steel column.
Material steel_4340() { return make("steel_4340", 7.842, 0.4529, 1.5, 1.84, 0.801, 0.012, 2310, 0.00448, 0.012); }
// Steinberg (1996) values listed in reference/data/materials.csv (not printed in the reference).
// Specific heat and expansion are not in that file: 0.00089 Mbar cm^3/(g kK) (0.89 J/(g K)) and
// 0.0236 per kK, handbook values for 6061-T6, used only for temperature reports.
Material aluminium_6061_t6() {
  return make("al_6061_t6", 2.703, 0.524, 1.4, 1.97, 0.276, 0.0029, 1220, 0.00089, 0.0236);
}

// Table 5.2, silica column (reference/data/materials.csv "silica"): rho0 2.22 g/cm^3 ([66] p.321),
// c0 = 0.596 cm/us (printed as 5960, i.e. m/s; [43] p.2), s = 1.0 ([66] p.321), Gamma = 0.0377
// ([43] p.2), G = 0.310 Mbar ([7]), melt 1983 K ([110]), c_v 0.0073 Mbar cm^3/(g kK) ([43]),
// expansion 0.00166 per kK ([43]). No yield stress is given (0). Its equation of state is the
// seven-term polynomial of eq 5.45 with Table 5.1's coefficients (Hare & Managan 2006, [43]),
// not the Mie-Grueneisen form (c0 and s are kept in the record for reference only).
Material silica() {
  Material m = make("silica", 2.22, 0.596, 1.0, 0.0377, 0.310, 0.0, 1983, 0.0073, 0.00166);
  m.eos = EquationOfState::of(PolynomialEos::silica_table_5_1());
  return m;
}

// Table 5.2, PEG 200 column (reference/data/materials.csv "peg200"): rho0 1.1239 g/cm^3 ([1]),
// c0 0.1658 cm/us ([62]), s = 1.55 ([66] p.562), Gamma = 0.9092 (the reference: eq 4.54), melt
// 208 K ([1]), c_v 0.0072 Mbar cm^3/(g kK) ([1]), expansion 0.72 per kK ([6] p.51). A liquid:
// shear modulus "na" (0), so no Young's modulus and no yield stress.
Material peg200() { return make("peg200", 1.1239, 0.1658, 1.55, 0.9092, 0.0, 0.0, 208, 0.0072, 0.72); }

Material stf_kevlar(const StfComposition& c, double bingham_yield_stress_mbar) {
  const std::array<double, 3> f = stf_mass_fractions(c.alpha, c.beta);  // eqs 5.6-5.8: 0.8000, 0.1333, 0.0667
  const Material k = kevlar_km2(), si = silica(), peg = peg200();
  MixtureEos mix({ConstituentLaw::of(k.eos.law<MieGruneisen>(), k.specific_heat, k.name),
                  ConstituentLaw::of(si.eos.law<PolynomialEos>(), si.specific_heat, si.name),
                  ConstituentLaw::of(peg.eos.law<MieGruneisen>(), peg.specific_heat, peg.name)},
                 {f[0], f[1], f[2]});
  // The yarn's elastic constants, strength and melt/char temperature stay Kevlar's (the fluid
  // carries no tension and the fibre chars at 700 K; PEG's 208 K is its freezing point).
  Material m = k;
  m.name = "stf_kevlar";
  m.density = mix.rho0();              // eq 5.28: 1.4901 g/cm^3
  m.specific_heat = mix.specific_heat();  // eq 5.15: 0.012813 Mbar cm^3/(g kK)
  const double K0 = mix.stiffness(0.0, 0.0);  // bulk modulus at the reference state, sum phi_k K_k
  m.sound_speed = std::sqrt(K0 / m.density);
  m.hugoniot_slope = 0.0;  // not a single shock relation
  // Volume-fraction mean (reports only; the solver does not use it).
  m.thermal_expansion = 0;
  const Material* parts[3] = {&k, &si, &peg};
  for (int p = 0; p < 3; ++p) m.thermal_expansion += mix.volume_fraction(p) * parts[p]->thermal_expansion;
  m.friction_stress = bingham_yield_stress_mbar;  // tau0 of eq 5.41 (eta = 0): its contacts' shear stress
  m.eos = EquationOfState::of(std::move(mix));
  return m;
}

Material material_by_name(const std::string& name) {
  if (name == "kevlar_km2") return kevlar_km2();
  if (name == "steel_4340") return steel_4340();
  if (name == "al_6061_t6") return aluminium_6061_t6();
  if (name == "silica") return silica();
  if (name == "peg200") return peg200();
  if (name == "stf_kevlar") return stf_kevlar();
  throw std::invalid_argument("unknown material '" + name +
                              "' (known: kevlar_km2, steel_4340, al_6061_t6, silica, peg200, stf_kevlar)");
}

}  // namespace weft
