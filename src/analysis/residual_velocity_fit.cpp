// Residual-velocity correlation (reference section 2.5, Appendix A): CSV input, eq 2.1/2.6
// evaluation, the reference's fitting procedure (eqs 2.2-2.4) and a least-squares fit.
#include "analysis/residual_velocity_fit.hpp"

#include "analysis/likelihood.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <numeric>
#include <system_error>
#include <tuple>

#include <fmt/format.h>

namespace weft::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------------
// CSV reading
// ---------------------------------------------------------------------------------------------

std::string_view trim_space(std::string_view s) {
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  std::size_t b = 0, e = s.size();
  while (b < e && is_space(s[b])) ++b;
  while (e > b && is_space(s[e - 1])) --e;
  return s.substr(b, e - b);
}

// A field: surrounding blanks and one pair of surrounding double quotes removed.
std::string clean_field(std::string_view s) {
  s = trim_space(s);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = trim_space(s.substr(1, s.size() - 2));
  return std::string(s);
}

std::string lower(std::string s) {
  for (char& c : s) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return s;
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(clean_field(std::string_view(line).substr(start, comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}

struct CsvRow {
  int line = 0;  // 1-based line number in the file
  std::vector<std::string> fields;
};

// A CSV file split into its header and data rows; blank lines and '#' comments dropped.
struct CsvTable {
  std::string path;
  int header_line = 0;
  std::vector<std::string> header;  // lower-cased column names
  std::vector<CsvRow> rows;

  // Index of the first column among `names` present in the header, if any.
  std::optional<std::size_t> find_column(std::initializer_list<std::string_view> names) const {
    for (std::string_view name : names) {
      const auto it = std::find(header.begin(), header.end(), name);
      if (it != header.end()) return static_cast<std::size_t>(it - header.begin());
    }
    return std::nullopt;
  }

  std::size_t require_column(std::string_view name) const {
    if (auto c = find_column({name})) return *c;
    throw InputError(fmt::format("CSV file '{}' has no column '{}' in its header on line {}.",
                                 path, name, header_line));
  }

  // Field `col` of `row`, or an error if the row is too short.
  const std::string& field(const CsvRow& row, std::size_t col) const {
    if (col >= row.fields.size()) {
      throw InputError(fmt::format(
          "CSV file '{}' line {} has {} fields, too few for column '{}' (field {}).", path,
          row.line, row.fields.size(), header[col], col + 1));
    }
    return row.fields[col];
  }

  double number(const CsvRow& row, std::size_t col) const {
    const std::string& s = field(row, col);
    double value = 0;
    const char* begin = s.data();
    if (!s.empty() && s.front() == '+') ++begin;  // from_chars does not accept a leading '+'
    const char* end = s.data() + s.size();
    const auto [ptr, ec] = std::from_chars(begin, end, value);
    if (s.empty() || ec != std::errc() || ptr != end || !std::isfinite(value)) {
      throw InputError(fmt::format(
          "CSV file '{}' line {}: value '{}' in column '{}' is not a finite number.", path,
          row.line, s, header[col]));
    }
    return value;
  }

  int integer(const CsvRow& row, std::size_t col) const {
    const std::string& s = field(row, col);
    int value = 0;
    const char* begin = s.data();
    if (!s.empty() && s.front() == '+') ++begin;  // from_chars does not accept a leading '+'
    const char* end = s.data() + s.size();
    const auto [ptr, ec] = std::from_chars(begin, end, value);
    if (s.empty() || ec != std::errc() || ptr != end) {
      throw InputError(fmt::format(
          "CSV file '{}' line {}: value '{}' in column '{}' is not an integer.", path, row.line,
          s, header[col]));
    }
    return value;
  }
};

CsvTable read_csv_table(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("cannot open CSV file '{}'.", path));
  CsvTable table;
  table.path = path;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view t = trim_space(line);
    if (t.empty() || t.front() == '#') continue;
    if (table.header_line == 0) {
      table.header_line = line_no;
      for (std::string& name : split_fields(line)) table.header.push_back(lower(std::move(name)));
    } else {
      table.rows.push_back({line_no, split_fields(line)});
    }
  }
  if (in.bad()) throw InputError(fmt::format("error reading CSV file '{}' after line {}.", path, line_no));
  if (table.header_line == 0) {
    throw InputError(fmt::format("CSV file '{}' has no header row ({} lines, all blank or comments).",
                                 path, line_no));
  }
  return table;
}

// ---------------------------------------------------------------------------------------------
// Eq 2.1 and its derivatives
// ---------------------------------------------------------------------------------------------

bool valid_parameters(double v0, double alpha, double beta) {
  return std::isfinite(v0) && std::isfinite(alpha) && std::isfinite(beta) && v0 >= 0 &&
         alpha > 0 && beta > 0;
}

// The unclipped right-hand side of eq 2.1, Vi - Vi exp(-beta (Vi/alpha - 1)) - V0.
double eq21_expression(double vi, double v0, double alpha, double beta) {
  return vi - vi * std::exp(-beta * (vi / alpha - 1.0)) - v0;
}

// Clipped eq 2.1 and its gradient with respect to (alpha, beta, V0). Where the model is
// clipped to 0 the gradient is 0.
double model_with_gradient(double vi, double v0, double alpha, double beta,
                           std::array<double, 3>& grad) {
  grad = {0.0, 0.0, 0.0};
  if (!(vi > alpha)) return 0.0;  // eq 2.1 is negative for Vi <= alpha (V0 >= 0)
  const double e = std::exp(-beta * (vi / alpha - 1.0));
  const double vr = vi - vi * e - v0;
  if (!(vr > 0)) return 0.0;
  grad[0] = -beta * vi * vi * e / (alpha * alpha);  // d Vr / d alpha
  grad[1] = vi * e * (vi / alpha - 1.0);            // d Vr / d beta
  grad[2] = -1.0;                                   // d Vr / d V0
  return vr;
}

bool valid_point(const ImpactPoint& p) {
  const bool decided = p.outcome.empty() || p.outcome == "perforated" || p.outcome == "stopped";
  return decided && std::isfinite(p.vi_m_s) && std::isfinite(p.vr_m_s) && p.vi_m_s > 0 && p.vr_m_s >= 0;
}

std::vector<ImpactPoint> valid_points(const std::vector<ImpactPoint>& points) {
  std::vector<ImpactPoint> out;
  std::copy_if(points.begin(), points.end(), std::back_inserter(out), valid_point);
  return out;
}

// Labels a fit with the layer count and group common to `points` (0 / "mixed" otherwise).
void label_fit(CorrelationFit& fit, const std::vector<ImpactPoint>& points) {
  fit.layers = points.empty() ? 0 : points.front().layers;
  fit.group = points.empty() ? std::string() : points.front().group;
  for (const ImpactPoint& p : points) {
    if (p.layers != fit.layers) fit.layers = 0;
    if (p.group != fit.group) fit.group = "mixed";
  }
}

std::string describe_group(const std::vector<ImpactPoint>& points) {
  if (points.empty()) return "an empty set of points";
  const ImpactPoint& p = points.front();
  return p.group.empty() ? fmt::format("{} layer(s)", p.layers)
                         : fmt::format("{} layer(s), group '{}'", p.layers, p.group);
}

double rms_residual(const std::vector<ImpactPoint>& valid, double v0, double alpha, double beta) {
  if (valid.empty()) return kNaN;
  double sum = 0;
  for (const ImpactPoint& p : valid) {
    const double r = p.vr_m_s - correlation_vr(p.vi_m_s, v0, alpha, beta);
    sum += r * r;
  }
  return std::sqrt(sum / static_cast<double>(valid.size()));
}

// ---------------------------------------------------------------------------------------------
// Small dense linear algebra (p <= 3)
// ---------------------------------------------------------------------------------------------

using Vec = std::array<double, 3>;
using Mat = std::array<std::array<double, 3>, 3>;

// Solves A x = b for the leading p x p block by Gaussian elimination with partial pivoting,
// after symmetric diagonal scaling (so parameters of very different size are treated alike).
// Returns false if the scaled matrix is numerically singular.
bool solve(Mat a, Vec b, int p, Vec& x) {
  Vec scale{1.0, 1.0, 1.0};
  for (int i = 0; i < p; ++i) {
    if (!(a[i][i] > 0) || !std::isfinite(a[i][i])) return false;
    scale[i] = 1.0 / std::sqrt(a[i][i]);
  }
  for (int i = 0; i < p; ++i) {
    b[i] *= scale[i];
    for (int j = 0; j < p; ++j) a[i][j] *= scale[i] * scale[j];
  }
  for (int k = 0; k < p; ++k) {
    int piv = k;
    for (int i = k + 1; i < p; ++i) {
      if (std::abs(a[i][k]) > std::abs(a[piv][k])) piv = i;
    }
    if (std::abs(a[piv][k]) < 1e-13) return false;
    std::swap(a[k], a[piv]);
    std::swap(b[k], b[piv]);
    for (int i = k + 1; i < p; ++i) {
      const double f = a[i][k] / a[k][k];
      for (int j = k; j < p; ++j) a[i][j] -= f * a[k][j];
      b[i] -= f * b[k];
    }
  }
  for (int i = p - 1; i >= 0; --i) {
    double s = b[i];
    for (int j = i + 1; j < p; ++j) s -= a[i][j] * x[j];
    x[i] = s / a[i][i];
  }
  for (int i = 0; i < p; ++i) x[i] *= scale[i];
  return true;
}

bool invert(const Mat& a, int p, Mat& inv) {
  for (int j = 0; j < p; ++j) {
    Vec e{0.0, 0.0, 0.0}, col{0.0, 0.0, 0.0};
    e[j] = 1.0;
    if (!solve(a, e, p, col)) return false;
    for (int i = 0; i < p; ++i) inv[i][j] = col[i];
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Least squares: Levenberg-Marquardt on theta = (alpha, beta[, V0])
// ---------------------------------------------------------------------------------------------

struct LsqProblem {
  const std::vector<ImpactPoint>* points = nullptr;
  bool fit_v0 = false;
  double v0_fixed = 0;

  int p() const { return fit_v0 ? 3 : 2; }
  double v0(const Vec& th) const { return fit_v0 ? th[2] : v0_fixed; }
  bool valid(const Vec& th) const { return valid_parameters(v0(th), th[0], th[1]); }

  double rss(const Vec& th) const {
    double sum = 0;
    for (const ImpactPoint& pt : *points) {
      const double r = pt.vr_m_s - correlation_vr(pt.vi_m_s, v0(th), th[0], th[1]);
      sum += r * r;
    }
    return sum;
  }

  // J^T J and J^T r for the model Jacobian J and residuals r = Vr - model.
  void normal_equations(const Vec& th, Mat& jtj, Vec& jtr) const {
    jtj = {};
    jtr = {};
    const int np = p();
    for (const ImpactPoint& pt : *points) {
      Vec g{};
      const double m = model_with_gradient(pt.vi_m_s, v0(th), th[0], th[1], g);
      const double r = pt.vr_m_s - m;
      for (int i = 0; i < np; ++i) {
        jtr[i] += g[i] * r;
        for (int j = 0; j < np; ++j) jtj[i][j] += g[i] * g[j];
      }
    }
  }
};

struct LsqResult {
  Vec theta{};
  double rss = 0;
};

// Marquardt's damped Gauss-Newton: (J^T J + lambda diag(J^T J)) delta = J^T r. A step is
// accepted only if it lowers the RSS and keeps alpha, beta > 0; V0 is projected onto V0 >= 0.
// Stops when the step no longer changes the parameters, the RSS is zero, or no damping gives
// an improvement.
LsqResult levenberg_marquardt(const LsqProblem& prob, Vec theta) {
  const int np = prob.p();
  double cost = prob.rss(theta);
  double lambda = 1e-3;
  for (int iter = 0; iter < 500 && cost > 0; ++iter) {
    Mat jtj;
    Vec jtr;
    prob.normal_equations(theta, jtj, jtr);
    double max_diag = 0;
    for (int i = 0; i < np; ++i) max_diag = std::max(max_diag, jtj[i][i]);
    if (!(max_diag > 0)) break;  // no point is predicted to penetrate: flat cost surface

    bool improved = false;
    Vec trial{};
    while (lambda < 1e20) {
      Mat damped = jtj;
      for (int i = 0; i < np; ++i) damped[i][i] += lambda * std::max(jtj[i][i], 1e-12 * max_diag);
      Vec delta{};
      if (solve(damped, jtr, np, delta)) {
        trial = theta;
        for (int i = 0; i < np; ++i) trial[i] += delta[i];
        if (prob.fit_v0) trial[2] = std::max(trial[2], 0.0);
        if (prob.valid(trial)) {
          const double trial_cost = prob.rss(trial);
          if (trial_cost < cost) {
            cost = trial_cost;
            improved = true;
            lambda = std::max(lambda / 10.0, 1e-15);
            break;
          }
        }
      }
      lambda *= 10.0;
    }
    if (!improved) break;
    bool converged = true;
    for (int i = 0; i < np; ++i) {
      if (std::abs(trial[i] - theta[i]) > 1e-13 * (std::abs(theta[i]) + 1e-9)) converged = false;
    }
    theta = trial;
    if (converged) break;
  }
  return {theta, cost};
}

// Multi-start: evaluate the RSS on a coarse grid of (alpha, beta[, V0]) and run LM from the
// best few grid nodes; return the best result. The grid spans alpha up to the largest impact
// speed (beyond it no point could penetrate), beta over four decades and V0 up to half the
// largest impact speed.
LsqResult multistart_fit(const LsqProblem& prob) {
  double vmax = 0;
  for (const ImpactPoint& p : *prob.points) vmax = std::max(vmax, p.vi_m_s);
  constexpr int kAlpha = 40, kBeta = 33, kStarts = 8;
  const int n_v0 = prob.fit_v0 ? 11 : 1;

  std::vector<std::pair<double, Vec>> nodes;
  nodes.reserve(static_cast<std::size_t>(kAlpha * kBeta * n_v0));
  for (int i = 1; i <= kAlpha; ++i) {
    const double alpha = vmax * i / kAlpha;
    for (int j = 0; j < kBeta; ++j) {
      const double beta = 0.05 * std::pow(10.0, 4.0 * j / (kBeta - 1));  // 0.05 ... 500
      for (int k = 0; k < n_v0; ++k) {
        const Vec th{alpha, beta, prob.fit_v0 ? 0.5 * vmax * k / (n_v0 - 1) : 0.0};
        nodes.emplace_back(prob.rss(th), th);
      }
    }
  }
  const auto by_cost = [](const auto& a, const auto& b) { return a.first < b.first; };
  const std::size_t starts = std::min<std::size_t>(kStarts, nodes.size());
  std::partial_sort(nodes.begin(), nodes.begin() + static_cast<std::ptrdiff_t>(starts), nodes.end(),
                    by_cost);

  LsqResult best{nodes.front().second, nodes.front().first};
  for (std::size_t s = 0; s < starts; ++s) {
    const LsqResult r = levenberg_marquardt(prob, nodes[s].second);
    if (r.rss < best.rss) best = r;
  }
  return best;
}

CorrelationFit least_squares_impl(const std::vector<ImpactPoint>& points, bool fit_v0,
                                  double v0_fixed) {
  if (!fit_v0 && !(v0_fixed >= 0 && std::isfinite(v0_fixed))) {
    throw InputError(fmt::format("least-squares fit for {}: V0 must be finite and >= 0, got {}.",
                                 describe_group(points), v0_fixed));
  }
  const std::vector<ImpactPoint> valid = valid_points(points);
  if (valid.empty()) {
    throw InputError(fmt::format("least-squares fit for {}: no valid impact point to fit.",
                                 describe_group(points)));
  }
  const LsqProblem prob{&valid, fit_v0, v0_fixed};
  const LsqResult res = multistart_fit(prob);
  const Vec& th = res.theta;
  const int np = prob.p();
  const int n = static_cast<int>(valid.size());

  CorrelationFit fit;
  label_fit(fit, points);
  fit.method = std::string(kMethodLeastSquares);
  fit.v0_m_s = prob.v0(th);
  fit.alpha_m_s = th[0];
  fit.beta = th[1];
  fit.v50_m_s = correlation_v50(fit.v0_m_s, fit.alpha_m_s, fit.beta);  // eq 2.6
  fit.rms_m_s = std::sqrt(res.rss / n);
  fit.points_used = n;
  fit.points_skipped = static_cast<int>(points.size()) - n;
  fit.alpha_se = fit.beta_se = fit.v50_se = kNaN;

  // Covariance s^2 (J^T J)^-1 with s^2 = RSS / (n - p); undefined for n <= p.
  Mat jtj{}, cov{};
  Vec jtr{};
  prob.normal_equations(th, jtj, jtr);
  if (n > np && invert(jtj, np, cov)) {
    const double s2 = res.rss / (n - np);
    for (int i = 0; i < np; ++i)
      for (int j = 0; j < np; ++j) cov[i][j] *= s2;
    fit.alpha_se = std::sqrt(cov[0][0]);
    fit.beta_se = std::sqrt(cov[1][1]);

    // V50 = V50(theta) through eq 2.6: central-difference gradient (one-sided for V0 at its
    // bound 0), then se^2 = g^T C g.
    Vec grad{};
    for (int i = 0; i < np; ++i) {
      const double h = 1e-6 * std::max(std::abs(th[i]), i == 1 ? 1e-3 : 1e-2);
      Vec up = th, down = th;
      up[i] += h;
      down[i] -= h;
      const bool one_sided = prob.fit_v0 && i == 2 && down[i] < 0;
      if (one_sided) down[i] = th[i];
      const double v_up = correlation_v50(prob.v0(up), up[0], up[1]);
      const double v_down = correlation_v50(prob.v0(down), down[0], down[1]);
      grad[i] = (v_up - v_down) / (one_sided ? h : 2 * h);
    }
    double var = 0;
    for (int i = 0; i < np; ++i)
      for (int j = 0; j < np; ++j) var += grad[i] * cov[i][j] * grad[j];
    fit.v50_se = std::sqrt(std::max(var, 0.0));
  }
  return fit;
}

// Beta from eq 2.4 (= A.2), given V0, V50 and alpha.
double beta_eq24(double v0, double v50, double alpha) {
  return -std::log(1.0 - v0 / v50) / (v50 / alpha - 1.0);
}

std::string check_method(const std::string& method) {
  if (method == kMethodReference || method == kMethodLeastSquares) return method;
  throw InputError(fmt::format("unknown residual-velocity fit method '{}' (expected '{}' or '{}').",
                               method, kMethodReference, kMethodLeastSquares));
}

std::map<std::pair<int, std::string>, std::vector<ImpactPoint>> group_points(
    const std::vector<ImpactPoint>& points) {
  std::map<std::pair<int, std::string>, std::vector<ImpactPoint>> groups;
  for (const ImpactPoint& p : points) groups[{p.layers, p.group}].push_back(p);
  return groups;
}

nlohmann::json number_or_null(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

// ---------------------------------------------------------------------------------------------
// Constrained fits with profile-likelihood intervals of V50
// ---------------------------------------------------------------------------------------------

// What the shots of one layer count say by their outcomes alone.
struct Outcomes {
  double highest_stop = kNaN, lowest_perforation = kNaN;
  double min_vi = kNaN, max_vi = kNaN;
  bool bracketed() const { return std::isfinite(highest_stop) && std::isfinite(lowest_perforation); }
  // V50 held "between the highest stop and the lowest perforation", in either order (a zone of
  // mixed results, a stop above a perforation, gives the zone).
  double bracket_low() const { return std::min(highest_stop, lowest_perforation); }
  double bracket_high() const { return std::max(highest_stop, lowest_perforation); }
};

Outcomes outcomes_of(const std::vector<ImpactPoint>& valid, int layers) {
  Outcomes o;
  for (const ImpactPoint& p : valid) {
    if (p.layers != layers) continue;
    o.min_vi = std::isfinite(o.min_vi) ? std::min(o.min_vi, p.vi_m_s) : p.vi_m_s;
    o.max_vi = std::isfinite(o.max_vi) ? std::max(o.max_vi, p.vi_m_s) : p.vi_m_s;
    if (p.vr_m_s > 0)
      o.lowest_perforation = std::isfinite(o.lowest_perforation) ? std::min(o.lowest_perforation, p.vi_m_s) : p.vi_m_s;
    else
      o.highest_stop = std::isfinite(o.highest_stop) ? std::max(o.highest_stop, p.vi_m_s) : p.vi_m_s;
  }
  return o;
}

enum class V0Mode { free, fixed, zero };

// The parameterisation of a constrained fit. The profiled quantity is v = V50 at layer count
// `profiled`; the free parameters x are, in order: [n (joint)], then for eq 2.1 [u = V0/V50
// (V0 free)] and ln beta, for Lambert-Jonas a and p. Eq 2.1 in these terms: V0 = u V50 and, from
// eq 2.6, alpha = V50 / (1 - ln(1 - u) / beta), so every (v, x) in the box meets V0 >= 0,
// beta > 0 and eq 2.6 exactly.
struct ConstrainedModel {
  const std::vector<ImpactPoint>* pts = nullptr;
  bool lj = false, joint = false;
  V0Mode v0_mode = V0Mode::free;
  double v0_fixed = 0;
  std::map<int, Outcomes> outcomes;  // per layer count
  std::vector<double> lo, hi;        // box of x
  std::vector<int> grid;             // multistart grid nodes per coordinate

  ConstrainedModel(const std::vector<ImpactPoint>& valid, bool lambert_jonas, bool joint_fit, V0Mode mode, double v0)
      : pts(&valid), lj(lambert_jonas), joint(joint_fit), v0_mode(mode), v0_fixed(v0) {
    for (const ImpactPoint& p : valid) outcomes.emplace(p.layers, Outcomes{});
    for (auto& [layers, o] : outcomes) o = outcomes_of(valid, layers);
    if (joint) add(0.0, 2.0, 9);                  // n
    if (lj) {
      add(1e-3, 1.0, 10);                         // a
      add(1.0, 20.0, 12);                         // p
    } else {
      if (v0_mode == V0Mode::free) add(0.0, 0.999, 10);     // u = V0 / V50
      add(std::log(1e-6), std::log(1e4), 16);               // ln beta
    }
  }
  void add(double l, double h, int g) {
    lo.push_back(l);
    hi.push_back(h);
    grid.push_back(g);
  }
  int parameters() const { return 1 + static_cast<int>(lo.size()); }

  double scale(int layers, int profiled, const std::vector<double>& x) const {
    return joint && layers != profiled ? std::pow(static_cast<double>(layers) / profiled, x[0]) : 1.0;
  }

  // Predicted Vr of a shot at vi for a target whose V50 is v50 (x as above).
  double predict(double vi, double v50, const std::vector<double>& x) const {
    if (!(vi > v50)) return 0.0;
    const std::size_t k = joint ? 1 : 0;
    if (lj) {
      const double a = x[k], p = x[k + 1];
      return a * vi * std::pow(std::max(0.0, 1.0 - std::pow(v50 / vi, p)), 1.0 / p);
    }
    const double u = v0_mode == V0Mode::free ? x[k] : (v0_mode == V0Mode::fixed ? v0_fixed / v50 : 0.0);
    if (!(u < 1.0)) return kNaN;
    const double beta = std::exp(x[v0_mode == V0Mode::free ? k + 1 : k]);
    const double alpha = v50 / (1.0 - std::log1p(-u) / beta);
    return std::max(0.0, vi - vi * std::exp(-beta * (vi / alpha - 1.0)) - u * v50);
  }

  // Sum of squares with V50 = v at layer count `profiled`; +inf where a layer count's V50 leaves
  // its bracket.
  double rss(int profiled, double v, const std::vector<double>& x) const {
    for (const auto& [layers, o] : outcomes) {
      if (!o.bracketed()) continue;
      const double v50 = v * scale(layers, profiled, x);
      if (v50 < o.bracket_low() || v50 > o.bracket_high()) return std::numeric_limits<double>::infinity();
    }
    double sum = 0;
    int last_layers = -1;
    double v50 = v;
    for (const ImpactPoint& p : *pts) {
      if (p.layers != last_layers) {
        last_layers = p.layers;
        v50 = v * scale(p.layers, profiled, x);
      }
      const double r = p.vr_m_s - predict(p.vi_m_s, v50, x);
      sum += r * r;
    }
    return std::isnan(sum) ? std::numeric_limits<double>::infinity() : sum;
  }

  // The allowed range of V50 at layer count `layers`: its bracket, or 0.01 x its lowest to 1.25 x
  // its highest impact speed; above V0 where V0 is held.
  std::pair<double, double> range(int layers) const {
    const Outcomes& o = outcomes.at(layers);
    double l = o.bracketed() ? o.bracket_low() : 0.01 * o.min_vi;
    const double h = o.bracketed() ? o.bracket_high() : 1.25 * o.max_vi;
    if (v0_mode == V0Mode::fixed) l = std::max(l, v0_fixed * (1.0 + 1e-9));
    return {l, h};
  }
};

struct ProfilePoint {
  double v = 0, rss = std::numeric_limits<double>::infinity();
  std::vector<double> x;
};

// RSS_p(v) = min over x of the sum of squares: the best few nodes of a grid over the box (and a
// warm start) polished by Nelder-Mead.
ProfilePoint profile_at(const ConstrainedModel& m, int profiled, double v, const std::vector<double>* warm) {
  const std::size_t dim = m.lo.size();
  const auto f = [&](const std::vector<double>& x) { return m.rss(profiled, v, x); };
  std::vector<std::pair<double, std::vector<double>>> nodes;
  std::vector<int> idx(dim, 0);
  while (true) {
    std::vector<double> x(dim);
    for (std::size_t d = 0; d < dim; ++d)
      x[d] = m.lo[d] + (m.hi[d] - m.lo[d]) * idx[d] / std::max(1, m.grid[d] - 1);
    nodes.emplace_back(f(x), std::move(x));
    std::size_t d = 0;
    while (d < dim && ++idx[d] == m.grid[d]) idx[d++] = 0;
    if (d == dim) break;
  }
  constexpr std::size_t kStarts = 3;
  const std::size_t starts = std::min(kStarts, nodes.size());
  std::partial_sort(nodes.begin(), nodes.begin() + static_cast<std::ptrdiff_t>(starts), nodes.end(),
                    [](const auto& a, const auto& b) { return a.first < b.first; });
  nodes.resize(starts);
  if (warm != nullptr && warm->size() == dim) nodes.emplace_back(f(*warm), *warm);
  ProfilePoint best;
  best.v = v;
  for (auto& [value, x] : nodes) {
    if (!std::isfinite(value)) continue;
    std::vector<double> y = x;
    const double r = minimise_in_box(f, y, m.lo, m.hi);
    if (r < best.rss) {
      best.rss = r;
      best.x = y;
    }
  }
  if (best.x.empty()) best.x = nodes.front().second;
  return best;
}

// The profile of V50 at one layer count on a grid over its allowed range.
struct Profile {
  int layers = 0;
  double lo = 0, hi = 0;
  std::vector<ProfilePoint> grid;
  ProfilePoint best;  // refined minimum
};

Profile profile_over_range(const ConstrainedModel& m, int layers) {
  Profile pr;
  pr.layers = layers;
  std::tie(pr.lo, pr.hi) = m.range(layers);
  const bool log_grid = !m.outcomes.at(layers).bracketed();
  constexpr int kNodes = 36;
  const std::vector<double>* warm = nullptr;
  for (int i = 0; i < kNodes; ++i) {
    const double t = static_cast<double>(i) / (kNodes - 1);
    const double v = log_grid ? pr.lo * std::pow(pr.hi / pr.lo, t) : pr.lo + (pr.hi - pr.lo) * t;
    pr.grid.push_back(profile_at(m, layers, v, warm));
    warm = &pr.grid.back().x;
  }
  std::size_t imin = 0;
  for (std::size_t i = 1; i < pr.grid.size(); ++i)
    if (pr.grid[i].rss < pr.grid[imin].rss) imin = i;
  pr.best = pr.grid[imin];
  if (std::isfinite(pr.best.rss)) {
    const double a = pr.grid[imin == 0 ? 0 : imin - 1].v, b = pr.grid[std::min(imin + 1, pr.grid.size() - 1)].v;
    ProfilePoint at;
    const std::vector<double> start = pr.best.x;
    double g_min = 0;
    const double v = golden_section_min(
        [&](double vv) { return profile_at(m, layers, vv, &start).rss; }, a, b, 1e-10, g_min);
    at = profile_at(m, layers, v, &start);
    if (at.rss < pr.best.rss) pr.best = at;
  }
  return pr;
}

// Where the profile crosses `cut` between a point above it (out) and one below (in): bisection.
double crossing(const ConstrainedModel& m, int layers, ProfilePoint out, ProfilePoint in, double cut) {
  for (int i = 0; i < 40 && std::abs(out.v - in.v) > 1e-6 * std::abs(in.v); ++i) {
    ProfilePoint mid = profile_at(m, layers, 0.5 * (out.v + in.v), &in.x);
    (mid.rss > cut ? out : in) = mid;
  }
  return 0.5 * (out.v + in.v);
}

// The outermost crossings of `cut` (the smallest interval holding every V50 with RSS_p <= cut);
// NaN on a side where the profile stays below the cut to the end of the range.
std::pair<double, double> profile_interval(const ConstrainedModel& m, const Profile& pr, const ProfilePoint& best,
                                           double cut) {
  std::vector<ProfilePoint> pts = pr.grid;
  pts.push_back(pr.best);
  pts.push_back(best);
  std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.v < b.v; });
  std::size_t first = pts.size(), last = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (pts[i].rss <= cut) {
      first = std::min(first, i);
      last = i;
    }
  }
  if (first == pts.size()) return {kNaN, kNaN};
  const double low = first == 0 ? kNaN : crossing(m, pr.layers, pts[first - 1], pts[first], cut);
  const double high = last + 1 == pts.size() ? kNaN : crossing(m, pr.layers, pts[last + 1], pts[last], cut);
  return {low, high};
}

std::string fmt_speed(double v) { return fmt::format("{:.1f} m/s", v); }

// Fills fit.interval from the profile of its layer count and writes its note.
void set_interval(CorrelationFit& fit, const ConstrainedModel& m, const Profile& pr, const ProfilePoint& best, int n) {
  const double rss_min = best.rss;
  V50Interval& iv = fit.interval;
  const Outcomes& o = m.outcomes.at(pr.layers);
  iv.computed = true;
  iv.highest_stop = o.highest_stop;
  iv.lowest_perforation = o.lowest_perforation;
  iv.bracketed = o.bracketed();
  iv.dof = n - m.parameters();
  double low_end = kNaN, high_end = kNaN;  // what bounds the fit's V50, profile or bracket
  if (iv.dof >= 1) {
    const double cut = rss_min * (1.0 + f1_quantile_95(iv.dof) / iv.dof);
    std::tie(iv.model_low, iv.model_high) = profile_interval(m, pr, best, cut);
    low_end = std::isfinite(iv.model_low) ? iv.model_low : (iv.bracketed ? pr.lo : kNaN);
    high_end = std::isfinite(iv.model_high) ? iv.model_high : (iv.bracketed ? pr.hi : kNaN);
  } else if (iv.bracketed) {
    low_end = pr.lo;
    high_end = pr.hi;
  }
  const bool has_stop = std::isfinite(o.highest_stop), has_perforation = std::isfinite(o.lowest_perforation);
  iv.low = has_stop ? low_end : kNaN;
  iv.high = has_perforation ? high_end : kNaN;
  iv.determined = std::isfinite(low_end) && std::isfinite(high_end);
  const bool l = std::isfinite(iv.low), h = std::isfinite(iv.high);
  iv.bounds = l && h ? "two-sided" : (h ? "upper only" : (l ? "lower only" : "none"));

  const std::string shots =
      iv.bracketed ? fmt::format("stops up to {} and perforations from {}", fmt_speed(o.highest_stop),
                                 fmt_speed(o.lowest_perforation))
                   : (has_perforation ? fmt::format("no stop, perforations from {}", fmt_speed(o.lowest_perforation))
                                      : fmt::format("no perforation, stops up to {}", fmt_speed(o.highest_stop)));
  if (iv.dof < 1) {
    iv.note = fmt::format("{}; {} point{} for {} parameters leave no residual to judge the fit by, so the interval "
                          "is {}", shots, n, n == 1 ? "" : "s", m.parameters(),
                          iv.bracketed ? "the bracket" : "open on both sides");
  } else if (iv.bounds == "two-sided") {
    iv.note = fmt::format("{}: V50 is held between them and bounded on both sides", shots);
  } else if (iv.bounds == "upper only") {
    iv.note = fmt::format("{}: the data bound V50 from above only (95 % upper bound {})", shots, fmt_speed(iv.high));
    if (iv.determined)
      iv.note += fmt::format("; the fitted curve extrapolates to V50 = {} [{:.1f}, {:.1f}] below the lowest shot",
                             fmt_speed(fit.v50_m_s), iv.model_low, iv.model_high);
  } else if (iv.bounds == "lower only") {
    iv.note = fmt::format("{}: the data bound V50 from below only (95 % lower bound {})", shots, fmt_speed(iv.low));
  } else {
    iv.note = fmt::format("{}: the data do not bound V50 (the sum of squares stays within the 95 % cut over the "
                          "whole range searched)", shots);
  }
}

// The fitted parameters of layer count `layers` at the optimum (v, x) profiled at `profiled`.
void set_parameters(CorrelationFit& fit, const ConstrainedModel& m, int profiled, double v, const std::vector<double>& x,
                    int layers) {
  const double v50 = v * m.scale(layers, profiled, x);
  const std::size_t k = m.joint ? 1 : 0;
  fit.model = std::string(m.lj ? kModelLambertJonas : kModelEq21);
  fit.v50_m_s = v50;
  if (m.joint) {
    fit.joint = true;
    fit.joint_exponent = x[0];
  }
  if (m.lj) {
    fit.lj_a = x[k];
    fit.lj_p = x[k + 1];
    fit.v0_m_s = fit.alpha_m_s = fit.beta = kNaN;
  } else {
    const double u = m.v0_mode == V0Mode::free ? x[k] : (m.v0_mode == V0Mode::fixed ? m.v0_fixed / v50 : 0.0);
    fit.beta = std::exp(x[m.v0_mode == V0Mode::free ? k + 1 : k]);
    fit.v0_m_s = m.v0_mode == V0Mode::fixed ? m.v0_fixed : u * v50;
    fit.alpha_m_s = v50 / (1.0 - std::log1p(-u) / fit.beta);
  }
  double sum = 0;
  int count = 0;
  for (const ImpactPoint& p : *m.pts) {
    if (p.layers != layers) continue;
    const double r = p.vr_m_s - m.predict(p.vi_m_s, v50, x);
    sum += r * r;
    ++count;
  }
  fit.rms_m_s = count > 0 ? std::sqrt(sum / count) : kNaN;
  fit.points_used = count;
}

// A group without a perforation: nothing to fit, V50 above the highest stop.
CorrelationFit unfitted_stops(const std::vector<ImpactPoint>& group, const ConstrainedModel& m, int layers) {
  CorrelationFit fit;
  label_fit(fit, group);
  fit.method = std::string(kMethodLeastSquares);
  fit.model = std::string(m.lj ? kModelLambertJonas : kModelEq21);
  fit.v0_m_s = fit.alpha_m_s = fit.beta = fit.v50_m_s = fit.rms_m_s = kNaN;
  fit.alpha_se = fit.beta_se = fit.v50_se = kNaN;
  V50Interval& iv = fit.interval;
  const Outcomes& o = m.outcomes.at(layers);
  iv.computed = true;
  iv.highest_stop = o.highest_stop;
  iv.low = o.highest_stop;
  iv.bounds = "lower only";
  iv.note = fmt::format("no perforation, stops up to {}: V50 > {} and nothing to fit", fmt_speed(o.highest_stop),
                        fmt_speed(o.highest_stop));
  return fit;
}

ConstrainedModel make_model(const std::vector<ImpactPoint>& valid, const ConstrainedFitOptions& o, bool joint) {
  const bool lj = o.model == kModelLambertJonas;
  if (!lj && o.model != kModelEq21)
    throw InputError(fmt::format("unknown residual-velocity model '{}' (expected '{}' or '{}').", o.model, kModelEq21,
                                 kModelLambertJonas));
  if (o.v0 && !(std::isfinite(*o.v0) && *o.v0 >= 0))
    throw InputError(fmt::format("V0 must be finite and >= 0, got {}.", *o.v0));
  if (o.v0 && lj) throw InputError("V0 belongs to eq 2.1; the Lambert-Jonas model has none.");
  if (o.v0 && joint) throw InputError("a joint fit across layer counts fits V0 (as V0_1 L^n); it cannot hold one V0.");
  const V0Mode mode = o.v0 ? V0Mode::fixed : (joint || valid.size() >= 4 ? V0Mode::free : V0Mode::zero);
  return ConstrainedModel(valid, lj, joint, mode, o.v0.value_or(0.0));
}

// The points sorted by layer count (ConstrainedModel::rss caches the scale per run of layers).
std::vector<ImpactPoint> sorted_by_layers(std::vector<ImpactPoint> pts) {
  std::stable_sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.layers < b.layers; });
  return pts;
}

}  // namespace

