#pragma once
// Pinning the calling thread to one CPU, for the benchmarks that take a one-thread
// reference on each vCPU of a machine whose vCPUs run at different speeds
// (docs/performance.md, "A paired measurement, one thread on each vCPU"). Linux only.
#include <sched.h>

#include <vector>

namespace polydem::bench {

/// The CPUs this process may run on, ascending (empty if that cannot be read).
inline std::vector<int> allowed_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (sched_getaffinity(0, sizeof(set), &set) != 0) return cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  return cpus;
}

/// Restricts the calling thread to the CPUs `cpus` (one CPU to pin it; all of
/// allowed_cpus() to release it). Threads it starts afterwards inherit the set.
inline bool run_on(const std::vector<int>& cpus) {
  cpu_set_t set;
  CPU_ZERO(&set);
  for (int c : cpus) CPU_SET(c, &set);
  return sched_setaffinity(0, sizeof(set), &set) == 0;
}

}  // namespace polydem::bench
