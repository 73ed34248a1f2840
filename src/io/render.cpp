// weft render: one snapshot as a picture. Each particle is drawn as the exact orthographic outline
// of its ellipsoid (an ellipse), far to near (painter's algorithm); fabric in the colour of the
// field, projectile in grey, both shaded slightly by depth.
#include "io/render.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>

#include "core/input_error.hpp"
#include "core/units.hpp"
#include "core/vec3.hpp"
#include "io/draw.hpp"
#include "io/vtk_writer.hpp"

namespace weft {

namespace fs = std::filesystem;

const std::vector<std::string>& render_fields() {
  static const std::vector<std::string> f = {"damage", "velocity", "temperature", "pressure", "displacement", "layer"};
  return f;
}

std::string run_name(const std::string& run_dir) {
  fs::path p = fs::absolute(run_dir).lexically_normal();
  if (!p.has_filename()) p = p.parent_path();
  return p.filename().string();
}

namespace {

struct Camera {
  std::string name;
  Vec3 right, up, toward;  // toward: from the scene to the viewer
};

Camera oblique_camera() {
  const double az = -30 * units::pi / 180, el = 35 * units::pi / 180;
  const Vec3 toward{std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), std::sin(el)};
  const Vec3 right{std::cos(az), std::sin(az), 0};
  return {"oblique view", right, cross(toward, right), toward};
}
Camera side_camera() { return {"side view (along y)", {1, 0, 0}, {0, 0, 1}, {0, -1, 0}}; }

struct Particles {
  std::vector<Vec3> x;
  std::vector<Vec3> axes[3];  // world semi-axis vectors, cm
  std::vector<int> kind;
  std::vector<double> value;  // the field, fabric particles
};

std::string field_label(const std::string& f) {
  if (f == "velocity") return "speed (m/s)";
  if (f == "temperature") return "temperature (K)";
  if (f == "pressure") return "pressure (GPa)";
  if (f == "displacement") return "displacement (cm)";
  return f;
}

Particles load(const std::string& path, const std::string& field) {
  const VtuData d = read_vtu(path);
  const std::size_t n = d.num_points();
  const auto need = [&](const std::string& name, int comps) {
    const VtuArray* a = d.point_array(name);
    if (!a || a->components != comps || a->tuples() != n)
      throw InputError(fmt::format("'{}' lacks the point field '{}'", path, name));
    return a;
  };
  const VtuArray* kind = need("kind", 1);
  const VtuArray* tensor = need("ellipsoid_axes_cm", 9);
  const VtuArray* src = nullptr;
  if (field == "damage") src = need("damage", 1);
  else if (field == "velocity") src = need("velocity_m_s", 3);
  else if (field == "temperature") src = need("temperature_k", 1);
  else if (field == "pressure") src = need("pressure_gpa", 1);
  else if (field == "displacement") src = need("displacement_cm", 3);
  else src = need("layer", 1);
  Particles p;
  p.x.resize(n);
  for (auto& a : p.axes) a.resize(n);
  p.kind.resize(n);
  p.value.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.x[i] = {d.points[3 * i], d.points[3 * i + 1], d.points[3 * i + 2]};
    for (int j = 0; j < 3; ++j)
      p.axes[j][i] = {tensor->value(i, 3 * j), tensor->value(i, 3 * j + 1), tensor->value(i, 3 * j + 2)};
    p.kind[i] = static_cast<int>(kind->value(i));
    double v = 0;
    for (int c = 0; c < src->components; ++c) v += src->value(i, c) * src->value(i, c);
    p.value[i] = src->components == 1 ? src->value(i) : std::sqrt(v);
  }
  return p;
}

struct Range {
  double lo = 0, hi = 1;
};

Range field_range(const Particles& p, const std::string& field) {
  if (field == "damage") return {0, 1};
  Range r{1e300, -1e300};
  for (std::size_t i = 0; i < p.x.size(); ++i)
    if (p.kind[i] == 0) { r.lo = std::min(r.lo, p.value[i]); r.hi = std::max(r.hi, p.value[i]); }
  if (r.lo > r.hi) return {0, 1};
  if (field != "temperature") r.lo = std::min(r.lo, 0.0);  // magnitudes and pressure start at 0
  if (field == "layer") r.hi = std::max(r.hi, r.lo + 1);
  if (!(r.hi - r.lo > 1e-9 * std::max(1.0, std::abs(r.hi)))) r.hi = r.lo + (field == "temperature" ? 1.0 : 1e-6);
  return r;
}

struct Box {
  double x, y, w, h;
};

