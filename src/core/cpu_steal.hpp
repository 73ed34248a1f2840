#pragma once
// How much of the machine's CPU time went elsewhere while weft ran: the hypervisor's "steal"
// (time a virtual CPU was ready but the host ran something else), from the kernel's /proc/stat.
// On a shared VM it can take a large part of the CPU time during a timing, so `weft bench` and
// `weft run` report it next to their ns per particle-step: a timing taken with a large steal
// share measures the host, not weft (and one with none can still be slowed by the host in ways a
// guest cannot see; docs/performance.md, "Reading a timing on the shared VM").
#include <optional>
#include <string_view>

namespace weft {

// The aggregate "cpu" line of /proc/stat, in the kernel's clock ticks (USER_HZ), summed over all
// CPUs of the machine: busy (user, nice, system, irq, softirq; guest time is already inside
// user), idle (idle and iowait) and steal.
struct CpuTicks {
  unsigned long long busy = 0, idle = 0, steal = 0;
  unsigned long long total() const { return busy + idle + steal; }
};

// The "cpu " line of a /proc/stat text; nothing where the text has no such line or it has fewer
// than the eight fields of a kernel that counts steal (2.6.11 and later).
std::optional<CpuTicks> parse_proc_stat(std::string_view text);

// The machine's ticks now; nothing where /proc/stat cannot be read (not Linux).
std::optional<CpuTicks> read_cpu_ticks();

// What happened between two readings, as fractions of all the CPUs' ticks in between.
struct CpuShares {
  double steal = 0, idle = 0;
};
// Nothing where either reading is missing or no tick passed between them (an interval shorter
// than a tick, 10 ms on most kernels).
std::optional<CpuShares> cpu_shares(const std::optional<CpuTicks>& before, const std::optional<CpuTicks>& after);

// The steal share from which the text reports of `weft bench` and `weft run` mention it.
inline constexpr double kStealWorthNoting = 0.005;

}  // namespace weft
