#include "driver/run.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "core/build_info.hpp"
#include "core/cpu_affinity.hpp"
#include "core/cpu_steal.hpp"
#include "core/units.hpp"
#include "io/checkpoint.hpp"
#include "io/output_files.hpp"
#include "io/scenario.hpp"
#include "io/vtk_writer.hpp"
#include "solver/simulation.hpp"
#include "solver/stop_rule.hpp"

namespace weft {

namespace {
using clock_type = std::chrono::steady_clock;

// The driver's own state: everything besides the simulation that decides what happens next.
struct RunState {
  std::string history;
  EnergyLedger e0;
  double E0 = 0, v_impact = 0, next_history = 0, next_checkpoint = 0;
  double max_energy_error = 0, wall_before = 0;
  std::string outcome = "in_contact_at_end", decided_by = "end time reached";
  int threads = 1;
  StopRuleState stop;
  std::string decision;  // the deciding clause and what it tested (StopRule::evidence), as JSON text
};

std::string history_header() {
  return "time_us,projectile_velocity_m_s,projectile_depth_cm,time_step_us,projectile_kinetic_j,"
         "projectile_rotational_j,target_kinetic_j,target_rotational_j,bar_strain_j,rotational_strain_j,"
         "internal_j,dissipated_damage_j,dissipated_viscous_j,dissipated_friction_j,total_j,failed_particles,"
         "projectile_contacts\n";
}

std::string history_row(const Simulation& sim, const EnergyLedger& e) {
  const double J = units::energy_to_joule;
  return fmt::format("{:.6g},{:.6g},{:.6g},{:.6g},{:.8g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.8g},{},{}\n",
                     sim.time(), sim.projectile_axial_velocity() * units::cm_us_to_m_s, sim.projectile_nose_depth(),
                     sim.dt(), e.projectile_kinetic * J, e.projectile_rotational * J, e.target_kinetic * J,
                     e.target_rotational * J, e.bar_strain * J, e.rotational_strain * J, e.internal * J,
                     e.dissipated_damage * J, e.dissipated_viscous * J, e.dissipated_friction * J, e.total() * J,
                     sim.failed_particles(), sim.projectile_in_contact() ? 1 : 0);
}

void put_ledger(BinaryWriter& w, const EnergyLedger& e) { w.put(e); }

// What a snapshot shows of the simulation (the writer takes the state, not the Simulation).
SnapshotView snapshot_of(const Simulation& sim) { return {sim.particles, sim.bonds, sim.time()}; }

void write_checkpoint(const std::string& path, const Scenario& s, Simulation& sim, const RunState& st, double wall) {
  BinaryWriter w;
  w.put(checkpoint_magic);
  w.put_str(resolved_toml(s));
  w.put_str(s.source);
  w.put_str(st.history);
  put_ledger(w, st.e0);
  for (double v : {st.E0, st.v_impact, st.next_history, st.next_checkpoint, st.max_energy_error, wall}) w.put(v);
  w.put_str(st.outcome);
  w.put_str(st.decided_by);
  w.put(st.threads);
  w.put(st.stop);
  w.put_str(st.decision);
  w.put(sim.counters());
  sim.particles.for_each_field([&](auto& v) { w.put_vec(v); });
  w.put<std::uint64_t>(sim.bodies.size());
  for (const auto& b : sim.bodies) {
    for (const Vec3& v : {b.position, b.velocity, b.angular_momentum, b.force, b.torque}) w.put(v);
    w.put(b.orientation);
  }
  write_file_atomic(path, w.sealed(sizeof checkpoint_magic));  // the payload's checksum appended
}

// What the summary reports of this process's pass through the step loop, besides the simulation
// and the driver's state.
struct LoopRecord {
  double wall = 0;                // s: the run's wall time, a resumed run's earlier part included
  std::optional<CpuShares> cpu;   // the machine's CPU time over this process's run (cpu_steal.hpp)
  long steps = 0;                 // this process's steps (its phase times count these)
  long steps_continued = 0;       // of those, the steps that ended continued (Simulation::StepEnd)
  nlohmann::json snapshots, checkpoints;  // what was written of each (null: none are taken)
};

// One process's pass through the step loop (a run, or the rest of a resumed one), with what it
// keeps besides the simulation and the driver's state: the snapshot series, the stop rule, the
// checkpoints it wrote and the progress line.
class StepLoop {
 public:
  StepLoop(const Scenario& s, const RunOptions& opt, Simulation& sim, RunState& st, bool resumed)
      : s_(s),
        opt_(opt),
        sim_(sim),
        st_(st),
        snapshots_(opt.out_dir.empty() ? "" : opt.out_dir + "/" + snapshot_folder, s.output.snapshot_interval_us,
                   resumed ? sim.time() : -1.0),
        // The nose has passed the stack once it is its thickness plus the standoff past its start.
        stop_rule_(sim.weave.top_z - sim.weave.bottom_z + s.projectile.standoff_cm),
        checkpoints_(!opt.out_dir.empty() && s.output.checkpoint_interval_us > 0) {
    if (!resumed) snapshots_.maybe_write(snapshot_of(sim));  // t = 0, then every interval (docs/visualisation.md)
    stop_rule_.state = st.stop;
    v_last_ = sim.projectile_axial_velocity();
  }

