#pragma once
// Small numerical tools shared by the fits with intervals (residual_velocity_fit.*,
// outcome_fit.*): a Nelder-Mead minimiser in a box, a golden-section search, and the quantiles
// the 95 % intervals need (Student's t, the standard normal).
#include <functional>
#include <vector>

namespace weft::analysis {

// Minimises f over the box lo <= x <= hi (element-wise) by Nelder-Mead, started from x (which
// is clamped into the box) with an initial simplex of `step` times the box width per
// coordinate. Points outside the box are evaluated at their projection onto it, so the simplex
// can lean on a face of the box. f may return +infinity for infeasible points. Stops when the
// simplex's values agree to `ftol` (relative, plus 1e-300 absolute) and its extent is below
// `xtol` times the box width, or after max_evals evaluations. Returns the best value; x is set
// to the (clamped) best point.
double minimise_in_box(const std::function<double(const std::vector<double>&)>& f, std::vector<double>& x,
                       const std::vector<double>& lo, const std::vector<double>& hi, double step = 0.1,
                       double ftol = 1e-13, double xtol = 1e-10, int max_evals = 0);

// Minimises a unimodal g on [a, b] by golden-section search to a bracket narrower than
// tol * (|a| + |b|) (at most 200 iterations); returns the abscissa and sets g_min.
double golden_section_min(const std::function<double(double)>& g, double a, double b, double tol, double& g_min);

// Quantile of Student's t distribution with `dof` > 0 degrees of freedom (p in (0, 1)), by
// bisection on the cumulative distribution (regularised incomplete beta function), to about 1e-12.
double student_t_quantile(double p, double dof);

// The 95 % point of the F(1, dof) distribution: t_{0.975, dof}^2.
double f1_quantile_95(double dof);

// The chi-squared(1) 95 % point, 3.841458820694124: the likelihood-ratio cut of a 95 % interval.
inline constexpr double kChi2One95 = 3.841458820694124;

// The standard normal CDF and quantile (quantile by bisection, to about 1e-14).
double normal_cdf(double x);
double normal_quantile(double p);

// log Phi(x), accurate also far in the lower tail (where Phi underflows).
double log_normal_cdf(double x);

}  // namespace weft::analysis