// -------------------------------------------------------------------------------------------
// Public API
// -------------------------------------------------------------------------------------------

std::vector<ImpactPoint> read_impact_csv(const std::string& path, const std::string& vr_column) {
  const CsvTable t = read_csv_table(path);
  const std::size_t c_layers = t.require_column("layers");
  const std::size_t c_vi = t.require_column("vi_m_s");
  const std::string vr_name = lower(vr_column);
  if (!t.find_column({vr_name})) {
    std::string others;
    for (const std::string& h : t.header)
      if (h.rfind("vr_", 0) == 0) others += (others.empty() ? "" : ", ") + h;
    throw InputError(fmt::format("CSV file '{}' has no column '{}' in its header on line {}{}.", path, vr_name,
                                 t.header_line,
                                 others.empty() ? "" : fmt::format(" (it has {}: choose one with --vr-column)", others)));
  }
  const std::size_t c_vr = t.require_column(vr_name);
  const std::optional<std::size_t> c_group = t.find_column({"group", "type"});
  const std::optional<std::size_t> c_outcome = t.find_column({"outcome"});
  std::vector<ImpactPoint> points;
  points.reserve(t.rows.size());
  for (const CsvRow& row : t.rows) {
    ImpactPoint p;
    p.layers = t.integer(row, c_layers);
    p.vi_m_s = t.number(row, c_vi);
    p.vr_m_s = t.number(row, c_vr);
    if (c_group && *c_group < row.fields.size()) p.group = row.fields[*c_group];
    if (c_outcome && *c_outcome < row.fields.size()) p.outcome = row.fields[*c_outcome];
    points.push_back(std::move(p));
  }
  return points;
}