  // Steps to the end time, or to a decided outcome where the run stops there. Returns why the run
  // failed ("" where it did not).
  std::string run() {
    try {
      while (sim_.time() < s_.run.end_time_us) {
        const bool observed = step();
        if (finishing_) break;  // (the step after a stop that a step not ended observed found)
        const double v = sim_.projectile_axial_velocity();
        if (sim_.time() >= st_.next_history - 1e-12 || sim_.time() >= s_.run.end_time_us) record_history();
        const Next next = apply_stop_rules(v, observed);
        if (next == Next::stop) break;
        if (next == Next::one_more_step) {
          finishing_ = true;
          continue;
        }
        snapshots_.maybe_write(snapshot_of(sim_));
        write_checkpoint_if_due();
        report_progress(v);
      }
    } catch (const RunFailure& e) {
      return e.what();
    }
    return "";
  }

  // After the loop: the last snapshot, and what the summary reports of the loop.
  LoopRecord finish() {
    if (!opt_.quiet && opt_.progress_tty) fmt::print(stderr, "\n");
    snapshots_.finish(snapshot_of(sim_));
    LoopRecord r;
    r.wall = wall_now();
    r.steps_continued = steps_continued_;
    if (snapshots_.active()) r.snapshots = snapshots_.summary();
    if (checkpoints_) r.checkpoints = {{"written", checkpoint_count_}, {"seconds", checkpoint_seconds_}};
    return r;
  }

  // The outcome of a run that reached its end time undecided, from its state there (model.md
  // "Residual velocity"); v: the projectile's axial velocity at the end.
  void decide_at_end(double v, bool failed) {
    if (!failed && st_.outcome == "in_contact_at_end") {
      if (v <= 0) {
        st_.outcome = "stopped";
        st_.decision = stop_rule_.evidence(sim_, "stopped").dump();
      } else if (stop_rule_.perforated_at_end(sim_)) {
        st_.outcome = "perforated";
        st_.decided_by = "at the end time: " + stop_rule_.perforation_reason();
        st_.decision = stop_rule_.evidence(sim_, "perforated_at_end").dump();
      } else {
        st_.decision = stop_rule_.evidence(sim_, "end_time").dump();
      }
    }
    st_.stop = stop_rule_.state;
  }

 private:
  // What the loop does after the stop rules: go on with this step's outputs, take one more step
  // (which ends observed) and stop, or stop now.
  enum class Next { go_on, one_more_step, stop };

  double wall_now() const { return st_.wall_before + std::chrono::duration<double>(clock_type::now() - t_start_).count(); }

  // Whether anything reads the particles after the coming step (Simulation::StepEnd): a history
  // row, a snapshot, a checkpoint, the end, the stop rule's look at the fabric ahead, or a stop.
  // A stop is decided by the velocity after the step, so steps end observed once the last step's
  // change of velocity, eight times over, would reach zero (a stop found after a step that did
  // not end observed takes one more step, which does: finishing_).
  bool observed_after(double t_next, double v_now) const {
    if (!opt_.fuse_steps || opt_.before_step || finishing_) return true;
    if (t_next >= s_.run.end_time_us || t_next >= st_.next_history - 1e-12 || snapshots_.due(t_next)) return true;
    if (checkpoints_ && t_next >= st_.next_checkpoint - 1e-12) return true;
    if (stop_rule_.wants_look(t_next)) return true;
    if (!s_.run.stop_when_decided) return false;
    return v_now + 8.0 * std::min(0.0, v_now - v_last_) <= 0;
  }

