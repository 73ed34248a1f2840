#pragma once
// Residual-velocity correlation of the reference dissertation, section 2.5 and Appendix A:
//
//   Vr = Vi (1 - exp(-beta (Vi/alpha - 1)) - V0/Vi)      (eq 2.1 = A.1)   for Vi > V50,
//   Vr = 0                                                                  for Vi <= V50,
//
// with the ballistic limit V50 the root of eq 2.1 (eq 2.6). Two ways to obtain (alpha, beta):
//
//  * "reference": the dissertation's own procedure (eqs 2.2-2.4 = A.2-A.4). V0 and V50 are
//    prescribed; alpha is computed point by point from eqs 2.2/2.3 and averaged, beta follows
//    from eq 2.4 (which makes eq 2.1 vanish exactly at the prescribed V50).
//  * "least_squares": a Levenberg-Marquardt fit of eq 2.1 to the measured Vr of all points of a
//    group (non-penetrations, Vr = 0, included; the model predicts 0 below its own V50). The
//    fit is parameterised by (alpha, beta) with V0 held fixed; V50 is not a free parameter but
//    follows from eq 2.6, so the three reported values are always mutually consistent.
//    V0 is held fixed because it only sets the high-speed offset Vi - Vr -> V0, which the
//    data (all within a few V50 of the limit) determine poorly and which trades off against
//    alpha and beta; the reference itself chose V0 by hand ("selected and proportionally
//    scaled based on the number of layers", section 2.5.1) rather than fitting it.
//
// Constrained fits with intervals (fit_constrained, the default of `weft fit`; docs/analysis.md):
// eq 2.1 or the Lambert-Jonas form Vr = a (Vi^p - V50^p)^(1/p), fitted by least squares with
// V0 >= 0, beta > 0 (0 < a <= 1, 1 <= p <= 20), and V50 held between the highest stop and the
// lowest perforation where a group has both. Each V50 comes with a 95 % profile-likelihood
// interval; a side the shots do not bound (no stop: the lower side; no perforation: the upper
// side) is left open. Optionally one fit across layer counts ("joint"): the curve of L layers is
// that of the lowest layer count with every velocity scaled by (L / L_min)^n, so V0, alpha and
// V50 (eq 2.1) or V50 (Lambert-Jonas) grow as L^n with one fitted exponent n in [0, 2].
//
// Units: all velocities m/s; beta is dimensionless.
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace weft::analysis {

// Bad input: unreadable or malformed CSV files, missing V0/V50 for the reference procedure,
// an unknown method name, a group with nothing to fit. The message is one sentence; for file
// problems it names the file and, where there is one, the line.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One impact test: number of fabric layers, impact and residual velocity, and an optional
// group label (e.g. boundary condition) so that different configurations are fitted apart.
// `outcome` is the file's outcome column where it has one (weft's sweep.csv): a row whose
// outcome is neither "perforated" nor "stopped" (a run still in contact at its end time) has no
// residual velocity and is skipped by the fits like an invalid point.
struct ImpactPoint {
  int layers = 0;
  double vi_m_s = 0;
  double vr_m_s = 0;
  std::string group;
  std::string outcome;
};

// Reads impact points from a CSV file (see /work/shared/reference/data/fsp_two_fixed_two_free.csv).
// The first line that is neither blank nor a comment is the header; it must contain the
// columns `layers`, `vi_m_s` and `vr_m_s` (any order, names case-insensitive, other columns
// ignored; `vr_column` names another residual-velocity column, e.g. vr_exp_m_s). A column
// `group` (or, failing that, `type`) supplies ImpactPoint::group, else the group is "", and a
// column `outcome` ImpactPoint::outcome. Lines whose first non-blank character is '#' are comments; blank lines are
// skipped. Fields are trimmed and one pair of surrounding double quotes is removed; quoted
// commas are not supported. `layers` must be an integer, `vi_m_s`/`vr_m_s` numbers.
// Throws InputError naming the file and line on a missing file, a missing column, a short row,
// or a value that does not parse.
std::vector<ImpactPoint> read_impact_csv(const std::string& path, const std::string& vr_column = "vr_m_s");

// One shot recorded by its outcome only (outcome_fit.hpp).
struct OutcomeShot {
  int layers = 0;  // 0 where the file has no layers column
  double vi_m_s = 0;
  bool perforated = false;
  bool decided = true;  // false: the row's outcome was neither (a run still in contact at its end time)
  std::string group;
};

// Reads shots for the outcome fits: a header with `vi_m_s` and either an `outcome` column
// (perforated / complete / 1 against stopped / partial / 0, any case; any other value, e.g.
// weft's in_contact_at_end, is undecided: decided = false) or a residual-velocity column
// `vr_column` (perforated where Vr > 0); `layers`, and `group` or `type`, optional. The outcome
// column wins where there are both. Same comment, blank-line and error rules as read_impact_csv.
std::vector<OutcomeShot> read_outcome_csv(const std::string& path, const std::string& vr_column = "vr_m_s");

// Reads prescribed V0 and V50 per layer count from a CSV with columns `layers`, `v0_m_s`,
// `v50_m_s` (other columns, e.g. alpha_m_s and beta, ignored), the format of
// /work/shared/reference/data/fsp_two_fixed_two_free_fit.csv. Returns layers -> (V0, V50).
// Same comment/blank-line rules and errors as read_impact_csv; a repeated layer count is an
// error too.
std::map<int, std::pair<double, double>> read_v0_v50_csv(const std::string& path);

// Eq 2.1, clipped: the residual velocity for impact speed `vi`. Returns 0 for vi <= V50
// (where the expression of eq 2.1 is non-positive: it is negative for all vi <= alpha and
// increases monotonically above alpha, so V50 is its only root) and the expression otherwise.
// Requires v0 >= 0, alpha > 0, beta > 0 (all finite); returns NaN otherwise or for a
// non-finite vi.
double correlation_vr(double vi, double v0, double alpha, double beta);

// Ballistic limit: the root V50 > V0 of eq 2.6, V50 = alpha - (alpha/beta) ln(1 - V0/V50),
// i.e. the speed where eq 2.1 gives Vr = 0. Found by bisection on eq 2.1 from the bracket
// [max(alpha, V0), ...] to full double precision; always max(alpha, V0) <= V50 (V50 = alpha
// exactly when V0 = 0). Same parameter requirements as correlation_vr (NaN otherwise).
double correlation_v50(double v0, double alpha, double beta);

// Lambert-Jonas: Vr = a (Vi^p - V50^p)^(1/p) above V50, 0 below (a > 0, p > 0).
double lambert_jonas_vr(double vi, double v50, double a, double p);

// Method names accepted by fit_all and written to CorrelationFit::method.
inline constexpr std::string_view kMethodReference = "reference";
inline constexpr std::string_view kMethodLeastSquares = "least_squares";
// Model names of the constrained fits (CorrelationFit::model).
inline constexpr std::string_view kModelEq21 = "eq21";
inline constexpr std::string_view kModelLambertJonas = "lambert_jonas";

// The 95 % interval of a constrained fit's V50 (fit_constrained). Limits are NaN where open.
struct V50Interval {
  bool computed = false;  // false for the reference procedure and the plain least-squares fits
  // Reported limits: the lower one only where the shots include a stop, the upper one only where
  // they include a perforation.
  double low = std::numeric_limits<double>::quiet_NaN(), high = std::numeric_limits<double>::quiet_NaN();
  // The profile-likelihood interval over the whole allowed range of V50, whatever the outcomes:
  // without a stop its lower limit rests on eq 2.1's (or Lambert-Jonas') shape below the lowest shot.
  double model_low = std::numeric_limits<double>::quiet_NaN(), model_high = std::numeric_limits<double>::quiet_NaN();
  bool determined = false;  // the fit's V50 is bounded on both sides (by the profile or the bracket)
  double highest_stop = std::numeric_limits<double>::quiet_NaN();        // NaN: no stop
  double lowest_perforation = std::numeric_limits<double>::quiet_NaN();  // NaN: no perforation
  bool bracketed = false;   // stops and perforations: V50 held between the two speeds
  int dof = 0;              // points - fitted parameters (the profile needs dof >= 1)
  std::string bounds = "none";  // "two-sided", "upper only", "lower only" or "none"
  std::string note;             // one sentence on what bounds V50
};

// Result of one fit of eq 2.1 to one (layers, group). Uncertainties are one standard error;
// NaN means "not available" (written as null by to_json), see uncertainties_available().
struct CorrelationFit {
  int layers = 0;       // layer count of the points; 0 if the points mixed layer counts
  std::string group;    // group of the points; "mixed" if they mixed groups
  std::string method;   // kMethodReference or kMethodLeastSquares
  std::string model = std::string(kModelEq21);  // kModelEq21 or kModelLambertJonas
  double v0_m_s = 0, alpha_m_s = 0, beta = 0, v50_m_s = 0;  // eq 2.1 (NaN for Lambert-Jonas)
  double lj_a = std::numeric_limits<double>::quiet_NaN();  // Lambert-Jonas a and p (NaN for eq 2.1)
  double lj_p = std::numeric_limits<double>::quiet_NaN();
  double rms_m_s = 0;   // RMS over the group's points of (Vr measured - correlation_vr)
  double alpha_se = 0, beta_se = 0, v50_se = 0;
  int points_used = 0;     // points that entered the estimate
  int points_skipped = 0;  // points of the group that did not (see each method)
  bool joint = false;      // one fit across layer counts (fit_constrained_all with joint)
  double joint_exponent = std::numeric_limits<double>::quiet_NaN();  // n of the (L / L_min)^n scaling
  V50Interval interval;    // computed by the constrained fits only
};

// The reference procedure (eqs 2.2-2.4 = A.2-A.4) on one group of points, with prescribed
// 0 < V0 < V50 (else InputError). For each point with Vr > 0:
//     lambda = ln(1 - Vr/Vi - V0/Vi) / ln(1 - V0/V50)                      (eq 2.3 = A.3)
//     alpha_i = (lambda V50 - Vi) / (lambda - 1)                            (eq 2.2 = A.4)
// alpha = mean of alpha_i; beta = -ln(1 - V0/V50) / (V50/alpha - 1)         (eq 2.4 = A.2).
// Points whose log argument 1 - Vr/Vi - V0/Vi is non-positive (or with lambda = 1) are
// skipped; points_skipped counts them together with non-penetrations (Vr <= 0) and invalid
// points (non-finite, Vi <= 0 or Vr < 0), so points_used + points_skipped = points.size().
// v50_m_s is the prescribed V50 (eq 2.4 makes eq 2.6 hold for it). alpha_se is the standard
// error of the mean of the alpha_i (NaN for fewer than 2), beta_se is alpha_se propagated
// through eq 2.4, v50_se is NaN (V50 is prescribed, not estimated). rms_m_s uses all valid
// points. Throws InputError if no point yields an alpha_i or if alpha >= V50.
CorrelationFit fit_reference_procedure(const std::vector<ImpactPoint>& points, double v0,
                                       double v50);

// Least-squares fit of eq 2.1 with V0 >= 0 fixed (see the top of this file for why):
// minimises sum_i (Vr_i - correlation_vr(Vi_i, V0, alpha, beta))^2 over (alpha, beta) by
// Levenberg-Marquardt with the analytic Jacobian, started from the best few nodes of a coarse
// (alpha, beta) grid; the lowest final sum wins. V50 = correlation_v50(V0, alpha, beta).
// Standard errors: covariance (J^T J)^-1 s^2 with s^2 = RSS/(n - p), n the valid points, p = 2;
// V50's by propagating that covariance through eq 2.6 with a central-difference gradient.
// With n <= p (or a singular J^T J, e.g. when no point penetrates) the standard errors are
// NaN. Invalid points (non-finite, Vi <= 0 or Vr < 0) are skipped and counted. Throws
// InputError for a negative V0 or if no valid point remains.
// The minimum may lie on the edge of the parameter space. Example: the 1-layer data of
// fsp_two_fixed_two_free.csv with V0 = 36 m/s (all impacts well above V50) have no interior
// minimum; the sum of squares falls steadily as alpha, beta -> 0 with beta/alpha -> 0.0102 s/m,
// the limit where eq 2.1 becomes Vr = Vi (1 - exp(-k Vi)) - V0. The fit then returns alpha and
// beta of order 1e-10 with NaN standard errors (J^T J singular). uncertainties_available()
// tells such a result from a well-determined one.
CorrelationFit fit_least_squares(const std::vector<ImpactPoint>& points, double v0);

// As fit_least_squares but with V0 >= 0 a third free parameter (p = 3; the grid then spans
// V0 too). The standard errors of alpha, beta and V50 include V0's uncertainty.
CorrelationFit fit_least_squares_free_v0(const std::vector<ImpactPoint>& points);

// Groups `points` by (layers, group), fits each group with `method` ("reference" or
// "least_squares"; anything else is an InputError) and returns the fits sorted by layers,
// then group.
//  * "reference": `v0` and `v50` are both required (InputError otherwise) and used for every
//    group. Use the per-layer overloads below for the reference's layer-dependent values.
//  * "least_squares": the constrained fit of eq 2.1 with its V50 interval (fit_constrained;
//    its optimum is that of fit_least_squares / fit_least_squares_free_v0 wherever that lies
//    in the allowed range of V50). With `v0` given, V0 is held at that value. Without
//    it a group of at least 4 valid points fits V0 as well and a
//    smaller group uses V0 = 0. The reference's V0 (36, 44, 60 m/s for 1, 2, 4 layers in
//    fsp_two_fixed_two_free_fit.csv) is not proportional to the layer count, so there is no
//    layer-scaling rule to fall back on. `v50` is ignored: V50 follows from the fit (eq 2.6).
std::vector<CorrelationFit> fit_all(const std::vector<ImpactPoint>& points,
                                    const std::string& method,
                                    std::optional<double> v0 = std::nullopt,
                                    std::optional<double> v50 = std::nullopt);

// As above with V0 and V50 per layer count, e.g. from read_v0_v50_csv. Every layer count in
// `points` must be present (InputError otherwise). "reference" uses both values;
// "least_squares" holds V0 fixed at the given value and ignores V50.
std::vector<CorrelationFit> fit_all(const std::vector<ImpactPoint>& points,
                                    const std::string& method,
                                    const std::map<int, std::pair<double, double>>& v0_v50_by_layers);

// Convenience: fit_all(points, method, read_v0_v50_csv(v0_v50_csv_path)).
std::vector<CorrelationFit> fit_all(const std::vector<ImpactPoint>& points,
                                    const std::string& method,
                                    const std::string& v0_v50_csv_path);

// Options of the constrained fits.
struct ConstrainedFitOptions {
  std::string model = std::string(kModelEq21);  // kModelEq21 or kModelLambertJonas
  std::optional<double> v0;  // eq 2.1, one group: V0 held at this value; unset: V0 free with at
                             // least 4 valid points, else V0 = 0 (as fit_all)
  bool joint = false;        // one fit per group label across all its layer counts
};

// Constrained least-squares fit of one group of points (one layer count), with the 95 % interval
// of V50 (V50Interval; docs/analysis.md "Intervals"). The interval is the profile likelihood's:
// the sum of squares minimised over the other parameters with V50 held, RSS_p(V50), and the
// V50s where RSS_p <= RSS_min (1 + F(1, n - p; 0.95) / (n - p)), the likelihood-ratio interval
// of Gaussian residuals of unknown variance with the small-sample F cut (exact for a linear
// model). V50 is searched between 0.01 x the lowest and 1.25 x the highest impact speed, or
// within the bracket. A group without a perforation is not fitted (parameters NaN): its
// interval is V50 > highest stop. Invalid points are skipped and counted. Throws InputError for
// an unknown model, a negative V0, or no valid point.
CorrelationFit fit_constrained(const std::vector<ImpactPoint>& points, const ConstrainedFitOptions& options);

// Groups the points by (layers, group) and fits each with fit_constrained; with options.joint,
// groups by the group label only and fits all its layer counts at once (see the top of this
// file), returning one CorrelationFit per layer count (joint = true). Sorted by layers, group.
// InputError for --v0 with a joint fit.
std::vector<CorrelationFit> fit_constrained_all(const std::vector<ImpactPoint>& points,
                                                const ConstrainedFitOptions& options);

// True when alpha_se and beta_se are both available (finite). v50_se may still be NaN for
// the reference procedure, whose V50 is prescribed.
bool uncertainties_available(const CorrelationFit& fit);

// JSON object with keys layers, group, method, v0_m_s, alpha_m_s, beta, v50_m_s, rms_m_s,
// alpha_se_m_s, beta_se, v50_se_m_s, points_used, points_skipped; NaN values are null. A
// constrained fit (interval.computed) adds model, v50_fit_m_s (the fitted root, always), lj_a,
// lj_p, joint, joint_exponent, v50_ci95_m_s [low, high], v50_model_ci95_m_s, v50_bounds,
// highest_stop_m_s, lowest_perforation_m_s, dof, interval_method and note; its v50_m_s is the
// fitted V50 only where interval.determined and a side is bounded, else null.
nlohmann::json to_json(const CorrelationFit& fit);

}  // namespace weft::analysis
