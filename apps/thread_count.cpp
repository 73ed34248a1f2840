// The --threads check shared by the commands (commands.hpp).
#include <fmt/format.h>

#include <charconv>
#include <string>
#include <system_error>

#include "commands.hpp"
#include "spec/scenario.hpp"

namespace weft::cli {
CLI::Validator thread_count(int lowest) {
  return CLI::Validator(
      [lowest](std::string& text) -> std::string {
        int n = 0;
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), n);
        const bool whole = ec == std::errc() && end == text.data() + text.size();
        const std::string range =
            fmt::format("give a thread count from {}{} to {}", lowest, lowest == 0 ? " (the default)" : "", kMaxThreads);
        if (!whole) return fmt::format("'{}' is not a whole number; {}", text, range);
        if (n < lowest) return fmt::format("{} is below {}; {}", n, lowest, range);
        if (n > kMaxThreads)
          return fmt::format("{} is more than {}, the most threads weft runs with (as run.threads)", n, kMaxThreads);
        return {};
      },
      fmt::format("INT in {}..{}", lowest, kMaxThreads));
}
}  // namespace weft::cli
