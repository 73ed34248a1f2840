// weft resume: continue a run from its last checkpoint (interface.md).
#include <fmt/format.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "driver/run.hpp"
#include "io/checkpoint.hpp"
#include "io/scenario.hpp"

namespace weft::cli {

namespace {
// A run continues the scenario stored in its checkpoint; RUN_DIR/scenario.resolved.toml is only a
// record of it. Refuse an edited record (a changed value would otherwise be silently ignored, and
// then overwritten when the resumed run ends). The end time is left out: --end-time-us sets it, and
// the record holds the latest one.
void refuse_edited_scenario(const std::string& dir) {
  const std::string record = dir + "/scenario.resolved.toml", checkpoint = dir + "/checkpoint.bin";
  if (!std::filesystem::exists(record) || !std::filesystem::exists(checkpoint)) return;  // resume_run says what is missing
  std::ifstream in(record);
  std::stringstream text;
  text << in.rdbuf();
  const ScenarioDifference d =
      resolved_difference(text.str(), record, read_checkpoint_scenario(checkpoint), checkpoint, {"run.end_time_us"});
  if (d.key.empty()) return;
  throw InputError(fmt::format("{}: {} is {} here but {} in the checkpoint; weft resume continues the checkpointed "
                               "scenario and takes no edits (restore the value, or run the edited scenario with weft "
                               "run{})",
                               record, d.key, d.first, d.second,
                               d.key == "run.threads" ? "; --threads sets the threads of a resumed run" : ""));
}
}  // namespace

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
            refuse_edited_scenario(o->dir);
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
