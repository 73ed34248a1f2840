// The human-readable result of `weft run` and `weft resume` (both print the same).
#include <fmt/format.h>

#include "commands.hpp"
#include "core/cpu_steal.hpp"

namespace weft::cli {

void print_run_result(const nlohmann::json& summary, const std::string& out_dir) {
  const std::string outcome = summary["outcome"].get<std::string>();
  fmt::print("{}: {} at {:.1f} m/s -> residual {:.1f} m/s ({})\n", summary["scenario"].get<std::string>(), outcome,
             summary["impact_velocity_m_s"].get<double>(), summary["residual_velocity_m_s"].get<double>(),
             summary["outcome_reason"].get<std::string>());
  fmt::print("  {} particles, {} steps, {:.1f} s wall, {:.1f} ns per particle-step, energy error {:.3g}\n",
             summary["particles"].get<long>(), summary["steps"].get<long>(), summary["wall_seconds"].get<double>(),
             summary["ns_per_particle_step"].get<double>(), summary["energy_j"]["relative_error"].get<double>());
  // (a timing taken while the host ran something else on these CPUs measures the host too)
  if (summary.contains("cpu_steal_fraction") && summary["cpu_steal_fraction"].is_number() &&
      summary["cpu_steal_fraction"].get<double>() >= kStealWorthNoting)
    fmt::print("  the host took {:.1f} % of the machine's CPU time over the run (steal)\n",
               100.0 * summary["cpu_steal_fraction"].get<double>());
  fmt::print("  outputs in {}/\n", out_dir);
  if (outcome == "in_contact_at_end") {
    if (summary.contains("checkpoints"))
      fmt::print("  undecided at the end time: the residual is an upper bound; carry the run on with\n"
                 "  weft resume {} --end-time-us T\n", out_dir);
    else
      fmt::print("  undecided at the end time: the residual is an upper bound; rerun with a later run.end_time_us\n"
                 "  (with output.checkpoint_interval_us > 0 a run can be carried on by weft resume --end-time-us)\n");
  }
}

}  // namespace weft::cli
