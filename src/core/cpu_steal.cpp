#include "core/cpu_steal.hpp"

#include <array>
#include <charconv>
#include <algorithm>
#include <fstream>
#include <string>

namespace weft {

std::optional<CpuTicks> parse_proc_stat(std::string_view text) {
  // the aggregate line comes first in practice, but look for it anywhere: "cpu" then blanks
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    const std::string_view line = text.substr(at, end - at);
    at = end + 1;
    if (line.size() < 4 || line.substr(0, 4) != "cpu ") continue;
    // user nice system idle iowait irq softirq steal [guest guest_nice]
    std::array<unsigned long long, 8> f{};
    std::size_t pos = 3, count = 0;
    while (count < f.size()) {
      while (pos < line.size() && line[pos] == ' ') ++pos;
      if (pos >= line.size()) break;
      const auto [ptr, ec] = std::from_chars(line.data() + pos, line.data() + line.size(), f[count]);
      if (ec != std::errc{}) return std::nullopt;
      pos = static_cast<std::size_t>(ptr - line.data());
      ++count;
    }
    if (count < f.size()) return std::nullopt;
    CpuTicks t;
    t.busy = f[0] + f[1] + f[2] + f[5] + f[6];
    t.idle = f[3] + f[4];
    t.steal = f[7];
    return t;
  }
  return std::nullopt;
}

std::optional<CpuTicks> read_cpu_ticks() {
  std::ifstream in("/proc/stat");
  if (!in) return std::nullopt;
  std::string line;
  if (!std::getline(in, line)) return std::nullopt;  // (the aggregate line is the first)
  return parse_proc_stat(line);
}

std::optional<CpuShares> cpu_shares(const std::optional<CpuTicks>& before, const std::optional<CpuTicks>& after) {
  if (!before || !after || after->total() <= before->total()) return std::nullopt;
  // (counters only grow; a reading that went back, a CPU taken offline, gives nothing)
  if (after->steal < before->steal || after->idle < before->idle || after->busy < before->busy) return std::nullopt;
  const double all = static_cast<double>(after->total() - before->total());
  return CpuShares{static_cast<double>(after->steal - before->steal) / all,
                   static_cast<double>(after->idle - before->idle) / all};
}

}  // namespace weft