// Draws the particles seen through cam into box (equal scale in both directions, fitted).
void draw_panel(cairo_t* cr, const Particles& p, const Range& range, const Camera& cam, const Box& box) {
  const std::size_t n = p.x.size();
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300, d0 = 1e300, d1 = -1e300;
  std::vector<double> depth(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double X = dot(p.x[i], cam.right), Y = dot(p.x[i], cam.up);
    depth[i] = dot(p.x[i], cam.toward);
    x0 = std::min(x0, X); x1 = std::max(x1, X); y0 = std::min(y0, Y); y1 = std::max(y1, Y);
    d0 = std::min(d0, depth[i]); d1 = std::max(d1, depth[i]);
  }
  const double pad = 0.04 * std::max(x1 - x0, y1 - y0) + 1e-6;
  x0 -= pad; x1 += pad; y0 -= pad; y1 += pad;
  const double label_h = 24;
  const double s = std::min(box.w / (x1 - x0), (box.h - label_h) / (y1 - y0));  // pixels per cm
  const double cx = box.x + 0.5 * box.w - s * 0.5 * (x0 + x1);
  const double cy = box.y + label_h + 0.5 * (box.h - label_h) + s * 0.5 * (y0 + y1);

  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return depth[a] < depth[b]; });
  const double min_r = 0.8 / s;  // keep particles visible when they are smaller than a pixel
  for (std::size_t i : order) {
    // Orthographic outline of the ellipsoid: S = sum_j (P w_j)(P w_j)^T, drawn as L * unit circle, S = L L^T.
    double s11 = min_r * min_r, s12 = 0, s22 = min_r * min_r;
    for (int j = 0; j < 3; ++j) {
      const double a = dot(p.axes[j][i], cam.right), b = dot(p.axes[j][i], cam.up);
      s11 += a * a; s12 += a * b; s22 += b * b;
    }
    const double l11 = std::sqrt(s11), l21 = s12 / l11, l22 = std::sqrt(std::max(s22 - l21 * l21, 1e-30));
    cairo_matrix_t m;
    cairo_matrix_init(&m, s * l11, -s * l21, 0, -s * l22, cx + s * dot(p.x[i], cam.right), cy - s * dot(p.x[i], cam.up));
    cairo_set_matrix(cr, &m);
    cairo_new_path(cr);
    cairo_arc(cr, 0, 0, 1, 0, 2 * units::pi);
    cairo_identity_matrix(cr);
    const double shade = 0.72 + 0.28 * (d1 > d0 ? (depth[i] - d0) / (d1 - d0) : 1.0);
    draw::Rgb c = p.kind[i] == 1 ? draw::Rgb{0.62, 0.62, 0.64}
                                 : draw::viridis((p.value[i] - range.lo) / (range.hi - range.lo));
    cairo_set_source_rgb(cr, c.r * shade, c.g * shade, c.b * shade);
    cairo_fill(cr);
  }
  // label and a scale bar along the screen's horizontal (a true length in both views)
  cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
  draw::text(cr, box.x + 8, box.y + 4, cam.name, 15, 0, 0);
  const double want = 0.25 * box.w / s, p10 = std::pow(10.0, std::floor(std::log10(want)));
  const double len_cm = want >= 5 * p10 ? 5 * p10 : (want >= 2 * p10 ? 2 * p10 : p10);  // largest 1, 2, 5 x 10^k
  const double bx = box.x + 12, by = box.y + box.h - 12;
  cairo_set_line_width(cr, 3);
  cairo_move_to(cr, bx, by);
  cairo_line_to(cr, bx + s * len_cm, by);
  cairo_stroke(cr);
  draw::text(cr, bx + 0.5 * s * len_cm, by - 6, fmt::format("{:g} cm", len_cm), 13, 0.5, 1);
}

void draw_colour_bar(cairo_t* cr, const Box& box, const Range& r, const std::string& field) {
  const double bw = 22, top = box.y + 36, bottom = box.y + box.h - 20, left = box.x + 10;
  for (int k = 0; k < 256; ++k) {
    const double t0 = k / 256.0, t1 = (k + 1) / 256.0;
    const draw::Rgb c = draw::viridis((k + 0.5) / 256.0);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_rectangle(cr, left, bottom - t1 * (bottom - top), bw, (t1 - t0) * (bottom - top) + 0.5);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, left, top, bw, bottom - top);
  cairo_stroke(cr);
  const auto ticks = draw::nice_ticks(r.lo, r.hi, 5);
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : std::max(std::abs(r.hi - r.lo), 1e-12);
  for (double v : ticks) {
    if (field == "layer" && std::abs(v - std::round(v)) > 1e-9) continue;
    const double y = bottom - (v - r.lo) / (r.hi - r.lo) * (bottom - top);
    cairo_move_to(cr, left + bw, y);
    cairo_line_to(cr, left + bw + 5, y);
    cairo_stroke(cr);
    draw::text(cr, left + bw + 8, y, draw::tick_label(v, step), 13, 0, 0.5);
  }
  // The name above its unit, so a long label stays inside the bar's column.
  const std::string label = field_label(field);
  const auto cut = label.find(" (");
  if (cut == std::string::npos) {
    draw::text(cr, left, box.y + 12, label, 14, 0, 0.5, true);
  } else {
    draw::text(cr, left, box.y + 4, label.substr(0, cut), 14, 0, 0.5, true);
    draw::text(cr, left, box.y + 20, label.substr(cut + 1), 13, 0, 0.5);
  }
}

