// Snapshots (src/io/vtk_writer): read back by VTK's own reader (python3-vtk9, through
// tests/read_vtk_series.py) and by weft's reader, and compared with the simulation that wrote them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <unistd.h>

#include "core/units.hpp"
#include "driver/run.hpp"
#include "io/output_files.hpp"
#include "io/scenario.hpp"
#include "io/vtk_writer.hpp"
#include "materials/tension_bar.hpp"
#include "solver/simulation.hpp"
#include "support/test_patch.hpp"

using namespace weft;
namespace fs = std::filesystem;

namespace {

// A 1 cm x 1 cm patch struck at 600 m/s (failure within the first microseconds).
Scenario tiny_impact(double end_us, double snapshot_us) {
  return scenario_from_string(test::test_patch_toml("vtk_patch") + "velocity_m_s = 600\n", "vtk_patch.toml", {"run.end_time_us=" + std::to_string(end_us), "output.snapshot_interval_us=" + std::to_string(snapshot_us)});
}

std::string temp_dir(const std::string& tag) {
  const fs::path p = fs::temp_directory_path() / ("weft_" + tag + "_" + std::to_string(getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

// The python interpreter that has VTK ("" and the reason when there is none). Debian's
// python3-vtk9 installs into /usr/bin/python3, which a python3 earlier on PATH may not see.
// (vtkmodules.vtkIOXML is the part of `import vtk` the script needs, and loads in a fraction of the time.)
std::string python_with_vtk(std::string& why) {
  for (const std::string py : {"/usr/bin/python3", "python3"})
    if (std::system((py + " -c 'import vtkmodules.vtkIOXML' >/dev/null 2>&1").c_str()) == 0) return py;
  why = "no python3 can 'import vtk' (Debian package python3-vtk9, installed by scripts/setup.sh)";
  return "";
}

// Runs tests/read_vtk_series.py on the series; its JSON.
nlohmann::json vtk_read(const std::string& py, const std::string& pvd) {
  const std::string cmd = py + " " WEFT_SOURCE_DIR "/tests/read_vtk_series.py '" + pvd + "'";
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) return {};
  std::string out;
  char buf[4096];
  for (std::size_t n; (n = fread(buf, 1, sizeof buf, f)) > 0;) out.append(buf, n);
  const int rc = pclose(f);
  EXPECT_EQ(rc, 0) << cmd;
  return nlohmann::json::parse(out, nullptr, false);
}

struct Bounds {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
};

void expect_range(const nlohmann::json& info, double lo, double hi, double tol, const std::string& what) {
  ASSERT_TRUE(info.is_object()) << what << " missing";
  EXPECT_NEAR(info["range"][0].get<double>(), lo, tol) << what;
  EXPECT_NEAR(info["range"][1].get<double>(), hi, tol) << what;
}

}  // namespace

// A snapshot written from a simulation in mid-impact, loaded by vtkXMLUnstructuredGridReader:
// counts, cell types, position bounds and field ranges are the simulation's.
TEST(Vtk, VtkReaderLoadsTheSnapshotOfASimulation) {
  std::string why;
  const std::string py = python_with_vtk(why);
  if (py.empty()) GTEST_SKIP() << why;
  Simulation sim(tiny_impact(1, 0));
  for (int k = 0; k < 40; ++k) sim.step();
  sim.particles.damage[7] = 1.0;  // a known value at the top of the range
  sim.particles.damage[8] = 0.25;
  const std::string dir = temp_dir("vtk_one");
  const SnapshotEntry e = write_snapshot({sim.particles, sim.bonds, sim.time()}, dir, 3);
  write_file_atomic(dir + "/series.pvd", pvd_string({e}));
  const auto r = vtk_read(py, dir + "/series.pvd");
  ASSERT_TRUE(r.is_object());
  ASSERT_EQ(r["datasets"].size(), 2u);
  const auto& P = r["datasets"][0];
  const auto& B = r["datasets"][1];
  EXPECT_EQ(P["file"], "particles_000003.vtu");
  EXPECT_EQ(B["file"], "bars_000003.vtu");
  const ParticleState& p = sim.particles;
  const std::size_t n = p.size();
  EXPECT_EQ(P["points"].get<std::size_t>(), n);
  EXPECT_EQ(P["cells"].get<std::size_t>(), n);
  EXPECT_EQ(P["cell_types"], nlohmann::json::array({1}));  // VTK_VERTEX
  EXPECT_NEAR(P["time_value"].get<double>(), sim.time(), 1e-12);
  EXPECT_NEAR(P["timestep"].get<double>(), sim.time(), 1e-8);

  Bounds b;
  double vmax = 0, umax = 0, tmin = 1e300, tmax = 0, pmax = 0, dmax = 0;
  int layer_max = -10, yarn_max = -10, kind_max = 0, fixed_count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 x = p.position(i);
    for (int k = 0; k < 3; ++k) { b.lo[k] = std::min(b.lo[k], x[k]); b.hi[k] = std::max(b.hi[k], x[k]); }
    vmax = std::max(vmax, norm(p.velocity(i)) * units::cm_us_to_m_s);
    umax = std::max(umax, norm(x - Vec3{p.x0[i], p.y0[i], p.z0[i]}));
    tmin = std::min(tmin, p.temperature[i]);
    tmax = std::max(tmax, p.temperature[i]);
    pmax = std::max(pmax, p.pressure[i] * units::mbar_to_gpa);
    dmax = std::max(dmax, p.damage[i]);
    layer_max = std::max(layer_max, p.layer[i]);
    yarn_max = std::max(yarn_max, p.yarn[i]);
    kind_max = std::max<int>(kind_max, p.kind[i]);
    fixed_count += p.fixed[i];
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(P["bounds"][2 * k].get<double>(), b.lo[k], 1e-6) << "axis " << k;
    EXPECT_NEAR(P["bounds"][2 * k + 1].get<double>(), b.hi[k], 1e-6) << "axis " << k;
  }
  ASSERT_GT(vmax, 500.0);  // the projectile moves
  ASSERT_GT(pmax, 0.0);    // contact has begun
  const auto& pd = P["point_data"];
  expect_range(pd["velocity_m_s"], 0.0, vmax, 1e-3 * vmax, "speed");
  EXPECT_GE(pd["velocity_m_s"]["range"][0].get<double>(), 0.0);
  expect_range(pd["displacement_cm"], 0.0, umax, 1e-6, "displacement");
  expect_range(pd["damage"], 0.0, dmax, 1e-7, "damage");
  EXPECT_EQ(pd["damage"]["count_ge_1"].get<int>(), sim.failed_particles());
  expect_range(pd["temperature_k"], tmin, tmax, 1e-3, "temperature");
  expect_range(pd["pressure_gpa"], 0.0, pmax, 1e-5 * pmax, "pressure");
  expect_range(pd["kind"], 0, kind_max, 0, "kind");
  EXPECT_EQ(kind_max, 1);
  expect_range(pd["layer"], -1, layer_max, 0, "layer");  // projectile particles have layer -1
  expect_range(pd["yarn"], -1, yarn_max, 0, "yarn");
  expect_range(pd["fixed"], 0, 1, 0, "fixed");
  EXPECT_EQ(pd["kind"]["type"], "unsigned char");
  EXPECT_EQ(pd["layer"]["type"], "int");
  EXPECT_EQ(pd["orientation"]["components"], 4);
  expect_range(pd["orientation"], 1.0, 1.0, 1e-6, "|quaternion|");
  expect_range(pd["yarn_axis"], 1.0, 1.0, 1e-6, "|yarn axis|");
  EXPECT_EQ(pd["ellipsoid_axes_cm"]["components"], 9);
  EXPECT_NEAR(pd["semi_axes_cm"]["component_ranges"][0][1].get<double>(),
              *std::max_element(p.ax.begin(), p.ax.end()), 1e-7);
  for (const char* name : {"velocity_m_s", "displacement_cm", "damage", "temperature_k", "pressure_gpa", "layer",
                           "yarn", "kind", "fixed", "orientation", "ellipsoid_axes_cm", "semi_axes_cm"})
    EXPECT_EQ(pd[name]["tuples"].get<std::size_t>(), n) << name;

  // bars: VTK_LINE cells on the same points, strain and damage as cell data
  const BondTable& bonds = sim.bonds;
  EXPECT_EQ(B["points"].get<std::size_t>(), n);
  EXPECT_EQ(B["cells"].get<std::size_t>(), bonds.bars());
  EXPECT_EQ(B["cell_types"], nlohmann::json::array({3}));
  double smin = 1e300, smax = -1e300, bdmax = 0;
  for (std::size_t k = 0; k < bonds.bars(); ++k) {
    const double s = TensionBar::strain(norm(p.position(bonds.bi[k]) - p.position(bonds.bj[k])), bonds.l0[k]);
    smin = std::min(smin, s);
    smax = std::max(smax, s);
    bdmax = std::max(bdmax, bonds.damage_of(k, p.damage));
  }
  expect_range(B["cell_data"]["strain"], smin, smax, 1e-6, "bar strain");
  expect_range(B["cell_data"]["damage"], 0.0, bdmax, 1e-7, "bar damage");
  fs::remove_all(dir);
}

// weft's own reader (used by weft render) gets back exactly the arrays that were written.
TEST(Vtk, OwnReaderRoundTrip) {
  Simulation sim(tiny_impact(1, 0));
  for (int k = 0; k < 5; ++k) sim.step();
  const std::string dir = temp_dir("vtk_rt");
  const SnapshotView view{sim.particles, sim.bonds, sim.time()};
  const SnapshotEntry e = write_snapshot(view, dir, 0);
  const VtuData written = particle_grid(view), back = read_vtu(dir + "/" + e.particles);
  EXPECT_EQ(back.points, written.points);
  EXPECT_EQ(back.connectivity, written.connectivity);
  EXPECT_EQ(back.offsets, written.offsets);
  EXPECT_EQ(back.types, written.types);
  EXPECT_DOUBLE_EQ(back.time, sim.time());
  ASSERT_EQ(back.point_data.size(), written.point_data.size());
  for (std::size_t k = 0; k < written.point_data.size(); ++k) {
    EXPECT_EQ(back.point_data[k].name, written.point_data[k].name);
    EXPECT_EQ(back.point_data[k].type, written.point_data[k].type);
    EXPECT_EQ(back.point_data[k].components, written.point_data[k].components);
    EXPECT_EQ(back.point_data[k].bytes, written.point_data[k].bytes) << written.point_data[k].name;
  }
  // the snapshot is written straight to its file (write_vtu), with the bytes vtu_string forms
  {
    std::ifstream in(dir + "/" + e.particles, std::ios::binary);
    const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(file, vtu_string(written));
    std::ifstream bin(dir + "/" + e.bars, std::ios::binary);
    const std::string bar_file((std::istreambuf_iterator<char>(bin)), std::istreambuf_iterator<char>());
    EXPECT_EQ(bar_file, vtu_string(bar_grid(view)));
  }
  const VtuData bars = read_vtu(dir + "/" + e.bars);
  EXPECT_EQ(bars.num_cells(), sim.bonds.bars());
  ASSERT_NE(bars.cell_array("strain"), nullptr);
  EXPECT_EQ(bars.cell_array("strain")->tuples(), sim.bonds.bars());
  write_file_atomic(dir + "/s.pvd", pvd_string({e, {2.5, "particles_000001.vtu", "bars_000001.vtu"}}));
  const auto series = read_pvd(dir + "/s.pvd");
  ASSERT_EQ(series.size(), 2u);
  EXPECT_NEAR(series[0].time_us, sim.time(), 1e-8);
  EXPECT_EQ(series[0].particles, e.particles);
  EXPECT_EQ(series[1].bars, "bars_000001.vtu");
  EXPECT_THROW(read_vtu(dir + "/missing.vtu"), InputError);
  fs::remove_all(dir);
}

// run_scenario writes a snapshot at t = 0 and every interval into <out>/snapshots with a .pvd
// that lists them in time order; VTK loads every file and the last one agrees with the summary.
TEST(Vtk, RunWritesASeriesThatVtkLoads) {
  const std::string out = temp_dir("vtk_run");
  RunOptions opt;
  opt.out_dir = out;
  opt.quiet = true;
  const auto sum = run_scenario(tiny_impact(2.0, 1.0), opt);
  const std::string pvd = out + "/snapshots/snapshots.pvd";
  ASSERT_TRUE(fs::exists(pvd));
  const auto series = read_pvd(pvd);
  ASSERT_GE(series.size(), 3u);  // 0, ~1, ~2 us
  EXPECT_EQ(series.front().time_us, 0.0);
  EXPECT_NEAR(series[1].time_us, 1.0, 0.05);
  EXPECT_NEAR(series.back().time_us, sum["end_time_us"].get<double>(), 1e-6);
  EXPECT_EQ(sum["snapshots"]["count"].get<std::size_t>(), series.size());

  std::string why;
  const std::string py = python_with_vtk(why);
  if (py.empty()) GTEST_SKIP() << why;
  const auto r = vtk_read(py, pvd);
  ASSERT_TRUE(r.is_object());
  ASSERT_EQ(r["datasets"].size(), 2 * series.size());
  double last_t = -1;
  for (const auto& d : r["datasets"]) {
    EXPECT_EQ(d["points"].get<long>(), sum["particles"].get<long>()) << d["file"];
    if (d["part"] == 0) {
      EXPECT_GT(d["timestep"].get<double>(), last_t);
      last_t = d["timestep"].get<double>();
      EXPECT_NEAR(d["time_value"].get<double>(), last_t, 1e-6);
    } else {
      EXPECT_EQ(d["cells"].get<long>(), sum["bars"].get<long>()) << d["file"];
    }
  }
  const auto& first = r["datasets"][0]["point_data"];
  expect_range(first["displacement_cm"], 0, 0, 0, "displacement at t = 0");
  expect_range(first["damage"], 0, 0, 0, "damage at t = 0");
  const auto& last = r["datasets"][2 * series.size() - 2]["point_data"];
  EXPECT_EQ(last["damage"]["count_ge_1"].get<int>(), sum["failed_particles"].get<int>());
  EXPECT_NEAR(last["temperature_k"]["range"][1].get<double>(), sum["max_temperature_k"].get<double>(),
              1e-4 * sum["max_temperature_k"].get<double>());
  fs::remove_all(out);
}

// The scenario key is accepted and kept in the resolved scenario.
TEST(Vtk, SnapshotIntervalIsAScenarioKey) {
  const Scenario s = tiny_impact(1, 5);
  EXPECT_EQ(s.output.snapshot_interval_us, 5.0);
  EXPECT_NE(resolved_toml(s).find("snapshot_interval_us = 5"), std::string::npos);
  EXPECT_THROW(tiny_impact(1, -1), InputError);
}
