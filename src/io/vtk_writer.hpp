#pragma once
// Snapshots in VTK's XML formats (docs/visualisation.md): one UnstructuredGrid file (.vtu) for the
// particles and one for the bars per snapshot, and a .pvd collection listing them with their times,
// so ParaView opens the whole run. Binary "appended raw" data, little endian, UInt64 block headers.
//
// The writer is generic (VtuData -> file); write_snapshot fills it from a SnapshotView. read_vtu and
// read_pvd read back exactly what this writer writes (weft render uses them); they are not
// general VTK readers. The files are tested against VTK's own reader (tests/test_vtk.cpp).
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "state/bond_table.hpp"
#include "state/particle_state.hpp"

namespace weft {

// What a snapshot shows: the particles and bars at one time. The writers read nothing else of a
// run, so io/ needs the state's arrays and not the solver; a Simulation's view is
// {sim.particles, sim.bonds, sim.time()}.
struct SnapshotView {
  const ParticleState& particles;
  const BondTable& bonds;
  double time_us;
};

struct VtuArray {
  std::string name;
  std::string type;     // VTK type name: "Float32", "Float64", "Int32", "UInt8"
  int components = 1;
  std::string bytes;    // raw little-endian values

  std::size_t tuples() const;
  // Component c of tuple i as a double.
  double value(std::size_t i, int c = 0) const;
};

// One unstructured grid: points, cells (VTK connectivity/offsets/types) and named arrays.
struct VtuData {
  std::vector<float> points;  // x, y, z per point
  std::vector<std::int32_t> connectivity, offsets;
  std::vector<std::uint8_t> types;  // VTK cell types: 1 vertex, 3 line
  std::vector<VtuArray> point_data, cell_data;
  double time = 0;  // written as field data "TimeValue" (ParaView shows it)

  std::size_t num_points() const { return points.size() / 3; }
  std::size_t num_cells() const { return types.size(); }
  const VtuArray* point_array(const std::string& name) const;
  const VtuArray* cell_array(const std::string& name) const;
};

template <class T>
VtuArray make_vtu_array(const std::string& name, int components, const std::vector<T>& values);

std::string vtu_string(const VtuData& d);
// The same bytes, straight into the file (atomically: write_file_atomic), without the string.
void write_vtu(const std::string& path, const VtuData& d);
VtuData read_vtu(const std::string& path);  // files written by vtu_string; throws InputError

// One snapshot: its time and the file names (relative to the snapshot folder).
struct SnapshotEntry {
  double time_us = 0;
  std::string particles, bars;
};

// The snapshot's particle grid (points + VTK_VERTEX cells + the point fields of
// docs/visualisation.md) and bar grid (points + VTK_LINE cells, cell data strain and damage).
VtuData particle_grid(SnapshotView view);
VtuData bar_grid(SnapshotView view);
// Writes particles_NNNNNN.vtu and bars_NNNNNN.vtu into dir (atomically).
SnapshotEntry write_snapshot(SnapshotView view, const std::string& dir, int index);
std::string pvd_string(const std::vector<SnapshotEntry>& series);
std::vector<SnapshotEntry> read_pvd(const std::string& path);  // throws InputError

inline constexpr const char* snapshot_folder = "snapshots";
inline constexpr const char* snapshot_series = "snapshots.pvd";

// The run driver's hook: a snapshot at the first call and then every interval; nothing when the
// folder is "" or the interval is 0. Rewrites the .pvd after every snapshot, so a run that stops
// early still leaves a valid series.
class SnapshotSeries {
 public:
  // resume_time_us >= 0: continue the series already in dir up to that time (weft resume).
  SnapshotSeries(const std::string& dir, double interval_us, double resume_time_us = -1.0);
  bool active() const { return active_; }
  void maybe_write(SnapshotView view);  // writes when due
  bool due(double time_us) const;       // whether maybe_write at that time would write
  void finish(SnapshotView view);       // the final state, unless just written
  nlohmann::json summary() const;       // count, seconds spent, folder

 private:
  void write(SnapshotView view);
  std::string dir_;
  double interval_ = 0, next_ = 0, seconds_ = 0;
  bool active_ = false;
  std::vector<SnapshotEntry> series_;
};

}  // namespace weft