  // One step, and the check after every step: a non-finite state or a kinetic energy above the
  // total (energy created from nothing) stops the run with a diagnosis. Returns whether the step
  // ended observed.
  bool step() {
    if (opt_.before_step) opt_.before_step(sim_);
    const double v_now = sim_.projectile_axial_velocity();
    const bool observed = observed_after(sim_.time() + sim_.dt(), v_now);
    v_last_ = v_now;
    sim_.step(observed ? Simulation::StepEnd::observed : Simulation::StepEnd::continues);
    steps_continued_ += observed ? 0 : 1;
    if (!sim_.state_finite()) sim_.check_state();
    const double kinetic = sim_.translational_kinetic();
    if (kinetic > (1.0 + s_.run.energy_tolerance) * st_.E0 || !std::isfinite(kinetic))
      throw RunFailure(fmt::format("kinetic energy {:.4g} J exceeds the initial total {:.4g} J by more than the "
                                   "tolerance at t = {:.4f} us (step {}): the run is unstable; reduce run.time_step_safety",
                                   kinetic * units::energy_to_joule, st_.E0 * units::energy_to_joule, sim_.time(),
                                   sim_.steps()));
    return observed;
  }

  // A history row, and the energy check at each: a total that grew by more than the tolerance
  // stops the run with a diagnosis.
  void record_history() {
    st_.next_history += s_.output.history_interval_us;
    const EnergyLedger e = sim_.energy();
    st_.history += history_row(sim_, e);
    sim_.check_state();
    const double err = (e.total() - st_.E0) / st_.E0;
    st_.max_energy_error = std::max(st_.max_energy_error, std::abs(err));
    if (!std::isfinite(e.total()) || err > s_.run.energy_tolerance)
      throw RunFailure(fmt::format("total energy grew by {:.2f} % (tolerance {:.2f} %) at t = {:.4f} us: the run is "
                                   "unstable; reduce run.time_step_safety",
                                   100 * err, 100 * s_.run.energy_tolerance, sim_.time()));
  }

  // The stop rules after a step (model.md "Residual velocity"): the projectile stopped (v <= 0), or
  // perforated, which the stop rule looks for only after a step that ended observed. A stop found
  // after a step that did not end observed is finished by one more step, which does.
  Next apply_stop_rules(double v, bool observed) {
    if (v <= 0) {
      st_.outcome = "stopped";
      st_.decided_by = fmt::format("projectile stopped at t = {:.3f} us", sim_.time());
      st_.decision = stop_rule_.evidence(sim_, "stopped").dump();
      if (s_.run.stop_when_decided) return sim_.drift_pending() ? Next::one_more_step : Next::stop;
    }
    if (stop_rule_.after_step(sim_, observed) && st_.outcome == "in_contact_at_end") {
      st_.outcome = "perforated";
      st_.decided_by = stop_rule_.perforation_reason();
      st_.decision = stop_rule_.evidence(sim_, "perforated").dump();
      if (s_.run.stop_when_decided) return Next::stop;
    }
    st_.stop = stop_rule_.state;
    return Next::go_on;
  }

  void write_checkpoint_if_due() {
    if (!checkpoints_ || sim_.time() < st_.next_checkpoint - 1e-12) return;
    const auto c0 = clock_type::now();
    st_.next_checkpoint += s_.output.checkpoint_interval_us;
    write_checkpoint(opt_.out_dir + "/checkpoint.bin", s_, sim_, st_, wall_now());
    ++checkpoint_count_;
    checkpoint_seconds_ += std::chrono::duration<double>(clock_type::now() - c0).count();
  }

  // The progress line on stderr (a terminal's rewritten in place), at most every half second on a
  // terminal and every five seconds otherwise.
  void report_progress(double v) {
    if (opt_.quiet || clock_type::now() - last_progress_ <= progress_every_) return;
    last_progress_ = clock_type::now();
    const double el = wall_now();
    const double eta = el / std::max(sim_.time(), 1e-9) * (s_.run.end_time_us - sim_.time());
    fmt::print(stderr, "{}t = {:8.3f} us  v = {:7.2f} m/s  dt = {:.3e} us  steps {}  ETA {:.0f} s{}",
               opt_.progress_tty ? "\r" : "", sim_.time(), v * units::cm_us_to_m_s, sim_.dt(), sim_.steps(), eta,
               opt_.progress_tty ? "   " : "\n");
  }

