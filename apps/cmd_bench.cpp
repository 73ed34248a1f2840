// weft bench: see interface.md.
#include <fmt/format.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include <chrono>
#include <omp.h>
#include "core/cpu_affinity.hpp"
#include "core/cpu_steal.hpp"
#include "driver/run.hpp"
#include "io/scenario.hpp"
#include "solver/simulation.hpp"

namespace weft::cli {

using nlohmann::json;

namespace {
// Whether this process runs with glibc's huge-page tunable (apps/huge_pages.cpp), and how much
// of its memory is on transparent huge pages now (AnonHugePages of /proc/self/smaps_rollup,
// 0 where that is not readable).
json huge_pages_report() {
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  const bool requested = tunables && std::strstr(tunables, "glibc.malloc.hugetlb=1");
  long long kib = 0;
  std::ifstream in("/proc/self/smaps_rollup");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("AnonHugePages:", 0) == 0) kib = std::atoll(line.c_str() + 14);
  return {{"requested", requested}, {"bytes", kib * 1024}};
}

// `count` steps as a run takes the steps nothing reads after: each but the last ending with the
// next one's first half kick and drift (Simulation::StepEnd::continues; fsp_1layer ends 196 of
// its 7,951 steps observed, for its history rows and the end).
void run_steps(Simulation& sim, int count) {
  for (int k = 0; k < count; ++k)
    sim.step(k + 1 < count ? Simulation::StepEnd::continues : Simulation::StepEnd::observed);
}

// The machine's CPU time over the timed steps that the host gave to others (steal) and that no
// one used (idle), as fractions of all its CPUs' time (core/cpu_steal.hpp); null where unknown.
json cpu_time_report(const std::optional<CpuShares>& shares) {
  if (!shares) return {{"steal_fraction", nullptr}, {"idle_fraction", nullptr}};
  return {{"steal_fraction", shares->steal}, {"idle_fraction", shares->idle}};
}

// " (the host took 21.3 % of the CPU time: steal)" where it took any, for the text reports.
std::string steal_note(const std::optional<CpuShares>& shares) {
  if (!shares || shares->steal < kStealWorthNoting) return "";
  return fmt::format(" (the host took {:.1f} % of the CPU time: steal)", 100.0 * shares->steal);
}

// What both benchmarks report of `steps` timed steps (wall seconds) on `threads` threads: the
// rate, the neighbour list's statistics, the heap memory, the machine's CPU time and the phases.
json bench_report(const Simulation& sim, int steps, int threads, double wall, const std::optional<CpuShares>& cpu) {
  const double n = static_cast<double>(sim.particles.size());
  const double bytes = static_cast<double>(sim.particles.bytes() + sim.neighbors.bytes() + sim.scratch.bytes() +
                                           sim.bonds.bytes());
  std::size_t body_particles = 0;  // (the projectile's, rigid: numbered after the fabric)
  for (const RigidBody& b : sim.bodies) body_particles += b.count;
  return {{"ns_per_particle_step", wall * 1e9 / (n * steps)},
          {"particles", sim.particles.size()},
          {"projectile_particles", body_particles},
          {"steps", steps},
          {"threads", threads},
          {"cpus", started_cpus()},
          {"wall_seconds", wall},
          {"neighbor_list_builds", sim.neighbors.builds()},
          {"listed_pairs_per_particle", static_cast<double>(sim.neighbors.pairs()) / n},
          // each pair in both particles' counts
          {"overlapping_pairs_per_particle", static_cast<double>(2 * sim.scratch.touching_pairs()) / n},
          {"longest_row", sim.neighbors.longest_row()},
          // rows scanned apart at the last build (NeighborList::scan_wide_apart)
          {"wide_rows", sim.neighbors.wide_rows()},
          {"bytes_per_particle", bytes / n},
          {"huge_pages", huge_pages_report()},
          {"cpu_time", cpu_time_report(cpu)},
          {"thread_shares", thread_shares_report(sim)},
          {"phase_ns_per_particle_step", phase_profile(sim, steps)}};
}

void print_phases(const json& report) {
  const json& phases = report["phase_ns_per_particle_step"];
  for (auto it = phases.begin(); it != phases.end(); ++it) fmt::print("  {:16s} {:8.1f} ns\n", it.key(), it.value().get<double>());
}

// The fixed benchmark workload (docs/performance.md): one layer of Style 706, 7.4 cm x 7.4 cm
// (kBenchSizeCm), clamped on two edges, the FSP in contact from the first step at 300 m/s, 300 steps timed
// after 20 warm-up steps, full physics (bars, rotation, contact, EOS, damage, viscosity).
int cmd_bench(int threads, int steps, double skin_cm, double skin_steps, int layers, double size_cm, bool as_json) {
  Scenario s;
  s.name = "bench";
  s.target.width_cm = size_cm;
  s.target.span_cm = size_cm;
  s.fabric.layers = layers;
  s.projectile.standoff_cm = 0.0;
  if (skin_cm > 0) s.run.skin_cm = skin_cm;
  if (skin_steps >= 0) s.run.skin_speed_steps = skin_steps;
  s.resolve_derived();
  if (threads > 0) omp_set_num_threads(threads);
  const int nt = threads > 0 ? threads : omp_get_max_threads();
  Simulation sim(s);
  run_steps(sim, 20);
  sim.reset_phase_times();
  const auto ticks0 = read_cpu_ticks();
  const auto t0 = std::chrono::steady_clock::now();
  run_steps(sim, steps);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto cpu = cpu_shares(ticks0, read_cpu_ticks());
  json j = bench_report(sim, steps, nt, wall, cpu);
  j["size_cm"] = size_cm;
  j["layers"] = layers;
  j["workload"] = fmt::format(
      "style706, {} layer(s), {}x{} cm clamped on two edges, fsp_22 (chisel FSP) at 300 m/s in contact, full physics",
      layers, size_cm, size_cm);
  if (as_json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  fmt::print("bench: {} particles x {} steps on {} threads: {:.1f} ns per particle-step ({:.2f} s){}\n",
             sim.particles.size(), steps, nt, j["ns_per_particle_step"].get<double>(), wall, steal_note(cpu));
  print_phases(j);
  return 0;
}

// Real steps of a real run: `steps` steps from RUN_DIR/checkpoint.bin after 5 untimed ones (the
// restored arrays' first touch, the neighbour list rebuilt by the restore), `repeat` times, each
// from a fresh restore, so that every repeat times the same steps. Reports the fastest repeat
// (the machine's noise only ever adds time) and all of them.
int cmd_bench_checkpoint(const std::string& run_dir, int threads, int steps, int repeat, double skin_cm, double skin_steps,
                         bool as_json) {
  constexpr int warm_up = 5;
  json runs = json::array(), steals = json::array();
  json best;
  std::optional<CpuShares> best_cpu;
  double best_ns = 0;
  for (int k = 0; k < repeat; ++k) {
    CheckpointedSimulation c = load_checkpoint(run_dir, threads);
    Simulation& sim = *c.simulation;
    // (a performance knob only: the results do not depend on the list; from the next build on)
    if (skin_steps >= 0) sim.params.skin_speed_steps = skin_steps;
    if (skin_cm > 0) sim.params.skin = sim.neighbors.skin = skin_cm;
    const double t_start = sim.time();
    run_steps(sim, warm_up);
    sim.reset_phase_times();
    const auto ticks0 = read_cpu_ticks();
    const auto t0 = std::chrono::steady_clock::now();
    run_steps(sim, steps);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto cpu = cpu_shares(ticks0, read_cpu_ticks());
    const double ns = wall * 1e9 / (static_cast<double>(sim.particles.size()) * steps);
    runs.push_back(ns);
    steals.push_back(cpu ? json(cpu->steal) : json(nullptr));
    if (k == 0 || ns < best_ns) {
      best_ns = ns;
      best_cpu = cpu;
      best = bench_report(sim, steps, c.threads, wall, cpu);
      best["workload"] = fmt::format("checkpoint of {} ({}), steps from t = {:.4g} us", c.scenario.name, run_dir, t_start);
      best["start_time_us"] = t_start;
    }
  }
  best["repeats_ns_per_particle_step"] = runs;
  best["repeats_steal_fraction"] = steals;
  if (as_json) {
    std::cout << best.dump(2) << "\n";
    return 0;
  }
  fmt::print("bench: {}\n  {} particles x {} steps on {} threads: {:.1f} ns per particle-step (fastest of {}:",
             best["workload"].get<std::string>(), best["particles"].get<std::size_t>(), steps,
             best["threads"].get<int>(), best_ns, repeat);
  for (const auto& r : runs) fmt::print(" {:.1f}", r.get<double>());
  fmt::print("){}\n", steal_note(best_cpu));
  print_phases(best);
  return 0;
}
}  // namespace

// The side of the benchmark's patch: 7.4 cm gives 165,557 particles, the size of the LAMMPS peer
// sheet that bench/compare_lammps.sh compares weft with (bench/lammps_sheet.in, 164,857 atoms), and
// of the full FSP case (157,085). A smaller patch flatters the per-particle figure: a third of a
// 2.5 cm patch's 26,957 particles are the projectile's, which cost little (docs/performance.md).
constexpr double kBenchSizeCm = 7.4;

Registered register_bench(CLI::App& app) {
  auto* c = app.add_subcommand("bench", "time the fixed benchmark workload");
  struct Opts {
    int threads = 0, steps = 300;
    double skin = 0, skin_steps = -1, size = kBenchSizeCm;
    int layers = 1, repeat = 1;
    bool json = false;
    std::string checkpoint;
  };
  auto o = std::make_shared<Opts>();
  c->add_option("--threads", o->threads, "OpenMP threads (0 = all)")->check(thread_count(0));
  c->add_option("--steps", o->steps, "timed steps")->check(CLI::Range(1, 1000000));
  c->add_option("--skin-cm", o->skin, "Verlet skin (default: the scenario's; with --checkpoint, from its first build)")
      ->check(CLI::Range(0.0, 0.1));
  c->add_option("--skin-speed-steps", o->skin_steps,
                "the neighbour list's horizon in time steps (default: the scenario's; with --checkpoint, from its first build)")
      ->check(CLI::Range(0.0, 1000.0));
  c->add_option("--layers", o->layers, "fabric layers (default 1)")->check(CLI::Range(1, 64));
  c->add_option("--size-cm", o->size, fmt::format("side of the square patch in cm (default {})", kBenchSizeCm))->check(CLI::Range(1.0, 30.0));
  c->add_flag("--json", o->json, "JSON output");
  auto* ck = c->add_option("--checkpoint", o->checkpoint,
                           "instead of the fixed workload, time real steps from RUN_DIR/checkpoint.bin "
                           "(threads default to the checkpointed run's)");
  auto* rep = c->add_option("--repeat", o->repeat, "with --checkpoint: time the same steps this many times, report the fastest")
                  ->check(CLI::Range(1, 100));
  rep->needs(ck);
  for (const char* fixed_only : {"--layers", "--size-cm"}) ck->excludes(fixed_only);
  return {c, [=] {
            if (!o->checkpoint.empty()) return cmd_bench_checkpoint(o->checkpoint, o->threads, o->steps, o->repeat, o->skin, o->skin_steps, o->json);
            return cmd_bench(o->threads, o->steps, o->skin, o->skin_steps, o->layers, o->size, o->json);
          }};
}

}  // namespace weft::cli
