// weft plot: line plots of history.csv (projectile velocity, energy partition) with cairo.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/input_error.hpp"
#include "io/draw.hpp"
#include "io/output_files.hpp"
#include "io/render.hpp"

namespace weft {

namespace {

using Columns = std::map<std::string, std::vector<double>>;

Columns read_history(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("cannot open the history '{}'", path));
  std::string line;
  std::vector<std::string> names;
  if (std::getline(in, line)) {
    std::stringstream ss(line);
    for (std::string n; std::getline(ss, n, ',');) names.push_back(n);
  }
  Columns c;
  for (const auto& n : names) c[n];
  long row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::size_t k = 0;
    for (std::string v; std::getline(ss, v, ',') && k < names.size(); ++k) {
      try {
        c[names[k]].push_back(std::stod(v));
      } catch (const std::exception&) {
        throw InputError(fmt::format("{}:{}: '{}' in column '{}' is not a number", path, row, v, names[k]));
      }
    }
    if (k != names.size()) throw InputError(fmt::format("{}:{}: expected {} columns", path, row, names.size()));
  }
  return c;
}

const std::vector<double>& column(const Columns& c, const std::string& name, const std::string& path) {
  const auto it = c.find(name);
  if (it == c.end()) throw InputError(fmt::format("{}: no column '{}'", path, name));
  return it->second;
}

std::vector<double> sum(std::initializer_list<const std::vector<double>*> parts) {
  std::vector<double> out((*parts.begin())->size(), 0.0);
  for (const auto* p : parts)
    for (std::size_t i = 0; i < out.size(); ++i) out[i] += (*p)[i];
  return out;
}

struct Series {
  std::string label;
  std::vector<double> y;
  draw::Rgb colour;
  bool dashed = false;
};

void line_plot(const std::string& path, const std::string& title, const std::string& ylabel, const std::vector<double>& x,
               const std::vector<Series>& series, int W, int H) {
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  const bool legend = series.size() > 1;
  const double L = 90, R = legend ? 230 : 30, T = 50, B = 60;
  const double pw = W - L - R, ph = H - T - B;
  double x0 = x.empty() ? 0 : x.front(), x1 = x.empty() ? 1 : x.back(), y0 = 0, y1 = 0;
  for (const auto& s : series)
    for (double v : s.y) { y0 = std::min(y0, v); y1 = std::max(y1, v); }
  if (!(x1 > x0)) x1 = x0 + 1;
  if (!(y1 > y0)) y1 = y0 + 1;
  y1 += 0.05 * (y1 - y0);
  const auto X = [&](double v) { return L + (v - x0) / (x1 - x0) * pw; };
  const auto Y = [&](double v) { return T + ph - (v - y0) / (y1 - y0) * ph; };

  cairo_set_line_width(cr, 1);
  const auto xt = draw::nice_ticks(x0, x1, 8), yt = draw::nice_ticks(y0, y1, 6);
  const double xs = xt.size() > 1 ? xt[1] - xt[0] : 1, ys = yt.size() > 1 ? yt[1] - yt[0] : 1;
  for (double v : xt) {
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, X(v), T); cairo_line_to(cr, X(v), T + ph); cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    draw::text(cr, X(v), T + ph + 8, draw::tick_label(v, xs), 13, 0.5, 0);
  }
  for (double v : yt) {
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, L, Y(v)); cairo_line_to(cr, L + pw, Y(v)); cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    draw::text(cr, L - 8, Y(v), draw::tick_label(v, ys), 13, 1, 0.5);
  }
  cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
  cairo_rectangle(cr, L, T, pw, ph);
  cairo_stroke(cr);
  draw::text(cr, L + 0.5 * pw, H - 16, "time (\u00b5s)", 15, 0.5, 1);
  draw::text(cr, 24, T + 0.5 * ph, ylabel, 15, 0.5, 1, false, -0.5 * 3.14159265358979);
  draw::text(cr, L, 30, title, 17, 0, 1, true);

  cairo_save(cr);
  cairo_rectangle(cr, L, T, pw, ph);
  cairo_clip(cr);
  cairo_set_line_width(cr, 2.2);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (const auto& s : series) {
    const double dash[] = {8, 5};
    cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
    cairo_set_source_rgb(cr, s.colour.r, s.colour.g, s.colour.b);
    for (std::size_t i = 0; i < x.size() && i < s.y.size(); ++i)
      (i == 0 ? cairo_move_to : cairo_line_to)(cr, X(x[i]), Y(s.y[i]));
    cairo_stroke(cr);
  }
  cairo_restore(cr);
  if (legend) {
    double ly = T + 14;
    for (const auto& s : series) {
      const double dash[] = {8, 5};
      cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
      cairo_set_line_width(cr, 2.2);
      cairo_set_source_rgb(cr, s.colour.r, s.colour.g, s.colour.b);
      cairo_move_to(cr, L + pw + 14, ly); cairo_line_to(cr, L + pw + 44, ly); cairo_stroke(cr);
      cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
      draw::text(cr, L + pw + 52, ly, s.label, 13, 0, 0.5);
      ly += 24;
    }
  }
  cairo_destroy(cr);
  try {
    draw::write_png(surface, path);
  } catch (const std::runtime_error&) {
    cairo_surface_destroy(surface);
    throw InputError(fmt::format("cannot write the plot '{}'", path));
  }
  cairo_surface_destroy(surface);
}

}  // namespace

std::vector<std::string> plot_history(const std::string& run_dir, const std::string& out_dir, int width, int height) {
  if (!std::filesystem::is_directory(run_dir)) throw InputError(fmt::format("the run folder '{}' does not exist", run_dir));
  if (width < 200 || width > 10000 || height < 150 || height > 10000)
    throw InputError(fmt::format("plot size {} x {} is outside 200-10000 x 150-10000 pixels", width, height));
  const std::string path = run_dir + "/history.csv";
  const Columns c = read_history(path);
  const auto col = [&](const std::string& n) { return &column(c, n, path); };
  const std::string dir = out_dir.empty() ? run_dir : out_dir;
  if (!out_dir.empty()) make_directories(out_dir);
  const std::vector<double>& t = *col("time_us");
  const std::string name = run_name(run_dir);

  const std::vector<std::string> paths = {dir + "/velocity.png", dir + "/energy.png"};
  line_plot(paths[0], fmt::format("{}: projectile velocity", name), "projectile velocity (m/s)", t,
            {{"projectile", *col("projectile_velocity_m_s"), {0.12, 0.35, 0.65}}}, width, height);
  line_plot(paths[1], fmt::format("{}: energy partition", name), "energy (J)", t,
            {{"projectile kinetic", sum({col("projectile_kinetic_j"), col("projectile_rotational_j")}), {0.12, 0.35, 0.65}},
             {"fabric kinetic", sum({col("target_kinetic_j"), col("target_rotational_j")}), {0.85, 0.45, 0.1}},
             {"strain (bars, rotation)", sum({col("bar_strain_j"), col("rotational_strain_j")}), {0.2, 0.6, 0.25}},
             {"internal (compression)", *col("internal_j"), {0.6, 0.3, 0.65}},
             {"dissipated", sum({col("dissipated_damage_j"), col("dissipated_viscous_j"), col("dissipated_friction_j")}),
              {0.8, 0.15, 0.15}},
             {"total", *col("total_j"), {0.1, 0.1, 0.1}, true}},
            width, height);
  return paths;
}

}  // namespace weft
