#include "materials/mixture_eos.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

#include <fmt/format.h>

#include "core/units.hpp"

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

void MixtureEos::affine_batch(const double* mu, std::size_t n, double* a, double* b, double* da, double* db) const {
  constexpr std::size_t kChunk = 16;
  const int stride = 4 * max_parts;
  const int nodes = nodes_, k0 = k0_;  // (locals: loads through `this` do not vectorise)
  const double h = h_, inv_h = inv_h_;
  for (std::size_t c0 = 0; c0 < n; c0 += kChunk) {
    const std::size_t m = std::min(kChunk, n - c0);
    const double* x_mu = mu + c0;
    alignas(64) std::int32_t cell[kChunk];  // (the chunk's CellWeights, one array per field)
    alignas(64) double wy0[kChunk], wd0[kChunk], wy1[kChunk], wd1[kChunk], gy[kChunk], gd0[kChunk], gd1[kChunk];
#pragma omp simd
    for (std::size_t q = 0; q < m; ++q) {
      const CellWeights w = cell_weights(x_mu[q], nodes, k0, h, inv_h);
      cell[q] = w.cell;
      wy0[q] = w.wy0; wd0[q] = w.wd0; wy1[q] = w.wy1; wd1[q] = w.wd1;
      gy[q] = w.gy; gd0[q] = w.gd0; gd1[q] = w.gd1;
    }
    // each constituent's look-up, and the sums of sums()
    alignas(64) double th[max_parts][kChunk], dth[max_parts][kChunk], us[max_parts][kChunk], dus[max_parts][kChunk];
    alignas(64) double Us[kChunk] = {}, W[kChunk] = {}, dUs[kChunk] = {}, dW[kChunk] = {};
    for (int p = 0; p < n_; ++p) {
      const double f = f_[p], fc = f_[p] * law_[p].specific_heat;
      const double* t = table_.data();
#pragma omp simd
      for (std::size_t q = 0; q < m; ++q) {
        const CellWeights w{cell[q], wy0[q], wd0[q], wy1[q], wd1[q], gy[q], gd0[q], gd1[q]};
        const std::int32_t j = cell[q] * stride + 4 * p, j1 = j + stride;  // (indices: gathers)
        interpolate(w, t[j], t[j + 1], t[j1], t[j1 + 1], th[p][q], dth[p][q]);
        interpolate(w, t[j + 2], t[j + 3], t[j1 + 2], t[j1 + 3], us[p][q], dus[p][q]);
        Us[q] += f * us[p][q];
        W[q] += fc * th[p][q];
        dUs[q] += f * dus[p][q];
        dW[q] += fc * dth[p][q];
      }
    }
    alignas(64) double X0[kChunk], X1[kChunk], dX0[kChunk], dX1[kChunk];  // (the SplitCoefficients)
#pragma omp simd
    for (std::size_t q = 0; q < m; ++q) {
      const SplitCoefficients x = split_coefficients({Us[q], W[q], dUs[q], dW[q]});
      X0[q] = x.X0; X1[q] = x.X1; dX0[q] = x.dX0; dX1[q] = x.dX1;
    }
    // each constituent's share, its law's form chosen once for the chunk
    double* ra = a + c0;
    double* rb = b + c0;
    double* rda = da + c0;
    double* rdb = db + c0;
    for (std::size_t q = 0; q < m; ++q) ra[q] = rb[q] = rda[q] = rdb[q] = 0.0;
    for (int p = 0; p < n_; ++p) {
      const double phi = phi_[p], c = law_[p].specific_heat;
      auto add = [&](const auto law) {
#pragma omp simd
        for (std::size_t q = 0; q < m; ++q) {
          AffineInEnergy r{ra[q], rb[q], rda[q], rdb[q]};
          add_share(r, law.affine(x_mu[q]), phi, c, th[p][q], dth[p][q], us[p][q], dus[p][q],
                    {X0[q], X1[q], dX0[q], dX1[q]});
          ra[q] = r.a; rb[q] = r.b; rda[q] = r.da; rdb[q] = r.db;
        }
      };
      if (law_[p].form == ConstituentLaw::Form::polynomial)
        add(law_[p].poly);
      else
        add(law_[p].mg);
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
  const Sums S = sums(L);
  const double Us = S.Us, W = S.W;
  const double X = (u - Us) / W;  // = T0 (exp(sigma) - 1)
  // eq 5.26 with T_k = theta_k (T0 + X): T = (T0 + X) sum_k f_k c_vk theta_k / c_v
  return (T0 + X) * W / cv_;
}

std::string MixtureEos::describe() const {
  std::string parts;
  for (int k = 0; k < n_; ++k)
    parts += fmt::format("{}{} f {:.4f} phi {:.4f}", k ? ", " : "", law_[k].name, f_[k], phi_[k]);
  return fmt::format("mixture EOS (eqs 5.1-5.28): {} | rho0 {:.5f} g/cm3, c_v {:.6f} Mbar cm3/(g kK), bulk modulus "
                     "{:.5f} Mbar",
                     parts, rho0_, cv_ / units::per_kilokelvin_to_per_kelvin, stiffness(0.0, 0.0));
}

}  // namespace weft
