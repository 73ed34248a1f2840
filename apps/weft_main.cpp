// weft: the command-line interface (../shared/spec/interface.md). Each subcommand lives in its own
// apps/cmd_*.cpp and registers itself here.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <stdexcept>
#include <vector>

#include "commands.hpp"
#include "core/build_info.hpp"
#include "core/input_error.hpp"
#include "huge_pages.hpp"
#include "solver/simulation.hpp"

int main(int argc, char** argv) {
  using namespace weft;
  cli::ask_for_huge_pages(argv);
  CLI::App app{"weft: yarn-level impact simulation of woven armour (hybrid particle-element model)"};
  app.set_version_flag("--version", version_line(), "print the release and the commit weft was built from");
  app.require_subcommand(1);
  // Command-line errors as one line, like every other bad input (interface.md).
  app.failure_message([](const CLI::App*, const CLI::Error& e) { return fmt::format("weft: error: {}\n", e.what()); });
  const std::vector<cli::Registered> commands = {cli::register_run(app), cli::register_fabric(app),
                                                 cli::register_bench(app), cli::register_fit(app),
                                                 cli::register_resume(app), cli::register_render(app),
                                                 cli::register_plot(app), cli::register_sweep(app),
                                                 cli::register_v50(app), cli::register_validate(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    for (const auto& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const InputError& e) {
    fmt::print(stderr, "weft: error: {}\n", e.what());
    return 2;
  } catch (const RunFailure& e) {
    fmt::print(stderr, "weft: run failed: {}\n", e.what());
    return 1;
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "weft: error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "weft: run failed: {}\n", e.what());
    return 1;
  }
  return 0;
}
