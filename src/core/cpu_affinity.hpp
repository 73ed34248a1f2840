#pragma once
// The CPUs this process was started on, and the processes it starts (the huge-page re-run of
// itself, the child runs of `weft sweep`, `weft v50` and `weft validate`).
//
// With OMP_PROC_BIND or OMP_PLACES set, libgomp binds the initial thread to the first OpenMP
// place as the library loads, before main, and a process started from that thread (exec,
// posix_spawn) inherits the binding: it sees only that place's CPUs, so it starts one thread by
// default and puts all of its threads on that place (with OMP_PROC_BIND=true, a plain re-run
// would put both threads of `weft bench --threads 2` on CPU 0; tests/cli/thread_binding.sh checks
// that weft's do not). The places are made from the CPUs the process was started on, so their
// union is that set.
#include <sched.h>

#include <vector>

namespace weft {

// The CPUs this process was started on, in increasing order: the union of the OpenMP places
// where OpenMP made places (binding requested), else the calling thread's own mask.
std::vector<int> started_cpus();

// For as long as it lives, the calling thread may run on the given CPUs (default: all of
// started_cpus()), so a process it starts meanwhile is started on them; then the thread's own
// mask is back. (Does nothing where the mask cannot be read or set.)
class CpusForChild {
 public:
  CpusForChild();
  explicit CpusForChild(const std::vector<int>& cpus);
  ~CpusForChild();
  CpusForChild(const CpusForChild&) = delete;
  CpusForChild& operator=(const CpusForChild&) = delete;

 private:
  cpu_set_t saved_;
  bool restore_ = false;
};

// The CPUs of job slot `slot` of a plan whose jobs run `threads` threads each: the slot's own
// `threads` CPUs of started_cpus() (wrapping round when there are fewer CPUs than slots times
// threads), so child runs that bind their threads (OMP_PROC_BIND) bind them to different CPUs.
std::vector<int> slot_cpus(const std::vector<int>& started, int slot, int threads);

}  // namespace weft
