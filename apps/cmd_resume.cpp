// weft resume: continue a run from its last checkpoint (interface.md).
#include <fmt/format.h>
#include <unistd.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "solver/run.hpp"

namespace weft::cli {

Registered register_resume(CLI::App& app) {
  auto* c = app.add_subcommand("resume", "continue a run from RUN_DIR/checkpoint.bin");
  struct Opts { std::string dir; int threads = 0; double end_time_us = 0; bool quiet = false, json = false; };
  auto o = std::make_shared<Opts>();
  c->add_option("run_dir", o->dir, "the run's output folder")->required();
  c->add_option("--threads", o->threads, "OpenMP threads (default: the checkpointed run's, for identical results)")
      ->check(thread_count(0));
  c->add_option("--end-time-us", o->end_time_us, "run on to this later end time (a run still in contact at its end)")
      ->check(CLI::PositiveNumber);
  c->add_flag("--quiet", o->quiet, "no progress on stderr");
  c->add_flag("--json", o->json, "print the summary as JSON");
  return {c, [=] {
            RunOptions opt;
            opt.threads = o->threads;
            opt.end_time_us = o->end_time_us;
            opt.quiet = o->quiet;
            opt.progress_tty = isatty(STDERR_FILENO) != 0;
            const nlohmann::json summary = resume_run(o->dir, opt);
            if (o->json) std::cout << summary.dump(2) << "\n";
            else print_run_result(summary, o->dir);
            return 0;
          }};
}

}  // namespace weft::cli