  const Scenario& s_;
  const RunOptions& opt_;
  Simulation& sim_;
  RunState& st_;
  const clock_type::time_point t_start_ = clock_type::now();
  SnapshotSeries snapshots_;
  StopRule stop_rule_;
  const bool checkpoints_;
  int checkpoint_count_ = 0;  // written by this process (a resumed run counts its own)
  double checkpoint_seconds_ = 0;
  clock_type::time_point last_progress_ = clock_type::now();
  const clock_type::duration progress_every_ = std::chrono::milliseconds(opt_.progress_tty ? 500 : 5000);
  double v_last_ = 0;  // the projectile's axial velocity before the last step
  long steps_continued_ = 0;
  bool finishing_ = false;
};

// The energy ledger's part of the summary: the initial and final totals, where the energy went,
// and the balance's error at the end and at its worst (docs/outputs.md).
nlohmann::json energy_summary(const RunState& st, const EnergyLedger& e) {
  const double J = units::energy_to_joule;
  const EnergyLedger& e0 = st.e0;
  const double E0 = st.E0, final_total = e.total();
  return {
      {"initial_total", E0 * J},
      {"final_total", final_total * J},
      {"projectile_kinetic_initial", e0.projectile_kinetic * J},
      {"projectile_kinetic_final", e.projectile_kinetic * J},
      {"projectile_rotational_final", e.projectile_rotational * J},
      {"target_kinetic", (e.target_kinetic + e.target_rotational) * J},
      {"target_translational", e.target_kinetic * J},
      {"target_rotational", e.target_rotational * J},
      {"strain", e.strain() * J},
      {"bar_strain", e.bar_strain * J},
      {"rotational_strain", e.rotational_strain * J},
      {"internal", e.internal * J},
      {"dissipated", e.dissipated() * J},
      {"dissipated_damage", e.dissipated_damage * J},
      {"dissipated_viscous", e.dissipated_viscous * J},
      {"dissipated_friction", e.dissipated_friction * J},
      {"relative_error", std::abs(final_total - E0) / E0},
      {"max_relative_error", std::max(st.max_energy_error, std::abs(final_total - E0) / E0)},
  };
}

// summary.json (docs/outputs.md): the outcome and residual velocity, the model's size, the cost,
// and the energy ledger. e and v: the energy and the projectile's axial velocity at the end;
// failure: why the run failed ("" where it did not).
nlohmann::json summarize(const Scenario& s, const Simulation& sim, const RunState& st, const LoopRecord& loop,
                         const EnergyLedger& e, double v, const std::string& failure) {
  const double vr = st.outcome == "stopped" ? 0.0 : std::max(0.0, v);
  nlohmann::json out;
  out["scenario"] = s.name;
  add_build_info(out);  // weft_version, weft_commit, build_type, build_flags, compiler
  out["complete"] = failure.empty();
  if (!failure.empty()) out["failure"] = failure;
  out["impact_velocity_m_s"] = st.v_impact * units::cm_us_to_m_s;
  out["residual_velocity_m_s"] = vr * units::cm_us_to_m_s;
  out["projectile_axial_velocity_end_m_s"] = v * units::cm_us_to_m_s;
  out["outcome"] = failure.empty() ? st.outcome : "incomplete";
  out["outcome_reason"] = failure.empty() ? st.decided_by : failure;
  // the clause that decided the outcome and the quantities it tested (docs/outputs.md)
  if (failure.empty() && !st.decision.empty()) out["outcome_decision"] = nlohmann::json::parse(st.decision);
  out["projectile_mass_g"] = sim.bodies[0].mass;
  out["layers"] = s.fabric.layers;
  out["physical_layers"] = s.fabric.layers * s.fabric.multilayer_as_one;
  // Physical layers the modelled stack stands for (fabric.layers modelled layers of
  // fabric.multilayer_as_one physical layers each, section 5.7.3).
  out["modelled_physical_layers"] = s.fabric.layers * s.fabric.multilayer_as_one;
  out["projectile_inertia_g_cm2"] = {sim.bodies[0].inertia.x, sim.bodies[0].inertia.y, sim.bodies[0].inertia.z};
  out["projectile_spin_rad_s"] = norm(sim.bodies[0].angular_velocity_world()) * 1e6;
  out["yarn_scale"] = s.fabric.yarn_scale;
  out["target_areal_density_g_cm2"] = sim.geometry.areal_density * s.fabric.layers;
  out["particles"] = sim.particles.size();
  out["projectile_particles"] = sim.bodies[0].count;
  out["fixed_particles"] = sim.weave.fixed;
  out["gripped_particles"] = sim.gripped_particles();  // (target.clamp = "friction": the band, free and gripped)
  out["bars"] = sim.bonds.bars();
  out["steps"] = sim.steps();
  // (this process's steps that ended with the next one's first half kick and drift done:
  // Simulation::StepEnd::continues)
  out["steps_continued"] = loop.steps_continued;
  out["end_time_us"] = sim.time();
  out["time_step_us"] = sim.steps() > 0 ? sim.time() / sim.steps() : sim.dt();
  out["wall_seconds"] = loop.wall;
  out["threads"] = st.threads;
  out["cpus"] = started_cpus();  // where its threads may run (cpu_affinity.hpp)
  // what the host took of the machine's CPU time over this process's run (cpu_steal.hpp)
  out["cpu_steal_fraction"] = loop.cpu ? nlohmann::json(loop.cpu->steal) : nlohmann::json(nullptr);
  out["thread_shares"] = thread_shares_report(sim);  // how the loops ended up cut (thread_split.hpp)
  out["ns_per_particle_step"] =
      sim.steps() > 0 ? loop.wall * 1e9 / (static_cast<double>(sim.particles.size()) * sim.steps()) : 0.0;
  out["phase_ns_per_particle_step"] = phase_profile(sim, loop.steps);  // this process's steps
  if (!loop.snapshots.is_null()) out["snapshots"] = loop.snapshots;
  if (!loop.checkpoints.is_null()) out["checkpoints"] = loop.checkpoints;
  out["neighbor_list_builds"] = sim.neighbors.builds();
  out["failed_particles"] = sim.failed_particles();
  // Peak temperature over all particles, and over the intact ones (damage < 1): failed debris goes on
  // taking friction and viscous heat after it has failed, so the first can be that of debris.
  double t_max = 0, t_max_intact = 0;
  for (std::size_t i = 0; i < sim.particles.size(); ++i) {
    t_max = std::max(t_max, sim.particles.temperature[i]);
    if (sim.particles.damage[i] < 1.0) t_max_intact = std::max(t_max_intact, sim.particles.temperature[i]);
  }
  out["max_temperature_k"] = t_max;
  out["max_temperature_intact_k"] = t_max_intact;
  out["energy_j"] = energy_summary(st, e);
  return out;
}

// Runs the step loop from the simulation's state (resumed: a checkpoint's), decides the outcome,
// and writes the outputs: summary.json, history.csv, scenario.resolved.toml. Returns the summary;
// a failed run throws RunFailure once its outputs, marked incomplete, are written.
nlohmann::json drive(const Scenario& s, const RunOptions& opt, Simulation& sim, RunState& st, bool resumed) {
  const auto ticks_at_start = read_cpu_ticks();  // the machine's CPU time, for the steal share
  const long steps_at_start = sim.steps();  // a resumed run: its phase times count this process only
  StepLoop loop(s, opt, sim, st, resumed);
  const std::string failure = loop.run();
  LoopRecord record = loop.finish();
  record.cpu = cpu_shares(ticks_at_start, read_cpu_ticks());
  record.steps = sim.steps() - steps_at_start;
  const EnergyLedger e = sim.energy();
  const double v = sim.projectile_axial_velocity();
  loop.decide_at_end(v, !failure.empty());
  const nlohmann::json out = summarize(s, sim, st, record, e, v, failure);
  if (!opt.out_dir.empty()) {
    write_file_atomic(opt.out_dir + "/history.csv", st.history);
    write_file_atomic(opt.out_dir + "/scenario.resolved.toml", resolved_toml(s));
    write_file_atomic(opt.out_dir + "/summary.json", out.dump(2) + "\n");
  }
  if (!failure.empty()) throw RunFailure(failure);
  return out;
}

int resolve_threads(int requested, int scenario) {
  return requested > 0 ? requested : (scenario > 0 ? scenario : omp_get_num_procs());
}

void announce(const Scenario& s, const Simulation& sim, int threads) {
  const auto& g = sim.geometry;
  fmt::print(stderr,
             "weft: {} | {} particles ({} fixed, {} projectile), {} bars | l1 {:.6f} cm, l2 {:.6f} cm, h1 {:.6f} cm, "
             "h2 {:.6f} cm, particle mass {:.4e} g, E {:.4f} Mbar, eps_f0 {:.4f}, eps_f_max {:.4f} | dt {:.3e} us | "
             "{} threads\n",
             s.name, sim.particles.size(), sim.weave.fixed, sim.bodies[0].count, sim.bonds.bars(), g.l1, g.l2, g.h1, g.h2,
             g.particle_mass, sim.materials[0].youngs_modulus, sim.params.failure.eps_f0, sim.params.failure.eps_f_max,
             sim.dt(), threads);
    const Material& fm = sim.materials[0];
    fmt::print(stderr, "weft: model {} | fabric {} | yarn scale {}{} | areal density {:.5f} g/cm2, bar V0 {:.4e} cm3 | "
               "friction law {}, mu_f {:.3f}, tau {:.4g} MPa, stick mass {}\n",
               s.physics.model, fm.name, s.fabric.yarn_scale, s.fabric.yarn_scale == 1 ? " (reference geometry)" : " (coarse: lengths x k)",
               g.areal_density, g.solid_volume, s.physics.friction_law, sim.params.contact.friction.coulomb_coefficient,
               fm.friction_stress * units::mbar_to_mpa, s.physics.friction_stick_mass);
    if (sim.gripped_particles() > 0)
      fmt::print(stderr, "weft: friction clamp | {} particles held by springs of {:.4e} Mbar cm, in-plane capacity "
                 "{:.4e} Mbar cm2 each (2 mu_c p_c A: mu_c {:.3g}, p_c {:.4g} MPa)\n",
                 sim.gripped_particles(), sim.params.grip.stiffness, sim.params.grip.capacity,
                 s.target.clamp_friction_coefficient, s.target.clamp_pressure_mpa);
    if (sim.params.strength.gauge_length_cm > 0) {
      double lo = 1e300, hi = 0, sum = 0;
      std::size_t n = 0;
      for (std::size_t i = 0; i < sim.particles.size(); ++i) {
        if (sim.particles.kind[i] != static_cast<std::uint8_t>(ParticleKind::fabric)) continue;
        const double w = sim.particles.strength[i];
        lo = std::min(lo, w); hi = std::max(hi, w); sum += w; ++n;
      }
      fmt::print(stderr, "weft: strength scatter weibull (m {:.3g}, gauge length {:.5f} cm, seed {}) | failure-strain "
                 "factor mean {:.4f}, min {:.4f}, max {:.4f} over {} fabric particles\n",
                 sim.params.strength.modulus, sim.params.strength.gauge_length_cm, s.physics.strength_seed,
                 n ? sum / n : 0.0, lo, hi, n);
    }
    // the fabric's law, where it has derived values to report (the STF mixture's)
    if (const std::string eos = fm.eos.describe(); !eos.empty()) fmt::print(stderr, "weft: {}\n", eos);
}
}  // namespace

nlohmann::json phase_profile(const Simulation& sim, long steps) {
  nlohmann::json phases = nlohmann::json::object();
  const double per = static_cast<double>(sim.particles.size()) * static_cast<double>(std::max(1L, steps));
  for (int ph = 0; ph < PhaseTimes::count; ++ph) phases[PhaseTimes::names[ph]] = sim.phase_times().seconds[ph] * 1e9 / per;
  return phases;
}

nlohmann::json thread_shares_report(const Simulation& sim) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [loop, shares] : sim.thread_shares()) out[loop] = shares;
  return out;
}

