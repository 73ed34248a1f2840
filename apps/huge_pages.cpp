// Large allocations of the weft executable on transparent huge pages.
//
// The step's data are some hundred arrays of a megabyte and more (one per particle field, per bar
// field, the neighbour list, the pair records), and the contact and bar loops read their far
// particle's entries anywhere in them. With 4 KiB pages the 190 MB of the full one-layer case are
// about 48,000 pages, far more than the TLB holds; with 2 MiB pages they are about a hundred.
// Debian's kernels give huge pages only to memory that asks for them
// (/sys/kernel/mm/transparent_hugepage/enabled = madvise), and glibc's malloc asks only when
// told so at start-up, by the tunable glibc.malloc.hugetlb=1 (glibc 2.35 and later): it then
// advises its heap and its large blocks as huge pages. A tunable is read by the dynamic loader,
// before main, so the executable sets it and runs itself again (once: the marker below stays in
// the environment, also for the child runs of sweeps and V50 searches).
//
// Why the tunable and not an operator new that gives each large array its own 2 MiB-aligned
// block: every array would then start at the same offset within its page, and the arrays that
// contact pass 2 gathers from would contend for the same cache sets; glibc's heap places them at
// staggered offsets (docs/performance.md, "Rules of thumb").
#include "huge_pages.hpp"

#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <string>

#include "core/cpu_affinity.hpp"

namespace weft::cli {

void ask_for_huge_pages(char** argv) {
  constexpr const char* kMarker = "WEFT_HUGE_PAGES_ASKED";
  const char* wanted = std::getenv("WEFT_HUGE_PAGES");
  if ((wanted && std::strcmp(wanted, "0") == 0) || std::getenv(kMarker)) return;
  setenv(kMarker, "1", 1);
  const char* old = std::getenv("GLIBC_TUNABLES");
  if (old && std::strstr(old, "glibc.malloc.hugetlb")) return;  // set by the caller: as it is
  const std::string tunables = old && *old ? std::string(old) + ":glibc.malloc.hugetlb=1" : "glibc.malloc.hugetlb=1";
  setenv("GLIBC_TUNABLES", tunables.c_str(), 1);
  {
    // Run again on every CPU this process was started on, not only on the OpenMP place that
    // libgomp bound this thread to before main when OMP_PROC_BIND is set (cpu_affinity.hpp).
    const CpusForChild all;
    execv("/proc/self/exe", argv);
  }
  // (no /proc, or not allowed: go on with ordinary pages)
  if (old) setenv("GLIBC_TUNABLES", old, 1); else unsetenv("GLIBC_TUNABLES");
}

}  // namespace weft::cli
