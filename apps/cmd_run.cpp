// weft run: see interface.md.
#include <fmt/format.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "driver/run.hpp"
#include "io/render.hpp"
#include "io/scenario.hpp"
#include <unistd.h>

namespace weft::cli {

using nlohmann::json;

namespace {
int cmd_run(const std::string& path, const std::string& out, int threads, const std::vector<std::string>& sets,
            bool quiet, bool as_json) {
  const Scenario s = scenario_from_file(path, sets);
  RunOptions opt;
  opt.out_dir = out.empty() ? "runs/" + s.name : out;
  opt.threads = threads;
  opt.quiet = quiet;
  opt.progress_tty = isatty(STDERR_FILENO) != 0;
  const json summary = run_scenario(s, opt);
  try {  // velocity.png and energy.png: a few milliseconds (docs/visualisation.md)
    plot_history(opt.out_dir);
  } catch (const std::exception& e) {
    fmt::print(stderr, "weft: warning: the history plots were not written: {}\n", e.what());
  }
  if (as_json) {
    std::cout << summary.dump(2) << "\n";
  } else {
    print_run_result(summary, opt.out_dir);
  }
  return 0;
}
}  // namespace

Registered register_run(CLI::App& app) {
  auto* c = app.add_subcommand("run", "run a scenario");
  struct Opts { std::string path, out; int threads = 0; std::vector<std::string> sets; bool quiet = false, json = false; };
  auto o = std::make_shared<Opts>();
  c->add_option("scenario", o->path, "scenario TOML file")->required();
  c->add_option("--out", o->out, "output folder (default runs/<scenario name>)");
  c->add_option("--threads", o->threads, "OpenMP threads (0 = scenario's or all cores)")->check(thread_count(0));
  c->add_option("--set", o->sets, "override a scenario value, table.key=value")->take_all();
  c->add_flag("--quiet", o->quiet, "no progress on stderr");
  c->add_flag("--json", o->json, "print the summary as JSON");
  return {c, [=] { return cmd_run(o->path, o->out, o->threads, o->sets, o->quiet, o->json); }};
}

}  // namespace weft::cli
