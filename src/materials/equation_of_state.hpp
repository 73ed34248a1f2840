#pragma once
// The equation of state a material carries. A law is one small struct of parameters and pure
// functions (the `EosLaw` concept below); the library's:
//   MieGruneisen   eqs 4.50-4.53 (Kevlar KM-2, 4340 steel, Al 6061-T6, PEG 200)
//   PolynomialEos  eq 5.45 (silica, Table 5.1)
//   MixtureEos     eqs 5.1-5.28 (STF Kevlar: Kevlar + silica + PEG 200)
// EquationOfState::of(law) is the one place a law becomes an equation of state: it compiles the
// adapter below for that law (ARCHITECTURE.md "Adding an equation of state"). The loops that apply
// a law never name it: the compression stage makes one virtual call per block of particles
// (compression_steps), whose loop is the law's own, compiled with the law's functions inline; the
// scalar calls (pressure, stiffness, affine) are one virtual call each, outside the time step's
// loops.
#include <algorithm>
#include <concepts>
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include "materials/affine_in_energy.hpp"
#include "materials/compression_step.hpp"
#include "materials/mie_gruneisen.hpp"
#include "materials/mixture_eos.hpp"
#include "materials/polynomial_eos.hpp"

namespace weft {

// What a law supplies: P(mu, u), mu = rho/rho0 - 1 and u the specific internal energy; dP/dmu at
// fixed u; its affine form at a fixed compression (AffineInEnergy: P = a + b u, dP/dmu = da + db u,
// the same numbers as pressure() and stiffness()); and its reference density rho0.
template <class Law>
concept EosLaw = std::copy_constructible<Law> && requires(const Law& law, double mu, double u) {
  { law.pressure(mu, u) } -> std::same_as<double>;
  { law.stiffness(mu, u) } -> std::same_as<double>;
  { law.affine(mu) } -> std::same_as<AffineInEnergy>;
  { law.reference_density() } -> std::same_as<double>;
};
// Optional: the affine form at n compressions at once, where the law has a faster way than one
// affine() per compression (MixtureEos: its table look-ups as gathers, each constituent in a loop
// of its own). A law with one takes it in the compression stage, its coefficients first.
template <class Law>
concept EosWithAffineBatch = requires(const Law& law, const double* mu, std::size_t n, double* out) {
  law.affine_batch(mu, n, out, out, out, out);
};
// Optional: the law's derived values in one line, for the run's log (MixtureEos: its fractions,
// rho0, c_v and bulk modulus).
template <class Law>
concept EosWithDescription = requires(const Law& law) {
  { law.describe() } -> std::convertible_to<std::string>;
};

// The calls the solver makes on a law, whatever it is.
class EosInterface {
 public:
  virtual ~EosInterface() = default;
  virtual double pressure(double mu, double u) const = 0;
  virtual double stiffness(double mu, double u) const = 0;
  virtual AffineInEnergy affine(double mu) const = 0;
  virtual double reference_density() const = 0;
  // affine() at n compressions, into a, b, da and db.
  virtual void affine_batch(const double* mu, std::size_t n, double* a, double* b, double* da, double* db) const = 0;
  // A batch of compression steps (compression_step.hpp).
  virtual void compression_steps(const CompressionBatch& batch) const = 0;
  // One line of the law's derived values; empty where it has none to report.
  virtual std::string describe() const = 0;
};

// The interface for one law, written once for every law.
template <EosLaw Law>
class EosAdapter final : public EosInterface {
 public:
  explicit EosAdapter(Law law) : law_(std::move(law)) {}
  const Law& law() const { return law_; }

  double pressure(double mu, double u) const override { return law_.pressure(mu, u); }
  double stiffness(double mu, double u) const override { return law_.stiffness(mu, u); }
  AffineInEnergy affine(double mu) const override { return law_.affine(mu); }
  double reference_density() const override { return law_.reference_density(); }

