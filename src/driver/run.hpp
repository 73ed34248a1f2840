#pragma once
// Running a scenario end to end: the time-step loop with its stop rules, the history, progress
// on stderr, checkpoints, and the outputs of interface.md (summary.json, history.csv, resolved
// scenario).
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "core/input_error.hpp"
#include "spec/scenario.hpp"

namespace weft {

class Simulation;

struct RunOptions {
  std::string out_dir;    // "" = do not write files
  int threads = 0;        // 0 = scenario's, then all cores
  bool quiet = false;
  bool progress_tty = false;
  // resume_run only: run on to this later end time (us) instead of the scenario's; 0 = keep it.
  double end_time_us = 0;
  // Called before every step (instrumentation and fault-injection tests); with it, no step ends
  // with the next one's first half kick and drift (Simulation::StepEnd).
  std::function<void(Simulation&)> before_step;
  // Steps whose end nothing reads (no history row, snapshot, checkpoint, end or possible stop
  // after them) end with the next step's first half kick and drift in the same pass
  // (Simulation::StepEnd::continues): the same numbers to the bit, one pass over the particles
  // less per step. false: every step ends observed (tests compare the two).
  bool fuse_steps = true;
};

// Runs the scenario; returns the summary (as written to summary.json). Throws InputError for bad
// input and RunFailure (after writing outputs marked incomplete) for a failed run.
nlohmann::json run_scenario(const Scenario& s, const RunOptions& opt);

// Continues the run whose checkpoint is RUN_DIR/checkpoint.bin, writing into RUN_DIR. The result
// equals the uninterrupted run's, bit for bit, when the thread count is the same (the default:
// the checkpoint records it). With opt.end_time_us the run goes on to that later end time (an
// undecided run extended); the checkpoint and scenario.resolved.toml then record the new one.
nlohmann::json resume_run(const std::string& run_dir, const RunOptions& opt);

// The simulation of RUN_DIR/checkpoint.bin alone, restored as resume_run restores it but without
// the driver's state: for timing real steps of a real run (`weft bench --checkpoint`). Built with
// `threads` (0 = the checkpointed run's); `threads` holds the count used.
struct CheckpointedSimulation {
  Scenario scenario;
  std::unique_ptr<Simulation> simulation;
  int threads = 1;
};
CheckpointedSimulation load_checkpoint(const std::string& run_dir, int threads);

// The wall time of each part of the time step (PhaseTimes) in ns per particle-step, over the
// `steps` steps whose times sim.phase_times() holds: `phase_ns_per_particle_step` of summary.json
// and of `weft bench --json`.
nlohmann::json phase_profile(const Simulation& sim, long steps);

// Keys of summary.json that measure the machine rather than the physics (excluded when comparing
// a resumed run with an uninterrupted one).
bool is_timing_key(const std::string& key);
// Each loop cut by the threads' speeds, with its threads' shares now (ThreadSplit).
nlohmann::json thread_shares_report(const Simulation& sim);

}  // namespace weft
