// Child-process runs of `weft run` (see run_jobs.hpp).
#include "analysis/run_jobs.hpp"

#include <fcntl.h>
#include <sched.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <omp.h>

#include "core/cpu_affinity.hpp"

extern char** environ;

namespace weft::analysis {

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

JobPlan plan_jobs(int runs, int cores, std::optional<int> jobs, std::optional<int> threads) {
  cores = std::max(cores, 1);
  runs = std::max(runs, 1);
  JobPlan p;
  p.jobs = jobs && *jobs > 0 ? *jobs : std::min(runs, cores);
  p.jobs = std::min(p.jobs, runs);
  p.threads = threads && *threads > 0 ? *threads : std::max(1, cores / p.jobs);
  return p;
}

int available_cores() {
  // (the CPUs the process was started on: with OMP_PROC_BIND set, the main thread's own mask is
  // the first OpenMP place only)
  const int n = static_cast<int>(started_cpus().size());
  if (n > 0) return n;
  return std::max(1u, std::thread::hardware_concurrency());
}

std::string self_executable() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : p.string();
}

namespace {

std::string last_log_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // progress lines may be joined by carriage returns: keep the last segment
    if (auto cr = line.rfind('\r'); cr != std::string::npos) line = line.substr(cr + 1);
    if (line.find_first_not_of(" \t") != std::string::npos) last = line;
  }
  return last;
}

nlohmann::json read_summary(const std::string& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nullptr;
  }
}

// Starts one job; returns its pid, or -1 with job.message set.
pid_t start(const std::string& exe, RunJob& job) {
  std::error_code ec;
  fs::create_directories(job.out_dir, ec);
  if (ec) {
    job.message = fmt::format("cannot create the folder '{}': {}", job.out_dir, ec.message());
    return -1;
  }
  fs::remove(fs::path(job.out_dir) / "summary.json", ec);  // never read a stale summary
  const std::string log = (fs::path(job.out_dir) / "run.log").string();

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addclose(&actions, STDIN_FILENO);

  std::vector<std::string> argv_s;
  argv_s.push_back(exe);
  argv_s.insert(argv_s.end(), job.args.begin(), job.args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);

  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    job.message = fmt::format("cannot start '{}': {}", exe, std::strerror(rc));
    return -1;
  }
  return pid;
}

}  // namespace

int run_process(const std::vector<std::string>& argv_in, const std::string& log_path) {
  if (argv_in.empty()) return -1;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!log_path.empty()) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  }
  std::vector<std::string> argv_s = argv_in;
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const CpusForChild all;  // (not only the first OpenMP place: cpu_affinity.hpp)
  const int rc = posix_spawnp(&pid, argv_s[0].c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

void run_jobs(const std::string& exe, std::vector<RunJob>& jobs, const JobPlan& plan,
              const std::function<void(const RunJob&)>& on_start, const std::function<void(const RunJob&)>& on_done) {
  const int parallel = std::max(plan.jobs, 1);
  struct Running {
    std::size_t job;
    clock_type::time_point start;
    int slot;
  };
  std::map<pid_t, Running> running;
  // Each running job has a slot. Where OpenMP binds threads (OMP_PROC_BIND, OMP_PLACES: it has
  // places), a child binds its threads too, from the first CPU it may use, so each slot starts
  // its jobs on CPUs of its own, as many as the job has threads (cpu_affinity.hpp); otherwise
  // every child may use every CPU.
  const std::vector<int> cpus = started_cpus();
  const bool binding = omp_get_num_places() > 0;
  const int per_slot = std::max(plan.threads, 1);
  std::vector<char> slot_busy(static_cast<std::size_t>(parallel), 0);
  std::size_t next = 0;
  while (next < jobs.size() || !running.empty()) {
    while (next < jobs.size() && static_cast<int>(running.size()) < parallel) {
      RunJob& job = jobs[next];
      job.exit_code = -1;
      job.summary = nullptr;
      job.message.clear();
      if (on_start) on_start(job);
      const int slot = static_cast<int>(std::find(slot_busy.begin(), slot_busy.end(), 0) - slot_busy.begin());
      pid_t pid = -1;
      {
        const CpusForChild on(binding ? slot_cpus(cpus, slot, per_slot) : cpus);
        pid = start(exe, job);
      }
      if (pid < 0) {
        if (on_done) on_done(job);
      } else {
        running.emplace(pid, Running{next, clock_type::now(), slot});
        slot_busy[static_cast<std::size_t>(slot)] = 1;
      }
      ++next;
    }
    if (running.empty()) continue;
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      // No child left to wait for (should not happen): mark the rest as lost.
      for (auto& [p, v] : running) {
        jobs[v.job].message = "lost track of the child process";
        if (on_done) on_done(jobs[v.job]);
      }
      running.clear();
      continue;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;  // not one of ours
    RunJob& job = jobs[it->second.job];
    job.wall_seconds = std::chrono::duration<double>(clock_type::now() - it->second.start).count();
    slot_busy[static_cast<std::size_t>(it->second.slot)] = 0;
    running.erase(it);
    if (WIFEXITED(status)) job.exit_code = WEXITSTATUS(status);
    else if (WIFSIGNALED(status)) job.exit_code = 128 + WTERMSIG(status);
    job.summary = read_summary((fs::path(job.out_dir) / "summary.json").string());
    if (job.exit_code != 0) {
      const std::string last = last_log_line((fs::path(job.out_dir) / "run.log").string());
      job.message = WIFSIGNALED(status) ? fmt::format("killed by signal {} ({})", WTERMSIG(status),
                                                      strsignal(WTERMSIG(status)))
                                        : (last.empty() ? fmt::format("exit code {}", job.exit_code) : last);
    }
    if (on_done) on_done(job);
  }
}

void carry_on_undecided(const std::string& exe, std::vector<RunJob>& jobs, double step_us, double until_us,
                        const JobPlan& plan, const std::function<void(std::size_t, double)>& on_round) {
  const auto undecided = [](const RunJob& j) {
    return j.exit_code == 0 && j.summary.is_object() && j.summary.value("outcome", "") == "in_contact_at_end";
  };
  if (!(step_us > 0)) return;
  for (;;) {
    std::vector<RunJob> more;
    std::vector<std::size_t> which;
    double end = 0;
    for (std::size_t k = 0; k < jobs.size(); ++k) {
      const double at = jobs[k].summary.is_object() ? jobs[k].summary.value("end_time_us", 0.0) : 0.0;
      if (!undecided(jobs[k]) || !(at < until_us - 1e-9)) continue;
      RunJob job;
      job.out_dir = jobs[k].out_dir;
      end = std::min(at + step_us, until_us);
      job.args = {"resume", job.out_dir, "--end-time-us", fmt::format("{:.17g}", end), "--threads",
                  std::to_string(plan.threads)};
      more.push_back(std::move(job));
      which.push_back(k);
    }
    if (more.empty()) return;
    if (on_round) on_round(more.size(), end);
    run_jobs(exe, more, plan);
    for (std::size_t m = 0; m < more.size(); ++m) {
      more[m].wall_seconds += jobs[which[m]].wall_seconds;
      jobs[which[m]] = std::move(more[m]);
    }
  }
}

}  // namespace weft::analysis