std::vector<OutcomeShot> read_outcome_csv(const std::string& path, const std::string& vr_column) {
  const CsvTable t = read_csv_table(path);
  const std::size_t c_vi = t.require_column("vi_m_s");
  const std::optional<std::size_t> c_outcome = t.find_column({"outcome"});
  const std::optional<std::size_t> c_vr = t.find_column({lower(vr_column)});
  if (!c_outcome && !c_vr) {
    std::string others;
    for (const std::string& h : t.header)
      if (h.rfind("vr_", 0) == 0) others += (others.empty() ? "" : ", ") + h;
    throw InputError(fmt::format("CSV file '{}' has neither an 'outcome' column nor a '{}' column in its header on "
                                 "line {}, so the shots' outcomes are unknown{}.", path, lower(vr_column), t.header_line,
                                 others.empty() ? "" : fmt::format(" (it has {}: choose one with --vr-column)", others)));
  }
  const std::optional<std::size_t> c_layers = t.find_column({"layers"});
  const std::optional<std::size_t> c_group = t.find_column({"group", "type"});
  std::vector<OutcomeShot> shots;
  for (const CsvRow& row : t.rows) {
    OutcomeShot s;
    s.vi_m_s = t.number(row, c_vi);
    if (c_layers) s.layers = t.integer(row, *c_layers);
    if (c_group && *c_group < row.fields.size()) s.group = row.fields[*c_group];
    if (c_outcome) {
      const std::string o = lower(t.field(row, *c_outcome));
      if (o == "perforated" || o == "complete" || o == "1") {
        s.perforated = true;
      } else if (o == "stopped" || o == "partial" || o == "0") {
        s.perforated = false;
      } else {
        s.decided = false;
      }
    } else {
      s.perforated = t.number(row, *c_vr) > 0;
    }
    shots.push_back(std::move(s));
  }
  return shots;
}