bool is_timing_key(const std::string& key) {
  // neighbour-list builds count the list's history (a resumed run rebuilds it), not the physics
  return key == "wall_seconds" || key == "ns_per_particle_step" || key == "neighbor_list_builds" || key == "snapshots" ||
         key == "checkpoints" || key == "phase_ns_per_particle_step" || key == "cpus" || key == "thread_shares" ||
         key == "cpu_steal_fraction";
}

nlohmann::json run_scenario(const Scenario& s, const RunOptions& opt) {
  RunState st;
  st.threads = resolve_threads(opt.threads, s.run.threads);
  omp_set_num_threads(st.threads);
  const auto t0 = clock_type::now();
  Simulation sim(s);
  if (s.run.end_time_us < sim.dt())
    throw InputError(fmt::format("{}: run.end_time_us = {} is shorter than the stable time step ({:.3g} us)", s.source,
                                 s.run.end_time_us, sim.dt()));
  if (!opt.out_dir.empty()) {  // only now, so bad input leaves nothing behind
    make_directories(opt.out_dir);
    std::remove((opt.out_dir + "/checkpoint.bin").c_str());
  }
  st.e0 = sim.energy();
  st.E0 = st.e0.total();
  st.v_impact = sim.projectile_axial_velocity();
  st.next_history = s.output.history_interval_us;
  st.next_checkpoint = s.output.checkpoint_interval_us;
  st.history = history_header() + history_row(sim, st.e0);
  st.wall_before = std::chrono::duration<double>(clock_type::now() - t0).count();
  if (!opt.quiet) announce(s, sim, st.threads);
  return drive(s, opt, sim, st, false);
}

