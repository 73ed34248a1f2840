#pragma once
// Several `weft run` simulations at once, as child processes of the weft executable.
//
// Each job is `EXE ARGS...` (ARGS = run SCENARIO --out OUT_DIR --threads T ...) with its stdout
// and stderr in OUT_DIR/run.log (the run's start-up banner, and progress every few seconds since
// stderr is not a terminal there: `tail OUT_DIR/run.log` shows how far it is); up to `parallel`
// jobs run at a time. When one ends its exit status and, if the run wrote one, its summary.json
// are collected. A job that fails (exit 1), is killed, or cannot start is recorded as such; it
// does not stop the others. Used by `weft sweep`, `weft v50` and `weft validate`.
//
// Why processes and not threads: one run already parallelises over OpenMP threads within
// itself, and a separate process keeps each run's thread count, memory and a possible crash to
// itself. On a small machine it is faster to run a few single-threaded simulations side by side
// than one after the other with all threads each (docs/analysis.md has the measurement).
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace weft::analysis {

struct RunJob {
  std::vector<std::string> args;  // arguments after the executable, e.g. {"run", "s.toml", "--out", DIR, ...}
  std::string out_dir;            // the run's --out folder; run.log is written there

  // Filled in by run_jobs:
  int exit_code = -1;             // 0 done, 1 failed run, 2 bad input, 128 + N killed by signal N, -1 not started
  double wall_seconds = 0;        // measured by the parent, start to exit
  nlohmann::json summary;         // the run's summary.json (null if it wrote none)
  std::string message;            // for exit_code != 0: the last line of run.log, or why it did not start
};

// How many jobs to run at once and how many threads each gets, on `cores` cores for `runs` runs.
// Defaults: jobs = min(runs, cores), threads = max(1, cores / jobs). Either may be given.
struct JobPlan {
  int jobs = 1;
  int threads = 1;
};
JobPlan plan_jobs(int runs, int cores, std::optional<int> jobs = std::nullopt,
                  std::optional<int> threads = std::nullopt);

// Cores available to this process (the CPUs it was started on, started_cpus(), else
// hardware_concurrency, at least 1).
int available_cores();

// Path of the running executable (/proc/self/exe resolved); "" if it cannot be found.
std::string self_executable();

// Runs `argv` (argv[0] looked up on PATH) with stdout and stderr appended to `log_path` ("" =
// inherited) and waits for it. Returns its exit code, 128 + N if killed by signal N, or -1 if it
// could not be started.
int run_process(const std::vector<std::string>& argv, const std::string& log_path = "");

// Runs every job (in order of the vector, plan.jobs at a time, each with plan.threads threads: the
// width of its CPU slot where OpenMP binds threads) and fills in their results.
// on_start / on_done are called in the parent as jobs start and end (may be empty).
void run_jobs(const std::string& exe, std::vector<RunJob>& jobs, const JobPlan& plan,
              const std::function<void(const RunJob&)>& on_start = {},
              const std::function<void(const RunJob&)>& on_done = {});

// Carries the runs still in contact at their end time on (`weft resume DIR --end-time-us`),
// `step_us` further at a time, until each is decided or has reached `until_us`; a resumed run's
// result replaces its job's (wall times add up). Each run must have written a checkpoint at its
// end time (a checkpoint interval that divides it). on_round(count, end) is called before each
// round of resumes.
void carry_on_undecided(const std::string& exe, std::vector<RunJob>& jobs, double step_us, double until_us,
                        const JobPlan& plan, const std::function<void(std::size_t, double)>& on_round = {});

}  // namespace weft::analysis
