#include "materials/mixture_eos.hpp"

#include <cmath>
#include <stdexcept>

namespace weft {

double ConstituentLaw::isentrope_theta(double mu) const {
  const double y = 1.0 + mu;
  if (form == Form::mie_gruneisen) return std::pow(y, mg.gamma);
  const double B0 = poly.B0, B1 = poly.B1, B2 = poly.B2;
  return std::exp((B0 - B1 + B2) * (1.0 - 1.0 / y) + (B1 - 2.0 * B2) * std::log(y) + B2 * (y - 1.0));
}

std::array<double, 3> stf_mass_fractions(double alpha, double beta) {
  if (!(alpha >= 1.0) || !(beta >= 0.0)) throw std::invalid_argument("STF mass ratios: need alpha >= 1, beta >= 0");
  const double f1 = 1.0 / alpha;                            // eq 5.6
  const double f2 = (1.0 / alpha) * (alpha - 1.0) / (beta + 1.0);  // eq 5.7
  const double f3 = beta * f2;                              // eq 5.8
  return {f1, f2, f3};
}

MixtureEos::MixtureEos(const std::vector<ConstituentLaw>& parts, const std::vector<double>& fractions,
                       double mu_max) {
  if (parts.empty() || parts.size() > static_cast<std::size_t>(max_parts) || parts.size() != fractions.size())
    throw std::invalid_argument("mixture EOS: 1 to 3 constituents, one mass fraction each");
  double sum = 0;
  for (double f : fractions) {
    if (!(f >= 0.0)) throw std::invalid_argument("mixture EOS: mass fractions must be >= 0");
    sum += f;
  }
  if (std::abs(sum - 1.0) > 1e-9) throw std::invalid_argument("mixture EOS: mass fractions must sum to 1");
  n_ = static_cast<int>(parts.size());
  double inv_rho = 0, cv = 0;
  for (int p = 0; p < n_; ++p) {
    law_[p] = parts[p];
    f_[p] = fractions[p] / sum;
    if (!(law_[p].rho0() > 0) || !(law_[p].specific_heat > 0))
      throw std::invalid_argument("mixture EOS: each constituent needs a reference density and specific heat > 0");
    inv_rho += f_[p] / law_[p].rho0();
    cv += f_[p] * law_[p].specific_heat;
  }
  rho0_ = 1.0 / inv_rho;  // eq 5.28
  cv_ = cv;               // eq 5.15
  for (int p = 0; p < n_; ++p) phi_[p] = f_[p] * rho0_ / law_[p].rho0();  // eq 5.19's f_k rho0 / rho_k0

  // Tables of the reference isentropes on mu_k = (k - k0) h, h = 0.002, k0 h = 0.6 (mu = 0 is a node, so the
  // tension/compression branches of eq 4.51/4.52 never share a cell).
  if (!(mu_max > 0.1)) throw std::invalid_argument("mixture EOS: mu_max must exceed 0.1");
  h_ = 0.002;
  inv_h_ = 1.0 / h_;
  k0_ = 300;
  nodes_ = k0_ + static_cast<int>(std::ceil(mu_max / h_)) + 1;
  const int stride = 4 * max_parts;
  table_.assign(static_cast<std::size_t>(nodes_) * stride, 0.0);
  // 5-point Gauss-Legendre on each cell for I(mu) = u_ref + int_0^mu a / (rho0 (1+x)^2 theta) dx;
  // u_s = theta I (the solution of the linear isentrope equation du/dmu = (a + b u)/(rho0 (1+mu)^2)).
  static const double gx[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640};
  static const double gw[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
                               0.2369268850561891};
  for (int p = 0; p < n_; ++p) {
    const ConstituentLaw& c = law_[p];
    const double r0 = c.rho0();
    auto integrand = [&](double x) { return c.a(x) / (r0 * (1.0 + x) * (1.0 + x) * c.isentrope_theta(x)); };
    auto cell = [&](double lo, double hi) {
      const double m = 0.5 * (lo + hi), r = 0.5 * (hi - lo);
      double s = 0;
      for (int q = 0; q < 5; ++q) s += gw[q] * integrand(m + r * gx[q]);
      return s * r;
    };
    auto store = [&](int k, double I) {
      const double mu = (k - k0_) * h_;
      const double th = c.isentrope_theta(mu);
      const double g = c.b(mu) / (r0 * (1.0 + mu) * (1.0 + mu));  // d ln theta / dmu
      const double us = th * I;
      double* t = &table_[static_cast<std::size_t>(k) * stride + 4 * p];
      t[0] = th;
      t[1] = th * g;
      t[2] = us;
      t[3] = c.pressure(mu, us) / (r0 * (1.0 + mu) * (1.0 + mu));  // the isentrope equation
    };
    const double I0 = c.reference_energy();
    store(k0_, I0);
    double I = I0;
    for (int k = k0_ + 1; k < nodes_; ++k) {
      I += cell((k - 1 - k0_) * h_, (k - k0_) * h_);
      store(k, I);
    }
    I = I0;
    for (int k = k0_ - 1; k >= 0; --k) {
      I -= cell((k - k0_) * h_, (k + 1 - k0_) * h_);
      store(k, I);
    }
  }
}

double MixtureEos::isentrope_energy(double mu) const {
  Lookup L;
  lookup(mu, L);
  double Us = 0;
  for (int p = 0; p < n_; ++p) Us += f_[p] * L.us[p];
  return Us;
}

double MixtureEos::temperature(double mu, double u, double T0) const {
  Lookup L;
  lookup(mu, L);
  double Us = 0, W = 0;
  for (int p = 0; p < n_; ++p) {
    Us += f_[p] * L.us[p];
    W += f_[p] * law_[p].specific_heat * L.th[p];
  }
  const double X = (u - Us) / W;  // = T0 (exp(sigma) - 1)
  // eq 5.26 with T_k = theta_k (T0 + X): T = (T0 + X) sum_k f_k c_vk theta_k / c_v
  return (T0 + X) * W / cv_;
}

}  // namespace weft
