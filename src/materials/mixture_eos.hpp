#pragma once
// Mixture equation of state of STF-treated Kevlar, reference section 5.2 (eqs 5.1-5.28).
//
// The constituents (1 Kevlar, 2 silica, 3 PEG 200) share the mixture's volumetric strain
// (eq 5.14: rho_k / rho_k0 = rho / rho0, so mu_k = mu) and a common entropy scaling (eq 5.13:
// (s_k - s_k0) / c_vk = (s - s0) / c_v = sigma). The mixture energy is the mass-weighted sum of
// the constituents' (eq 5.9), its pressure eq 5.19,
//   P = sum_k f_k (rho0 / rho_k0) P_k(mu, u_k) = sum_k phi_k P_k(mu, u_k),
// phi_k = f_k rho0 / rho_k0 being the volume fractions, and its reference density eq 5.28.
//
// The solver carries the mixture's specific internal energy u, not its entropy, so the law must
// split u into the constituents' u_k (the reference leaves this open; docs/physics.md "STF").
// Every constituent law here has the Mie-Grueneisen form P_k = a_k(mu) + b_k(mu) u_k (eq 4.50 and
// eq 5.45 both do); with a constant specific heat its complete form is
//   u_k(mu, sigma) = u_sk(mu) + c_vk T0 theta_k(mu) (exp(sigma) - 1),
// u_sk the reference isentrope (du/dmu = P / (rho_k0 (1 + mu)^2) through P = 0 at mu = 0) and
// theta_k = T_sk / T0 its temperature ratio (d ln theta / dmu = b_k / (rho_k0 (1 + mu)^2)). The common
// sigma then follows from u = sum_k f_k u_k explicitly:
//   u_k = u_sk(mu) + w_k(mu) (u - U_s(mu)),  w_k = c_vk theta_k / sum_j f_j c_vj theta_j,
// U_s = sum_k f_k u_sk. This split is exact: the mixture pressure is rho^2 du/drho at constant
// entropy, and with one mass fraction equal to 1 the law is that constituent's (tests/test_stf.cpp).
// u_sk and theta_k are tabulated once at construction (cubic Hermite on a uniform mu grid with
// exact derivatives at the nodes); evaluation is a table look-up plus the constituents' closed forms.
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "materials/affine_in_energy.hpp"
#include "materials/mie_gruneisen.hpp"
#include "materials/polynomial_eos.hpp"

namespace weft {

// One constituent: a Mie-Grueneisen (eq 4.50) or polynomial (eq 5.45) law, written as
// P = a(mu) + b(mu) u, with the constituent's specific heat.
struct ConstituentLaw {
  enum class Form : std::uint8_t { mie_gruneisen, polynomial };
  Form form = Form::mie_gruneisen;
  MieGruneisen mg;
  PolynomialEos poly;
  double specific_heat = 0;  // c_v, energy/(g K)
  std::string name;

  static ConstituentLaw of(const MieGruneisen& m, double cv, std::string name = "") {
    ConstituentLaw c;
    c.form = Form::mie_gruneisen;
    c.mg = m;
    c.specific_heat = cv;
    c.name = std::move(name);
    return c;
  }
  static ConstituentLaw of(const PolynomialEos& p, double cv, std::string name = "") {
    ConstituentLaw c;
    c.form = Form::polynomial;
    c.poly = p;
    c.specific_heat = cv;
    c.name = std::move(name);
    return c;
  }