namespace {
// Reads RUN_DIR/checkpoint.bin: the scenario, the driver's state and the simulation, built with
// opt.threads (0 = the checkpoint's) and opt.end_time_us (0 = the checkpoint's end time).
std::unique_ptr<Simulation> read_checkpoint(const std::string& run_dir, const RunOptions& opt, Scenario& s,
                                            RunState& st) {
  const std::string path = run_dir + "/checkpoint.bin";
  BinaryReader r = open_checkpoint(path, "no checkpoint to resume (run with output.checkpoint_interval_us > 0)");
  const std::string toml = r.get_str();
  const std::string source = r.get_str();
  s = scenario_from_string(toml, path);
  s.source = source;
  st.history = r.get_str();
  st.e0 = r.get<EnergyLedger>();
  for (double* v : {&st.E0, &st.v_impact, &st.next_history, &st.next_checkpoint, &st.max_energy_error, &st.wall_before})
    *v = r.get<double>();
  st.outcome = r.get_str();
  st.decided_by = r.get_str();
  st.threads = r.get<int>();
  st.stop = r.get<StopRuleState>();
  st.decision = r.get_str();
  if (opt.threads > 0) st.threads = opt.threads;
  if (opt.end_time_us > 0) {
    if (st.outcome != "in_contact_at_end")
      throw InputError(fmt::format("{}: the run is already decided ({}); nothing to extend", path, st.outcome));
    if (!(opt.end_time_us > s.run.end_time_us))
      throw InputError(fmt::format("{}: --end-time-us {} is not later than the run's end time {} us", path,
                                   opt.end_time_us, s.run.end_time_us));
    s.run.end_time_us = opt.end_time_us;
  }
  omp_set_num_threads(st.threads);
  auto sim = std::make_unique<Simulation>(s);
  sim->restore_counters(r.get<SimulationCounters>());
  const std::size_t n = sim->particles.size();
  sim->particles.for_each_field([&](auto& v) { r.get_vec(v, n); });
  if (r.get<std::uint64_t>() != sim->bodies.size()) r.fail("rigid body count does not match the scenario");
  for (auto& b : sim->bodies) {
    for (Vec3* v : {&b.position, &b.velocity, &b.angular_momentum, &b.force, &b.torque}) *v = r.get<Vec3>();
    b.orientation = r.get<Quat>();
  }
  if (!r.at_end()) r.fail("trailing data");
  sim->after_restore();
  return sim;
}
}  // namespace

CheckpointedSimulation load_checkpoint(const std::string& run_dir, int threads) {
  RunOptions opt;
  opt.threads = threads;
  RunState st;
  CheckpointedSimulation c;
  c.simulation = read_checkpoint(run_dir, opt, c.scenario, st);
  c.threads = st.threads;
  return c;
}

nlohmann::json resume_run(const std::string& run_dir, const RunOptions& opt) {
  Scenario s;
  RunState st;
  const auto sim_ptr = read_checkpoint(run_dir, opt, s, st);
  Simulation& sim = *sim_ptr;
  if (!opt.quiet) fmt::print(stderr, "weft: resuming {} at t = {:.3f} us (step {})\n", s.name, sim.time(), sim.steps());
  RunOptions o = opt;
  o.out_dir = run_dir;
  return drive(s, o, sim, st, true);
}

}  // namespace weft
