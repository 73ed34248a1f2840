#include "io/vtk_writer.hpp"

#include <fmt/format.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/input_error.hpp"
#include "core/units.hpp"
#include "core/vec3.hpp"
#include "io/output_files.hpp"
#include "materials/tension_bar.hpp"

namespace weft {

static_assert(std::endian::native == std::endian::little, "the VTK writer writes the host's bytes as LittleEndian");

namespace {

template <class T>
const char* vtk_type();
template <> const char* vtk_type<float>() { return "Float32"; }
template <> const char* vtk_type<double>() { return "Float64"; }
template <> const char* vtk_type<std::int32_t>() { return "Int32"; }
template <> const char* vtk_type<std::uint8_t>() { return "UInt8"; }

std::size_t type_size(const std::string& t) {
  if (t == "Float32" || t == "Int32") return 4;
  if (t == "Float64") return 8;
  if (t == "UInt8") return 1;
  throw InputError("unsupported VTK data type '" + t + "'");
}

template <class T>
std::string raw(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

}  // namespace

std::size_t VtuArray::tuples() const { return bytes.size() / (type_size(type) * components); }

double VtuArray::value(std::size_t i, int c) const {
  const std::size_t k = i * components + c;
  const char* p = bytes.data();
  if (type == "Float32") { float v; std::memcpy(&v, p + 4 * k, 4); return v; }
  if (type == "Float64") { double v; std::memcpy(&v, p + 8 * k, 8); return v; }
  if (type == "Int32") { std::int32_t v; std::memcpy(&v, p + 4 * k, 4); return v; }
  return static_cast<unsigned char>(p[k]);
}

const VtuArray* VtuData::point_array(const std::string& name) const {
  for (const auto& a : point_data)
    if (a.name == name) return &a;
  return nullptr;
}
const VtuArray* VtuData::cell_array(const std::string& name) const {
  for (const auto& a : cell_data)
    if (a.name == name) return &a;
  return nullptr;
}

template <class T>
VtuArray make_vtu_array(const std::string& name, int components, const std::vector<T>& values) {
  return {name, vtk_type<T>(), components, raw(values)};
}
template VtuArray make_vtu_array(const std::string&, int, const std::vector<float>&);
template VtuArray make_vtu_array(const std::string&, int, const std::vector<double>&);
template VtuArray make_vtu_array(const std::string&, int, const std::vector<std::int32_t>&);
template VtuArray make_vtu_array(const std::string&, int, const std::vector<std::uint8_t>&);

namespace {
// The file's bytes, in order, to put(const char*, std::size_t): the XML with each array's offset
// into the appended data, then the appended blocks (a UInt64 byte count and the bytes each)
// straight from the arrays, without gathering them into one string first.
template <class Put>
void emit_vtu(const VtuData& d, Put&& put) {
  const VtuArray time = make_vtu_array("TimeValue", 1, std::vector<double>{d.time});
  const VtuArray points = make_vtu_array("Points", 3, d.points);
  const VtuArray connectivity = make_vtu_array("connectivity", 1, d.connectivity);
  const VtuArray offsets = make_vtu_array("offsets", 1, d.offsets);
  const VtuArray types = make_vtu_array("types", 1, d.types);
  std::vector<const VtuArray*> blocks{&time};
  for (const auto& a : d.point_data) blocks.push_back(&a);
  for (const auto& a : d.cell_data) blocks.push_back(&a);
  for (const VtuArray* a : {&points, &connectivity, &offsets, &types}) blocks.push_back(a);
  std::vector<std::uint64_t> at;
  std::uint64_t next = 0;
  for (const VtuArray* a : blocks) {
    at.push_back(next);
    next += sizeof(std::uint64_t) + a->bytes.size();
  }
  std::size_t k = 0;
  auto array = [&](std::string& xml, const VtuArray& a) {
    xml += fmt::format("        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{}\"/>\n",
                       a.type, a.name, a.components, at[k++]);
  };
  std::string xml =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      "  <UnstructuredGrid>\n    <FieldData>\n";
  xml += fmt::format("      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"appended\" "
                     "offset=\"{}\"/>\n    </FieldData>\n",
                     at[k++]);
  xml += fmt::format("    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", d.num_points(), d.num_cells());
  xml += "      <PointData>\n";
  for (const auto& a : d.point_data) array(xml, a);
  xml += "      </PointData>\n      <CellData>\n";
  for (const auto& a : d.cell_data) array(xml, a);
  xml += "      </CellData>\n      <Points>\n";
  array(xml, points);
  xml += "      </Points>\n      <Cells>\n";
  for (const VtuArray* a : {&connectivity, &offsets, &types}) array(xml, *a);
  xml += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n   _";
  put(xml.data(), xml.size());
  for (const VtuArray* a : blocks) {
    const std::uint64_t n = a->bytes.size();
    put(reinterpret_cast<const char*>(&n), sizeof n);
    put(a->bytes.data(), a->bytes.size());
  }
  const std::string tail = "\n  </AppendedData>\n</VTKFile>\n";
  put(tail.data(), tail.size());
}
}  // namespace

std::string vtu_string(const VtuData& d) {
  std::string out;
  emit_vtu(d, [&](const char* p, std::size_t n) { out.append(p, n); });
  return out;
}

void write_vtu(const std::string& path, const VtuData& d) {
  write_file_atomic(path, [&](std::ostream& out) { emit_vtu(d, [&](const char* p, std::size_t n) { out.write(p, static_cast<std::streamsize>(n)); }); });
}

namespace {
std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("cannot open '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The attributes of one XML tag, <name a="1" b="2"/>.
std::map<std::string, std::string> attributes(const std::string& tag) {
  std::map<std::string, std::string> out;
  std::size_t p = tag.find_first_of(" \t\n");
  while (p != std::string::npos) {
    const std::size_t eq = tag.find('=', p);
    if (eq == std::string::npos) break;
    const std::size_t q1 = tag.find('"', eq), q2 = tag.find('"', q1 + 1);
    if (q1 == std::string::npos || q2 == std::string::npos) break;
    const std::size_t k0 = tag.find_first_not_of(" \t\n", p);
    out[tag.substr(k0, eq - k0)] = tag.substr(q1 + 1, q2 - q1 - 1);
    p = q2 + 1;
  }
  return out;
}

template <class T>
std::vector<T> as_vector(const VtuArray& a) {
  std::vector<T> v(a.bytes.size() / sizeof(T));
  std::memcpy(v.data(), a.bytes.data(), v.size() * sizeof(T));
  return v;
}
}  // namespace

VtuData read_vtu(const std::string& path) {
  const std::string text = read_all(path);
  const auto bad = [&](const std::string& why) { return InputError(fmt::format("'{}' is not a weft snapshot: {}", path, why)); };
  const std::size_t app_tag = text.find("<AppendedData encoding=\"raw\">");
  if (text.find("header_type=\"UInt64\"") == std::string::npos || app_tag == std::string::npos)
    throw bad("expected raw appended data with UInt64 headers");
  const std::size_t base = text.find('_', app_tag) + 1;
  VtuData d;
  std::string section;
  for (std::size_t p = text.find('<'); p < app_tag; p = text.find('<', p + 1)) {
    const std::size_t end = text.find('>', p);
    const std::string tag = text.substr(p + 1, end - p - 1);
    const std::string name = tag.substr(0, tag.find_first_of(" \t\n/"));
    if (name == "PointData" || name == "CellData" || name == "Points" || name == "Cells" || name == "FieldData")
      section = tag.back() == '/' ? "" : name;
    if (name != "DataArray") continue;
    auto at = attributes(tag);
    VtuArray a{at["Name"], at["type"], at.count("NumberOfComponents") ? std::stoi(at["NumberOfComponents"]) : 1, {}};
    const std::size_t off = base + std::stoull(at["offset"]);
    std::uint64_t n = 0;
    if (off + sizeof n > text.size()) throw bad("truncated data");
    std::memcpy(&n, text.data() + off, sizeof n);
    if (off + sizeof n + n > text.size()) throw bad("truncated data");
    a.bytes = text.substr(off + sizeof n, n);
    type_size(a.type);
    if (section == "PointData") d.point_data.push_back(std::move(a));
    else if (section == "CellData") d.cell_data.push_back(std::move(a));
    else if (section == "Points") d.points = as_vector<float>(a);
    else if (section == "FieldData" && a.name == "TimeValue") d.time = a.value(0);
    else if (a.name == "connectivity") d.connectivity = as_vector<std::int32_t>(a);
    else if (a.name == "offsets") d.offsets = as_vector<std::int32_t>(a);
    else if (a.name == "types") d.types = as_vector<std::uint8_t>(a);
  }
  return d;
}

VtuData particle_grid(SnapshotView view) {
  const ParticleState& p = view.particles;
  const std::size_t n = p.size();
  const auto V = units::cm_us_to_m_s;
  VtuData d;
  d.time = view.time_us;
  d.points.resize(3 * n);
  std::vector<float> vel(3 * n), disp(3 * n), quat(4 * n), axis(3 * n), tensor(9 * n), semi(3 * n);
  std::vector<float> damage(n), temperature(n), pressure(n), strain(n);
  std::vector<std::int32_t> layer(p.layer.begin(), p.layer.end()), yarn(p.yarn.begin(), p.yarn.end());
  d.connectivity.resize(n);
  d.offsets.resize(n);
  d.types.assign(n, 1);  // VTK_VERTEX
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 x = p.position(i), v = p.velocity(i), a = p.semi_axes(i);
    const Vec3 u = x - Vec3{p.x0[i], p.y0[i], p.z0[i]};
    const Mat3 R = rotation_matrix(p.orientation(i));
    for (int k = 0; k < 3; ++k) {
      d.points[3 * i + k] = static_cast<float>(x[k]);
      vel[3 * i + k] = static_cast<float>(v[k] * V);
      disp[3 * i + k] = static_cast<float>(u[k]);
      semi[3 * i + k] = static_cast<float>(a[k]);
      axis[3 * i + k] = static_cast<float>(R.m[k][0]);
      // column-major 3x3: column j is body axis j (world frame) times its semi-axis
      for (int j = 0; j < 3; ++j) tensor[9 * i + 3 * j + k] = static_cast<float>(R.m[k][j] * a[j]);
    }
    const double q[4] = {p.qw[i], p.qx[i], p.qy[i], p.qz[i]};
    for (int k = 0; k < 4; ++k) quat[4 * i + k] = static_cast<float>(q[k]);
    damage[i] = static_cast<float>(p.damage[i]);
    temperature[i] = static_cast<float>(p.temperature[i]);
    pressure[i] = static_cast<float>(p.pressure[i] * units::mbar_to_gpa);
    strain[i] = static_cast<float>(p.avg_strain[i]);
    d.connectivity[i] = static_cast<std::int32_t>(i);
    d.offsets[i] = static_cast<std::int32_t>(i + 1);
  }
  d.point_data = {make_vtu_array("velocity_m_s", 3, vel),
                  make_vtu_array("displacement_cm", 3, disp),
                  make_vtu_array("damage", 1, damage),
                  make_vtu_array("temperature_k", 1, temperature),
                  make_vtu_array("pressure_gpa", 1, pressure),
                  make_vtu_array("strain", 1, strain),
                  make_vtu_array("layer", 1, layer),
                  make_vtu_array("yarn", 1, yarn),
                  make_vtu_array("kind", 1, p.kind),
                  make_vtu_array("fixed", 1, p.fixed),
                  make_vtu_array("orientation", 4, quat),
                  make_vtu_array("yarn_axis", 3, axis),
                  make_vtu_array("ellipsoid_axes_cm", 9, tensor),
                  make_vtu_array("semi_axes_cm", 3, semi)};
  return d;
}

VtuData bar_grid(SnapshotView view) {
  const ParticleState& p = view.particles;
  const BondTable& b = view.bonds;
  const std::size_t n = p.size(), m = b.bars();
  VtuData d;
  d.time = view.time_us;
  d.points.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    d.points[3 * i] = static_cast<float>(p.x[i]);
    d.points[3 * i + 1] = static_cast<float>(p.y[i]);
    d.points[3 * i + 2] = static_cast<float>(p.z[i]);
  }
  d.connectivity.resize(2 * m);
  d.offsets.resize(m);
  d.types.assign(m, 3);  // VTK_LINE
  std::vector<float> strain(m), damage(m);
  for (std::size_t k = 0; k < m; ++k) {
    const auto i = b.bi[k], j = b.bj[k];
    d.connectivity[2 * k] = i;
    d.connectivity[2 * k + 1] = j;
    d.offsets[k] = static_cast<std::int32_t>(2 * k + 2);
    strain[k] = static_cast<float>(TensionBar::strain(norm(p.position(i) - p.position(j)), b.l0[k]));
    damage[k] = static_cast<float>(b.damage_of(k, p.damage));
  }
  d.cell_data = {make_vtu_array("strain", 1, strain), make_vtu_array("damage", 1, damage)};
  return d;
}

SnapshotEntry write_snapshot(SnapshotView view, const std::string& dir, int index) {
  SnapshotEntry e{view.time_us, fmt::format("particles_{:06d}.vtu", index), fmt::format("bars_{:06d}.vtu", index)};
  write_vtu(dir + "/" + e.particles, particle_grid(view));
  write_vtu(dir + "/" + e.bars, bar_grid(view));
  return e;
}

std::string pvd_string(const std::vector<SnapshotEntry>& series) {
  std::string s =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      "  <Collection>\n";
  for (const auto& e : series) {
    s += fmt::format("    <DataSet timestep=\"{:.9g}\" part=\"0\" name=\"particles\" file=\"{}\"/>\n", e.time_us, e.particles);
    s += fmt::format("    <DataSet timestep=\"{:.9g}\" part=\"1\" name=\"bars\" file=\"{}\"/>\n", e.time_us, e.bars);
  }
  s += "  </Collection>\n</VTKFile>\n";
  return s;
}

std::vector<SnapshotEntry> read_pvd(const std::string& path) {
  const std::string text = read_all(path);
  std::vector<SnapshotEntry> out;
  for (std::size_t p = text.find("<DataSet"); p != std::string::npos; p = text.find("<DataSet", p + 1)) {
    auto at = attributes(text.substr(p + 1, text.find('>', p) - p - 1));
    const double t = std::stod(at["timestep"]);
    if (out.empty() || out.back().time_us != t) out.push_back({t, "", ""});
    (at["part"] == "1" ? out.back().bars : out.back().particles) = at["file"];
  }
  return out;
}

SnapshotSeries::SnapshotSeries(const std::string& dir, double interval_us, double resume_time_us)
    : dir_(dir), interval_(interval_us), active_(!dir.empty() && interval_us > 0) {
  if (!active_) return;
  make_directories(dir_);
  if (resume_time_us >= 0) {
    // A resumed run continues its series: keep the snapshots up to the checkpoint's time.
    const std::string pvd = dir_ + "/" + snapshot_series;
    if (std::filesystem::exists(pvd))
      for (const auto& e : read_pvd(pvd))
        if (e.time_us <= resume_time_us + 1e-9) series_.push_back(e);
    next_ = (std::floor(resume_time_us / interval_ + 1e-9) + 1) * interval_;
    if (series_.empty()) next_ = 0;
    return;
  }
  // Files of an earlier run in the same folder would be mistaken for this one's.
  for (const auto& f : std::filesystem::directory_iterator(dir_)) {
    const std::string name = f.path().filename().string();
    if ((name.starts_with("particles_") || name.starts_with("bars_")) && name.ends_with(".vtu"))
      std::filesystem::remove(f.path());
  }
}

void SnapshotSeries::write(SnapshotView view) {
  const auto t0 = std::chrono::steady_clock::now();
  series_.push_back(write_snapshot(view, dir_, static_cast<int>(series_.size())));
  write_file_atomic(dir_ + "/" + snapshot_series, pvd_string(series_));
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool SnapshotSeries::due(double t) const {
  if (!active_ || (!series_.empty() && t < next_ - 1e-9 * interval_)) return false;
  return series_.empty() || t > series_.back().time_us;
}

void SnapshotSeries::maybe_write(SnapshotView view) {
  if (!due(view.time_us)) return;
  write(view);
  next_ = (std::floor(view.time_us / interval_ + 1e-9) + 1) * interval_;
}

void SnapshotSeries::finish(SnapshotView view) {
  if (active_ && (series_.empty() || series_.back().time_us < view.time_us)) write(view);
}

nlohmann::json SnapshotSeries::summary() const {
  return {{"count", series_.size()}, {"seconds", seconds_}, {"folder", dir_}, {"interval_us", interval_}};
}

}  // namespace weft