  double rho0() const { return form == Form::polynomial ? poly.rho0 : mg.rho0; }
  // The constituent's law in its affine form at mu (AffineInEnergy): a(mu), da/dmu, b(mu) = dP/du
  // and db/dmu, from one evaluation of the law.
  AffineInEnergy affine(double mu) const { return form == Form::polynomial ? poly.affine(mu) : mg.affine(mu); }
  double a(double mu) const { return affine(mu).a; }
  double b(double mu) const { return affine(mu).b; }
  double pressure(double mu, double u) const {
    const AffineInEnergy c = affine(mu);
    return c.a + c.b * u;
  }
  // Temperature ratio along the reference isentrope, theta(mu) = T_s(mu) / T_s(0), closed form:
  // Mie-Grueneisen (Gamma rho = Gamma rho0 (1 + mu)): (1 + mu)^Gamma; polynomial, y = 1 + mu:
  // exp((B0 - B1 + B2)(1 - 1/y) + (B1 - 2 B2) ln y + B2 (y - 1)).
  double isentrope_theta(double mu) const;
  // Specific energy on the reference isentrope at mu = 0 (where P = 0).
  double reference_energy() const {
    const double b0 = b(0.0);
    return b0 != 0.0 ? -a(0.0) / b0 : 0.0;
  }
};

// Mass fractions of STF Kevlar from its mass ratios (eqs 5.1-5.8): alpha = treated mass / neat
// mass, beta = PEG 200 mass / silica mass. Returns {Kevlar, silica, PEG 200}.
std::array<double, 3> stf_mass_fractions(double alpha, double beta);

class MixtureEos {
 public:
  static constexpr int max_parts = 3;

  MixtureEos() = default;
  // Mass fractions must be >= 0 and sum to 1 (within 1e-9; they are renormalised). Throws
  // std::invalid_argument on bad input. mu_max bounds the table (linear extrapolation beyond).
  MixtureEos(const std::vector<ConstituentLaw>& parts, const std::vector<double>& mass_fractions,
             double mu_max = 4.0);

  int parts() const { return n_; }
  const ConstituentLaw& part(int k) const { return law_[k]; }
  double mass_fraction(int k) const { return f_[k]; }
  double volume_fraction(int k) const { return phi_[k]; }
  double rho0() const { return rho0_; }          // eq 5.28
  double reference_density() const { return rho0_; }
  double specific_heat() const { return cv_; }   // eq 5.15

  // The constituents' specific energies u_k at (mu, u) (the split described above); optionally
  // their derivatives du_k/dmu at fixed u.
  void split(double mu, double u, double* uk, double* duk_dmu = nullptr) const;
  // Eq 5.19.
  double pressure(double mu, double u) const;
  double clipped_pressure(double mu, double u) const { const double P = pressure(mu, u); return P > 0 ? P : 0.0; }
  // dP/dmu at fixed u (stable time step, contact stiffness).
  double stiffness(double mu, double u) const;
  // The law at fixed mu in its affine form, P = a + b u and dP/dmu = da + db u (AffineInEnergy):
  // the split above is affine in u (u_k = u_sk + c_vk theta_k (u - U_s) / W), and so are each
  // constituent's P_k and the sum of eq 5.19. One table look-up gives a step's three evaluations
  // (the compression step's predictor, its pressure and its stiffness), where pressure() and
  // stiffness() take one each.
  AffineInEnergy affine(double mu) const;
  // affine() at n compressions at once, its coefficients into a, b, da and db (the compression
  // stage's vectorised loop, forces.cpp): the look-up's cell and weights, then each constituent
  // over all n, in loops that vectorise, with affine()'s own arithmetic (cell_weights,
  // interpolate, split_coefficients, add_share). The same numbers as affine() to rounding: the
  // compiler may place its fused multiply-adds differently in the vector loops.
  void affine_batch(const double* mu, std::size_t n, double* a, double* b, double* da, double* db) const;
  // Eq 5.26: T = sum_k f_k T_k c_vk / c_v, with T_k = theta_k (T0 + X), for a mixture whose
  // reference state (mu = 0, u = U_s(0)) is at temperature T0.
  double temperature(double mu, double u, double T0) const;
  // Mixture energy on the reference isentrope, U_s(mu) = sum_k f_k u_sk(mu).
  double isentrope_energy(double mu) const;
  // The derived values in one line, for the run's log: each constituent's mass and volume
  // fraction (eqs 5.6-5.8, 5.19), rho0 (eq 5.28), c_v (eq 5.15) and the bulk modulus at the
  // reference state, dP/dmu at mu = 0, u = 0.
  std::string describe() const;