  void affine_batch(const double* mu, std::size_t n, double* a, double* b, double* da, double* db) const override {
    if constexpr (EosWithAffineBatch<Law>) {
      law_.affine_batch(mu, n, a, b, da, db);
    } else {
      const Law L = law_;  // (a local copy: loads through a pointer do not vectorise)
#pragma omp simd
      for (std::size_t q = 0; q < n; ++q) {
        const AffineInEnergy c = L.affine(mu[q]);
        a[q] = c.a; b[q] = c.b; da[q] = c.da; db[q] = c.db;
      }
    }
  }

  void compression_steps(const CompressionBatch& s) const override {
    if constexpr (EosWithAffineBatch<Law>) {
      // the law's coefficients first, over the whole batch, then the steps
      const std::size_t n = s.n;
      const double *V = s.V, *V_ref = s.V_ref;
      double *mu = s.mu, *a = s.a, *b = s.b, *da = s.da, *db = s.db;
#pragma omp simd simdlen(8)
      for (std::size_t c = 0; c < n; ++c) mu[c] = V_ref[c] / V[c] - 1.0;  // eq 4.53
      law_.affine_batch(mu, n, a, b, da, db);
      weft::compression_steps(s, [&](std::size_t c, double) { return AffineLawAt{{a[c], b[c], da[c], db[c]}}; });
    } else {
      // the law evaluated inside the step loop: its affine form at each lane's mu in registers,
      // no pass over the stage to store and reload the coefficients
      const Law L = law_;  // (a local copy: loads through a pointer do not vectorise)
      weft::compression_steps(s, [&](std::size_t, double mu) { return AffineLawAt{L.affine(mu)}; });
    }
  }

  std::string describe() const override {
    if constexpr (EosWithDescription<Law>)
      return law_.describe();
    else
      return {};
  }

 private:
  Law law_;
};

// A material's equation of state: any law, by value (copies share the one immutable law).
class EquationOfState {
 public:
  // A Mie-Grueneisen law with all parameters zero (no pressure), until a material sets its own.
  EquationOfState() : law_(zero_law()) {}
  // The law as an equation of state (the one construction point).
  template <EosLaw Law>
  static EquationOfState of(Law law) {
    return EquationOfState(std::make_shared<const EosAdapter<Law>>(std::move(law)));
  }

  double pressure(double mu, double u) const { return law_->pressure(mu, u); }
  // The contact pressure: particles only push (model.md "Contact and compression").
  double clipped_pressure(double mu, double u) const { return std::max(0.0, pressure(mu, u)); }
  double stiffness(double mu, double u) const { return law_->stiffness(mu, u); }
  AffineInEnergy affine(double mu) const { return law_->affine(mu); }
  double reference_density() const { return law_->reference_density(); }
  void affine_batch(const double* mu, std::size_t n, double* a, double* b, double* da, double* db) const {
    law_->affine_batch(mu, n, a, b, da, db);
  }
  void compression_steps(const CompressionBatch& batch) const { law_->compression_steps(batch); }
  std::string describe() const { return law_->describe(); }

  // The law, where it is a Law (nullptr otherwise): for building one law from another's
  // parameters (stf_kevlar's constituents) and for tests, never for choosing what a loop does.
  template <class Law>
  const Law* as() const {
    const auto* adapter = dynamic_cast<const EosAdapter<Law>*>(law_.get());
    return adapter ? &adapter->law() : nullptr;
  }
  template <class Law>
  const Law& law() const {
    if (const Law* l = as<Law>()) return *l;
    throw std::logic_error("equation of state: the material carries another law");
  }

 private:
  explicit EquationOfState(std::shared_ptr<const EosInterface> law) : law_(std::move(law)) {}
  static const std::shared_ptr<const EosInterface>& zero_law() {
    static const std::shared_ptr<const EosInterface> zero = std::make_shared<const EosAdapter<MieGruneisen>>(MieGruneisen{});
    return zero;
  }
  std::shared_ptr<const EosInterface> law_;
};

}  // namespace weft
