#pragma once
// Each weft subcommand registers itself on the CLI11 app from its own file (apps/cmd_*.cpp).
// register_X adds the subcommand and returns the function to run when it was chosen.
#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace weft::cli {

using Command = std::function<int()>;
struct Registered {
  CLI::App* app;
  Command run;
};

Registered register_run(CLI::App& app);
Registered register_fabric(CLI::App& app);
Registered register_bench(CLI::App& app);
Registered register_fit(CLI::App& app);
Registered register_resume(CLI::App& app);
Registered register_render(CLI::App& app);
Registered register_plot(CLI::App& app);
Registered register_sweep(CLI::App& app);
Registered register_v50(CLI::App& app);
Registered register_validate(CLI::App& app);

// --threads N: a whole number from `lowest` (0 where 0 means "all cores" or "the run's own") to
// kMaxThreads (spec/scenario.hpp), as one sentence where it is not.
CLI::Validator thread_count(int lowest);

// The result of a run (summary.json) for people: outcome, cost, where the outputs are, and what to
// do with a run still undecided at its end time (apps/run_result.cpp).
void print_run_result(const nlohmann::json& summary, const std::string& out_dir);

}  // namespace weft::cli