 private:
  struct Lookup {
    double th[max_parts], dth[max_parts], us[max_parts], dus[max_parts];
  };
  void lookup(double mu, Lookup& L) const;
  // The look-up's mass-weighted sums: U_s = sum f_k u_sk, W = sum f_k c_vk theta_k, and their
  // derivatives in mu.
  struct Sums {
    double Us, W, dUs, dW;
  };
  Sums sums(const Lookup& L) const;
  // The look-up's cell at mu and its weights: a tabulated quantity's value is
  // wy0 y0 + wd0 d0 + wy1 y1 + wd1 d1 and its derivative in mu gy (y0 - y1) + gd0 d0 + gd1 d1, from
  // the cell's two nodes (each a value y and a derivative d): cubic Hermite inside the table,
  // linear from its nearest end node beyond it (and for NaN). Without branches, so that
  // affine_batch vectorises over it; the table's dimensions are arguments for the same reason.
  struct CellWeights {
    int cell;
    double wy0, wd0, wy1, wd1, gy, gd0, gd1;
  };
  static CellWeights cell_weights(double mu, int nodes, int k0, double h, double inv_h);
  // One tabulated quantity at a cell's weights: its value and its derivative in mu.
  static void interpolate(const CellWeights& w, double y0, double d0, double y1, double d1, double& value,
                          double& slope);
  // split()'s X = (u - U_s) / W in affine form, X0 + X1 u, and its dX/dmu = -(dU_s + X dW) / W,
  // dX0 + dX1 u.
  struct SplitCoefficients {
    double X0, X1, dX0, dX1;
  };
  static SplitCoefficients split_coefficients(const Sums& S);
  // One constituent's share of the mixture's affine form (eq 5.19), added to r: its law k at mu,
  // its volume fraction phi and specific heat c, its look-up (theta, u_s and their derivatives)
  // and the split's coefficients x.
  static void add_share(AffineInEnergy& r, const AffineInEnergy& k, double phi, double c, double th, double dth,
                        double us, double dus, const SplitCoefficients& x);