std::string describe_run(const std::string& run_dir) {
  std::ifstream in(run_dir + "/summary.json");
  const std::string name = run_name(run_dir);
  if (!in) return name;
  try {
    const auto j = nlohmann::json::parse(in);
    return fmt::format("{}: {:.0f} m/s impact, {} layer{}", j.value("scenario", name),
                       j.value("impact_velocity_m_s", 0.0), j.value("layers", 1), j.value("layers", 1) == 1 ? "" : "s");
  } catch (const std::exception&) {
    return name;
  }
}

}  // namespace

RenderResult render_run(const std::string& run_dir, const RenderOptions& opt) {
  if (!fs::is_directory(run_dir)) throw InputError(fmt::format("the run folder '{}' does not exist", run_dir));
  const auto& fields = render_fields();
  if (std::find(fields.begin(), fields.end(), opt.field) == fields.end())
    throw InputError(fmt::format("unknown field '{}' (known: damage, velocity, temperature, pressure, displacement, layer)",
                                 opt.field));
  if (opt.view != "oblique" && opt.view != "side" && opt.view != "both")
    throw InputError(fmt::format("unknown view '{}' (known: oblique, side, both)", opt.view));
  if (opt.width < 200 || opt.width > 10000 || opt.height < 150 || opt.height > 10000)
    throw InputError(fmt::format("image size {} x {} is outside 200-10000 x 150-10000 pixels", opt.width, opt.height));
  const std::string dir = run_dir + "/" + snapshot_folder;
  const std::string pvd = dir + "/" + snapshot_series;
  if (!fs::exists(pvd))
    throw InputError(fmt::format("'{}' has no snapshots ({} is missing): run with output.snapshot_interval_us > 0, e.g. "
                                 "--set output.snapshot_interval_us=5",
                                 run_dir, pvd));
  const auto series = read_pvd(pvd);
  if (series.empty()) throw InputError(fmt::format("'{}' lists no snapshots", pvd));
  const SnapshotEntry* pick = &series.back();
  if (opt.time_us >= 0)
    for (const auto& e : series)
      if (std::abs(e.time_us - opt.time_us) < std::abs(pick->time_us - opt.time_us)) pick = &e;

  const Particles p = load(dir + "/" + pick->particles, opt.field);
  const Range range = field_range(p, opt.field);

  const int W = opt.width, H = opt.height;
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  const double title_h = 44, bar_w = 130, margin = 10;
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  draw::text(cr, margin + 4, 28, fmt::format("{}   t = {:.2f} \u00b5s   colour: {}", describe_run(run_dir), pick->time_us,
                                            field_label(opt.field)),
             18, 0, 1, true);
  const Box area{margin, title_h, W - bar_w - 2 * margin, H - title_h - margin};
  std::vector<Camera> cams;
  if (opt.view != "side") cams.push_back(oblique_camera());
  if (opt.view != "oblique") cams.push_back(side_camera());
  const double gap = 10, pw = (area.w - gap * (cams.size() - 1)) / cams.size();
  for (std::size_t k = 0; k < cams.size(); ++k) {
    const Box b{area.x + k * (pw + gap), area.y, pw, area.h};
    cairo_set_source_rgb(cr, 0.985, 0.985, 0.985);
    cairo_rectangle(cr, b.x, b.y, b.w, b.h);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.8, 0.8, 0.8);
    cairo_set_line_width(cr, 1);
    cairo_stroke(cr);
    cairo_save(cr);
    cairo_rectangle(cr, b.x, b.y, b.w, b.h);
    cairo_clip(cr);
    draw_panel(cr, p, range, cams[k], b);
    cairo_restore(cr);
  }
  draw_colour_bar(cr, {W - bar_w, title_h, bar_w - margin, H - title_h - margin}, range, opt.field);
  cairo_destroy(cr);

  RenderResult res;
  res.time_us = pick->time_us;
  res.snapshot = dir + "/" + pick->particles;
  res.path = opt.out.empty() ? fmt::format("{}/render_{}_{:.1f}us.png", run_dir, opt.field, pick->time_us) : opt.out;
  try {
    draw::write_png(surface, res.path);
  } catch (const std::runtime_error& e) {
    cairo_surface_destroy(surface);
    throw InputError(fmt::format("cannot write the image '{}'", res.path));
  }
  cairo_surface_destroy(surface);
  return res;
}

}  // namespace weft