std::map<int, std::pair<double, double>> read_v0_v50_csv(const std::string& path) {
  const CsvTable t = read_csv_table(path);
  const std::size_t c_layers = t.require_column("layers");
  const std::size_t c_v0 = t.require_column("v0_m_s");
  const std::size_t c_v50 = t.require_column("v50_m_s");
  std::map<int, std::pair<double, double>> out;
  for (const CsvRow& row : t.rows) {
    const int layers = t.integer(row, c_layers);
    const double v0 = t.number(row, c_v0);
    const double v50 = t.number(row, c_v50);
    if (!out.emplace(layers, std::make_pair(v0, v50)).second) {
      throw InputError(fmt::format("CSV file '{}' line {} repeats layer count {}.", path,
                                   row.line, layers));
    }
  }
  return out;
}

double correlation_vr(double vi, double v0, double alpha, double beta) {
  if (!valid_parameters(v0, alpha, beta) || !std::isfinite(vi)) return kNaN;
  // Eq 2.1 is negative for Vi <= alpha and strictly increasing above alpha, so clipping at 0
  // above alpha is the same as returning 0 for Vi <= V50.
  if (vi <= alpha) return 0.0;
  return std::max(0.0, eq21_expression(vi, v0, alpha, beta));
}

double correlation_v50(double v0, double alpha, double beta) {
  if (!valid_parameters(v0, alpha, beta)) return kNaN;
  // Eq 2.6 is eq 2.1 with Vr = 0. Bracket the root of g(V) = Vi - Vi e^(-beta (V/alpha - 1))
  // - V0: g <= 0 on [0, max(alpha, V0)] and g(V) -> V - V0 > 0 for large V.
  const auto g = [&](double v) { return eq21_expression(v, v0, alpha, beta); };
  double lo = std::max(alpha, v0);
  if (!(g(lo) < 0)) return lo;  // V0 = 0: V50 = alpha
  double hi = 2.0 * lo + v0;
  for (int i = 0; i < 200 && !(g(hi) > 0); ++i) {
    lo = hi;
    hi *= 2.0;
  }
  // Bisection to full precision (g is monotonic on the bracket).
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (g(mid) > 0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

CorrelationFit fit_reference_procedure(const std::vector<ImpactPoint>& points, double v0,
                                       double v50) {
  if (!(std::isfinite(v0) && std::isfinite(v50) && v0 > 0 && v50 > v0)) {
    throw InputError(fmt::format(
        "reference procedure for {} needs 0 < V0 < V50, got V0 = {} and V50 = {}.",
        describe_group(points), v0, v50));
  }
  const double log_v50 = std::log(1.0 - v0 / v50);  // denominator of eq 2.3 (< 0)
  std::vector<double> alphas;
  for (const ImpactPoint& p : points) {
    if (!valid_point(p) || !(p.vr_m_s > 0)) continue;
    const double arg = 1.0 - p.vr_m_s / p.vi_m_s - v0 / p.vi_m_s;
    if (!(arg > 0)) continue;                               // log undefined: skipped
    const double lambda = std::log(arg) / log_v50;          // eq 2.3 (A.3)
    if (lambda == 1.0) continue;                            // eq 2.2 undefined
    alphas.push_back((lambda * v50 - p.vi_m_s) / (lambda - 1.0));  // eq 2.2 (A.4)
  }
  if (alphas.empty()) {
    throw InputError(fmt::format(
        "reference procedure for {}: no point with Vr > 0 gives a valid alpha (eqs 2.2-2.3).",
        describe_group(points)));
  }
  const double m = static_cast<double>(alphas.size());
  const double alpha = std::accumulate(alphas.begin(), alphas.end(), 0.0) / m;
  if (!(alpha > 0 && alpha < v50)) {
    throw InputError(fmt::format(
        "reference procedure for {}: mean alpha = {} is not in (0, V50 = {}), so eq 2.4 has no "
        "positive beta.", describe_group(points), alpha, v50));
  }

  CorrelationFit fit;
  label_fit(fit, points);
  fit.method = std::string(kMethodReference);
  fit.v0_m_s = v0;
  fit.v50_m_s = v50;
  fit.alpha_m_s = alpha;
  fit.beta = beta_eq24(v0, v50, alpha);  // eq 2.4 (A.2)
  fit.points_used = static_cast<int>(alphas.size());
  fit.points_skipped = static_cast<int>(points.size()) - fit.points_used;
  fit.rms_m_s = rms_residual(valid_points(points), v0, alpha, fit.beta);

  // Standard error of the mean alpha, propagated to beta through eq 2.4.
  fit.alpha_se = fit.beta_se = kNaN;
  fit.v50_se = kNaN;  // V50 is prescribed, not estimated
  if (alphas.size() >= 2) {
    double ss = 0;
    for (double a : alphas) ss += (a - alpha) * (a - alpha);
    fit.alpha_se = std::sqrt(ss / (m - 1.0) / m);
    const double h = 1e-6 * alpha;
    const double dbeta = (beta_eq24(v0, v50, alpha + h) - beta_eq24(v0, v50, alpha - h)) / (2 * h);
    fit.beta_se = std::abs(dbeta) * fit.alpha_se;
  }
  return fit;
}

double lambert_jonas_vr(double vi, double v50, double a, double p) {
  if (!(std::isfinite(vi) && std::isfinite(v50) && a > 0 && p > 0 && v50 >= 0)) return kNaN;
  if (!(vi > v50)) return 0.0;
  return a * vi * std::pow(1.0 - std::pow(v50 / vi, p), 1.0 / p);
}

CorrelationFit fit_constrained(const std::vector<ImpactPoint>& points, const ConstrainedFitOptions& options) {
  std::vector<ImpactPoint> pts = valid_points(points);
  if (pts.empty())
    throw InputError(fmt::format("fit for {}: no valid impact point to fit.", describe_group(points)));
  const int layers = pts.front().layers;
  for (ImpactPoint& p : pts) p.layers = layers;  // one target: one V50
  const ConstrainedModel m = make_model(pts, options, false);
  const int n = static_cast<int>(pts.size());
  const int skipped = static_cast<int>(points.size()) - n;
  if (!std::isfinite(m.outcomes.at(layers).lowest_perforation)) {
    CorrelationFit fit = unfitted_stops(points, m, layers);
    fit.points_skipped = skipped;
    return fit;
  }
  if (const auto [lo, hi] = m.range(layers); !(lo <= hi))
    throw InputError(fmt::format("fit for {}: V0 = {} m/s leaves no room for V50 in [{}, {}] m/s.",
                                 describe_group(points), m.v0_fixed, lo, hi));
  const Profile pr = profile_over_range(m, layers);
  CorrelationFit fit;
  label_fit(fit, points);
  fit.method = std::string(kMethodLeastSquares);
  set_parameters(fit, m, layers, pr.best.v, pr.best.x, layers);
  fit.alpha_se = fit.beta_se = fit.v50_se = kNaN;
  ProfilePoint best = pr.best;
  if (!m.lj) {
    // The unconstrained Levenberg-Marquardt optimum, where it lies in the allowed range: the
    // same minimum to full precision, with its linearised standard errors.
    const CorrelationFit lm = least_squares_impl(pts, m.v0_mode == V0Mode::free, m.v0_fixed);
    const double lm_rss = lm.rms_m_s * lm.rms_m_s * n;
    const std::size_t kb = m.v0_mode == V0Mode::free ? 1 : 0;
    const bool inside = lm.v50_m_s >= pr.lo && lm.v50_m_s <= pr.hi && std::log(lm.beta) >= m.lo[kb] &&
                        std::log(lm.beta) <= m.hi[kb] && (kb == 0 || lm.v0_m_s / lm.v50_m_s <= m.hi[0]);
    if (inside && lm_rss <= best.rss) {
      for (double CorrelationFit::*f : {&CorrelationFit::v0_m_s, &CorrelationFit::alpha_m_s, &CorrelationFit::beta,
                                        &CorrelationFit::v50_m_s, &CorrelationFit::rms_m_s, &CorrelationFit::alpha_se,
                                        &CorrelationFit::beta_se, &CorrelationFit::v50_se})
        fit.*f = lm.*f;
      best.v = lm.v50_m_s;
      best.rss = lm_rss;
      best.x = {std::log(lm.beta)};
      if (kb == 1) best.x.insert(best.x.begin(), lm.v0_m_s / lm.v50_m_s);
    }
  }
  fit.points_used = n;
  fit.points_skipped = skipped;
  set_interval(fit, m, pr, best, n);
  return fit;
}

std::vector<CorrelationFit> fit_constrained_all(const std::vector<ImpactPoint>& points,
                                                const ConstrainedFitOptions& options) {
  std::vector<CorrelationFit> fits;
  if (!options.joint) {
    for (const auto& [key, group] : group_points(points)) fits.push_back(fit_constrained(group, options));
    return fits;
  }
  std::map<std::string, std::vector<ImpactPoint>> by_label;
  for (const ImpactPoint& p : points) by_label[p.group].push_back(p);
  for (const auto& [label, all] : by_label) {
    const std::vector<ImpactPoint> valid = sorted_by_layers(valid_points(all));
    if (valid.empty())
      throw InputError(fmt::format("joint fit of group '{}': no valid impact point to fit.", label));
    const ConstrainedModel m = make_model(valid, options, true);
    std::map<int, std::vector<ImpactPoint>> of_layers;
    for (const ImpactPoint& p : all) of_layers[p.layers].push_back(p);
    bool any_perforation = false;
    for (const auto& [layers, o] : m.outcomes) any_perforation |= std::isfinite(o.lowest_perforation);
    if (m.outcomes.size() == 1 || !any_perforation) {  // nothing to join
      ConstrainedFitOptions single = options;
      single.joint = false;
      for (const auto& [layers, group] : of_layers) fits.push_back(fit_constrained(group, single));
      continue;
    }
    std::map<int, Profile> profiles;
    const Profile* best = nullptr;
    for (const auto& [layers, o] : m.outcomes) {
      profiles.emplace(layers, profile_over_range(m, layers));
      if (best == nullptr || profiles.at(layers).best.rss < best->best.rss) best = &profiles.at(layers);
    }
    for (const auto& [layers, group] : of_layers) {
      CorrelationFit fit;
      label_fit(fit, group);
      fit.method = std::string(kMethodLeastSquares);
      fit.alpha_se = fit.beta_se = fit.v50_se = kNaN;
      if (!m.outcomes.count(layers)) {  // only invalid points at this layer count
        fit.v0_m_s = fit.alpha_m_s = fit.beta = fit.v50_m_s = fit.rms_m_s = kNaN;
        fit.points_skipped = static_cast<int>(group.size());
        fit.interval.computed = true;
        fit.interval.note = "no valid point";
        fits.push_back(fit);
        continue;
      }
      set_parameters(fit, m, best->layers, best->best.v, best->best.x, layers);
      fit.points_skipped = static_cast<int>(group.size()) - fit.points_used;
      // the joint optimum, expressed as a point of this layer count's profile
      ProfilePoint at = best->best;
      at.v = fit.v50_m_s;
      if (at.rss > profiles.at(layers).best.rss) at = profiles.at(layers).best;
      set_interval(fit, m, profiles.at(layers), at, static_cast<int>(valid.size()));
      fits.push_back(fit);
    }
  }
  std::stable_sort(fits.begin(), fits.end(), [](const auto& a, const auto& b) {
    return std::tie(a.layers, a.group) < std::tie(b.layers, b.group);
  });
  return fits;
}

CorrelationFit fit_least_squares(const std::vector<ImpactPoint>& points, double v0) {
  return least_squares_impl(points, false, v0);
}

CorrelationFit fit_least_squares_free_v0(const std::vector<ImpactPoint>& points) {
  return least_squares_impl(points, true, 0.0);
}

std::vector<CorrelationFit> fit_all(const std::vector<ImpactPoint>& points,
                                    const std::string& method, std::optional<double> v0,
                                    std::optional<double> v50) {
  check_method(method);
  if (method == kMethodReference && (!v0 || !v50)) {
    throw InputError("the reference procedure needs both V0 and V50 (give them, or a V0/V50 "
                     "table per layer count).");
  }
  if (method == kMethodLeastSquares) {
    ConstrainedFitOptions o;
    o.v0 = v0;
    return fit_constrained_all(points, o);
  }
  std::vector<CorrelationFit> fits;
  for (const auto& [key, group] : group_points(points)) fits.push_back(fit_reference_procedure(group, *v0, *v50));
  return fits;
}

std::vector<CorrelationFit> fit_all(const std::vector<ImpactPoint>& points,
                                    const std::string& method,
                                    const std::map<int, std::pair<double, double>>& v0_v50_by_layers) {
  check_method(method);
  std::vector<CorrelationFit> fits;
  for (const auto& [key, group] : group_points(points)) {
    const auto it = v0_v50_by_layers.find(key.first);
    if (it == v0_v50_by_layers.end()) {
      throw InputError(fmt::format("no V0/V50 given for {} layer(s).", key.first));
    }
    const auto [v0, v50] = it->second;
    ConstrainedFitOptions o;
    o.v0 = v0;
    fits.push_back(method == kMethodReference ? fit_reference_procedure(group, v0, v50) : fit_constrained(group, o));
  }
  return fits;
}

std::vector<CorrelationFit> fit_all(const std::vector<ImpactPoint>& points,
                                    const std::string& method,
                                    const std::string& v0_v50_csv_path) {
  check_method(method);
  return fit_all(points, method, read_v0_v50_csv(v0_v50_csv_path));
}

bool uncertainties_available(const CorrelationFit& fit) {
  return std::isfinite(fit.alpha_se) && std::isfinite(fit.beta_se);
}

nlohmann::json to_json(const CorrelationFit& fit) {
  nlohmann::json j{
      {"layers", fit.layers},
      {"group", fit.group},
      {"method", fit.method},
      {"v0_m_s", number_or_null(fit.v0_m_s)},
      {"alpha_m_s", number_or_null(fit.alpha_m_s)},
      {"beta", number_or_null(fit.beta)},
      {"v50_m_s", number_or_null(fit.v50_m_s)},
      {"rms_m_s", number_or_null(fit.rms_m_s)},
      {"alpha_se_m_s", number_or_null(fit.alpha_se)},
      {"beta_se", number_or_null(fit.beta_se)},
      {"v50_se_m_s", number_or_null(fit.v50_se)},
      {"points_used", fit.points_used},
      {"points_skipped", fit.points_skipped},
  };
  if (!fit.interval.computed) return j;
  const V50Interval& iv = fit.interval;
  const bool reported = iv.determined && iv.bounds != "none";
  j["v50_m_s"] = reported ? number_or_null(fit.v50_m_s) : nlohmann::json(nullptr);
  j["v50_fit_m_s"] = number_or_null(fit.v50_m_s);
  j["v50_ci95_m_s"] = {number_or_null(iv.low), number_or_null(iv.high)};
  j["v50_model_ci95_m_s"] = {number_or_null(iv.model_low), number_or_null(iv.model_high)};
  j["v50_bounds"] = iv.bounds;
  j["interval_method"] = "profile likelihood, F(1, dof) cut, 95 %";
  j["dof"] = iv.dof;
  j["highest_stop_m_s"] = number_or_null(iv.highest_stop);
  j["lowest_perforation_m_s"] = number_or_null(iv.lowest_perforation);
  j["model"] = fit.model;
  j["lj_a"] = number_or_null(fit.lj_a);
  j["lj_p"] = number_or_null(fit.lj_p);
  j["joint"] = fit.joint;
  j["joint_exponent"] = number_or_null(fit.joint_exponent);
  j["note"] = iv.note;
  return j;
}

}  // namespace weft::analysis