  int n_ = 0;
  std::array<ConstituentLaw, max_parts> law_{};
  std::array<double, max_parts> f_{}, phi_{};
  double rho0_ = 0, cv_ = 0;
  // Table: node k at mu_k = (k - k0) h; per node and part: theta, dtheta/dmu, u_s, du_s/dmu.
  double h_ = 0.002, inv_h_ = 500.0;  // set by the constructor
  int k0_ = 300, nodes_ = 0;
  std::vector<double> table_;
};

// ---------------------------------------------------------------------------------------------
[[gnu::always_inline]] inline MixtureEos::CellWeights MixtureEos::cell_weights(double mu, int nodes, int k0, double h,
                                                                               double inv_h) {
  const double x = mu * inv_h + k0;
  const bool inside = x >= 0.0 && x <= nodes - 1;  // (false for NaN)
  const bool above = x > 0.0;
  int k = static_cast<int>(inside ? x : 0.0);
  k = k > nodes - 2 ? nodes - 2 : k;
  const double s = x - k, s2 = s * s, s3 = s2 * s;
  const int end = above ? nodes - 1 : 0;  // beyond the table: the nearest end node
  const double dmu = mu - (end - k0) * h;
  CellWeights w;
  w.cell = inside ? k : (above ? nodes - 2 : 0);
  w.wy0 = inside ? 2 * s3 - 3 * s2 + 1 : (above ? 0.0 : 1.0);
  w.wd0 = inside ? (s3 - 2 * s2 + s) * h : (above ? 0.0 : dmu);
  w.wy1 = inside ? -2 * s3 + 3 * s2 : (above ? 1.0 : 0.0);
  w.wd1 = inside ? (s3 - s2) * h : (above ? dmu : 0.0);
  w.gy = inside ? (6 * s2 - 6 * s) * inv_h : 0.0;
  w.gd0 = inside ? 3 * s2 - 4 * s + 1 : (above ? 0.0 : 1.0);
  w.gd1 = inside ? 3 * s2 - 2 * s : (above ? 1.0 : 0.0);
  return w;
}

[[gnu::always_inline]] inline void MixtureEos::interpolate(const CellWeights& w, double y0, double d0, double y1,
                                                           double d1, double& value, double& slope) {
  value = w.wy0 * y0 + w.wd0 * d0 + w.wy1 * y1 + w.wd1 * d1;
  slope = w.gy * (y0 - y1) + w.gd0 * d0 + w.gd1 * d1;
}

inline void MixtureEos::lookup(double mu, Lookup& L) const {
  const int stride = 4 * max_parts;
  const CellWeights w = cell_weights(mu, nodes_, k0_, h_, inv_h_);
  const double* t0 = &table_[static_cast<std::size_t>(w.cell) * stride];
  const double* t1 = t0 + stride;
  for (int p = 0; p < n_; ++p) {
    interpolate(w, t0[4 * p], t0[4 * p + 1], t1[4 * p], t1[4 * p + 1], L.th[p], L.dth[p]);
    interpolate(w, t0[4 * p + 2], t0[4 * p + 3], t1[4 * p + 2], t1[4 * p + 3], L.us[p], L.dus[p]);
  }
}

inline MixtureEos::Sums MixtureEos::sums(const Lookup& L) const {
  Sums S{0, 0, 0, 0};
  for (int p = 0; p < n_; ++p) {
    S.Us += f_[p] * L.us[p];
    S.W += f_[p] * law_[p].specific_heat * L.th[p];
    S.dUs += f_[p] * L.dus[p];
    S.dW += f_[p] * law_[p].specific_heat * L.dth[p];
  }
  return S;
}

inline void MixtureEos::split(double mu, double u, double* uk, double* duk) const {
  Lookup L;
  lookup(mu, L);
  const auto [Us, W, dUs, dW] = sums(L);
  const double X = (u - Us) / W;
  const double dX = -(dUs + X * dW) / W;
  for (int p = 0; p < n_; ++p) {
    const double c = law_[p].specific_heat;
    uk[p] = L.us[p] + c * L.th[p] * X;
    if (duk) duk[p] = L.dus[p] + c * (L.dth[p] * X + L.th[p] * dX);
  }
}

inline double MixtureEos::pressure(double mu, double u) const {
  double uk[max_parts];
  split(mu, u, uk);
  double P = 0;
  for (int p = 0; p < n_; ++p) P += phi_[p] * law_[p].pressure(mu, uk[p]);
  return P;
}

inline double MixtureEos::stiffness(double mu, double u) const {
  double uk[max_parts], duk[max_parts];
  split(mu, u, uk, duk);
  double K = 0;
  for (int p = 0; p < n_; ++p) {
    const AffineInEnergy c = law_[p].affine(mu);
    K += phi_[p] * (c.da + c.db * uk[p] + c.b * duk[p]);
  }
  return K;
}

[[gnu::always_inline]] inline MixtureEos::SplitCoefficients MixtureEos::split_coefficients(const Sums& S) {
  SplitCoefficients x;
  x.X1 = 1.0 / S.W;
  x.X0 = -S.Us * x.X1;
  x.dX0 = -(S.dUs + x.X0 * S.dW) * x.X1;
  x.dX1 = -S.dW * x.X1 * x.X1;
  return x;
}

[[gnu::always_inline]] inline void MixtureEos::add_share(AffineInEnergy& r, const AffineInEnergy& k, double phi,
                                                         double c, double th, double dth, double us, double dus,
                                                         const SplitCoefficients& x) {
  const double uk0 = us + c * th * x.X0, uk1 = c * th * x.X1;                   // u_k = uk0 + uk1 u
  const double dk0 = dus + c * (dth * x.X0 + th * x.dX0), dk1 = c * (dth * x.X1 + th * x.dX1);  // du_k/dmu
  r.a += phi * (k.a + k.b * uk0);
  r.b += phi * k.b * uk1;
  r.da += phi * (k.da + k.db * uk0 + k.b * dk0);  // stiffness(): da_k + db_k u_k + b_k du_k/dmu
  r.db += phi * (k.db * uk1 + k.b * dk1);
}

inline AffineInEnergy MixtureEos::affine(double mu) const {
  Lookup L;
  lookup(mu, L);
  const SplitCoefficients x = split_coefficients(sums(L));
  AffineInEnergy r{0, 0, 0, 0};
  for (int p = 0; p < n_; ++p)
    add_share(r, law_[p].affine(mu), phi_[p], law_[p].specific_heat, L.th[p], L.dth[p], L.us[p], L.dus[p], x);
  return r;
}

}  // namespace weft
