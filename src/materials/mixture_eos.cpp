#include "materials/mixture_eos.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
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

namespace {
// affine()'s constituent law over a chunk, with the law's form chosen once for the chunk.
template <class Law>
void add_constituent(const Law law, std::size_t n, const double* mu, double phi, double c, const double* th,
                     const double* dth, const double* us, const double* dus, const double* X0, const double* X1,
                     const double* dX0, const double* dX1, double* a, double* b, double* da, double* db) {
#pragma omp simd
  for (std::size_t q = 0; q < n; ++q) {
    const double uk0 = us[q] + c * th[q] * X0[q], uk1 = c * th[q] * X1[q];
    const double dk0 = dus[q] + c * (dth[q] * X0[q] + th[q] * dX0[q]);
    const double dk1 = c * (dth[q] * X1[q] + th[q] * dX1[q]);
    const AffineInEnergy k = law.affine(mu[q]);
    a[q] += phi * (k.a + k.b * uk0);
    b[q] += phi * k.b * uk1;
    da[q] += phi * (k.da + k.db * uk0 + k.b * dk0);
    db[q] += phi * (k.db * uk1 + k.b * dk1);
  }
}
}  // namespace

void MixtureEos::affine_batch(const double* mu, std::size_t n, double* a, double* b, double* da, double* db) const {
  constexpr std::size_t kChunk = 16;
  const int stride = 4 * max_parts;
  const int nodes = nodes_, k0 = k0_;  // (locals: loads through `this` do not vectorise)
  const double h = h_, inv_h = inv_h_;
  for (std::size_t c0 = 0; c0 < n; c0 += kChunk) {
    const std::size_t m = std::min(kChunk, n - c0);
    const double* x_mu = mu + c0;
    alignas(64) std::int32_t cell[kChunk];
    // the look-up's weights: value = wy0 y0 + wd0 d0 + wy1 y1 + wd1 d1 of the cell's two nodes,
    // derivative = gy (y0 - y1) + gd0 d0 + gd1 d1; beyond the table, linear from its end node
    alignas(64) double wy0[kChunk], wd0[kChunk], wy1[kChunk], wd1[kChunk], gy[kChunk], gd0[kChunk], gd1[kChunk];
#pragma omp simd
    for (std::size_t q = 0; q < m; ++q) {
      const double x = x_mu[q] * inv_h + k0;
      const bool inside = x >= 0.0 && x <= nodes - 1;  // (false for NaN, as in lookup())
      const bool above = x > 0.0;
      int k = static_cast<int>(inside ? x : 0.0);
      k = k > nodes - 2 ? nodes - 2 : k;
      const double s = x - k, s2 = s * s, s3 = s2 * s;
      const int end = above ? nodes - 1 : 0;
      const double dmu = x_mu[q] - (end - k0) * h;
      cell[q] = inside ? k : (above ? nodes - 2 : 0);
      wy0[q] = inside ? 2 * s3 - 3 * s2 + 1 : (above ? 0.0 : 1.0);
      wd0[q] = inside ? (s3 - 2 * s2 + s) * h : (above ? 0.0 : dmu);
      wy1[q] = inside ? -2 * s3 + 3 * s2 : (above ? 1.0 : 0.0);
      wd1[q] = inside ? (s3 - s2) * h : (above ? dmu : 0.0);
      gy[q] = inside ? (6 * s2 - 6 * s) * inv_h : 0.0;
      gd0[q] = inside ? 3 * s2 - 4 * s + 1 : (above ? 0.0 : 1.0);
      gd1[q] = inside ? 3 * s2 - 2 * s : (above ? 1.0 : 0.0);
    }
    alignas(64) double th[max_parts][kChunk], dth[max_parts][kChunk], us[max_parts][kChunk], dus[max_parts][kChunk];
    alignas(64) double Us[kChunk] = {}, W[kChunk] = {}, dUs[kChunk] = {}, dW[kChunk] = {};
    for (int p = 0; p < n_; ++p) {
      const double f = f_[p], fc = f_[p] * law_[p].specific_heat;
      const double* t = table_.data();
#pragma omp simd
      for (std::size_t q = 0; q < m; ++q) {
        const std::int32_t j = cell[q] * stride + 4 * p, j1 = j + stride;  // (indices: gathers)
        const double y0 = t[j], d0 = t[j + 1], y1 = t[j1], d1 = t[j1 + 1];
        const double v0 = t[j + 2], e0 = t[j + 3], v1 = t[j1 + 2], e1 = t[j1 + 3];
        th[p][q] = wy0[q] * y0 + wd0[q] * d0 + wy1[q] * y1 + wd1[q] * d1;
        dth[p][q] = gy[q] * (y0 - y1) + gd0[q] * d0 + gd1[q] * d1;
        us[p][q] = wy0[q] * v0 + wd0[q] * e0 + wy1[q] * v1 + wd1[q] * e1;
        dus[p][q] = gy[q] * (v0 - v1) + gd0[q] * e0 + gd1[q] * e1;
        Us[q] += f * us[p][q];
        W[q] += fc * th[p][q];
        dUs[q] += f * dus[p][q];
        dW[q] += fc * dth[p][q];
      }
    }
    alignas(64) double X0[kChunk], X1[kChunk], dX0[kChunk], dX1[kChunk];
    double* ra = a + c0;
    double* rb = b + c0;
    double* rda = da + c0;
    double* rdb = db + c0;
#pragma omp simd
    for (std::size_t q = 0; q < m; ++q) {
      X1[q] = 1.0 / W[q];
      X0[q] = -Us[q] * X1[q];
      dX0[q] = -(dUs[q] + X0[q] * dW[q]) * X1[q];
      dX1[q] = -dW[q] * X1[q] * X1[q];
      ra[q] = rb[q] = rda[q] = rdb[q] = 0.0;
    }
    for (int p = 0; p < n_; ++p) {
      const ConstituentLaw& L = law_[p];
      if (L.form == ConstituentLaw::Form::polynomial)
        add_constituent(L.poly, m, x_mu, phi_[p], L.specific_heat, th[p], dth[p], us[p], dus[p], X0, X1, dX0, dX1, ra,
                        rb, rda, rdb);
      else
        add_constituent(L.mg, m, x_mu, phi_[p], L.specific_heat, th[p], dth[p], us[p], dus[p], X0, X1, dX0, dX1, ra,
                        rb, rda, rdb);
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

}  // namespace weft
