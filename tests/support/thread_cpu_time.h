#pragma once
// Thread CPU time in ms, for benches: on a shared machine the wall time also counts other
// processes' turns, the CPU time is what one core spends on the work.

#include <time.h>

namespace rigcal::test {

inline double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) / 1e6;
}

}  // namespace rigcal::test
