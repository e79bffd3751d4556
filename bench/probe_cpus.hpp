// What the machine probes (cpu_gap_probe, cpu_speed_probe) share: the CPUs this process may run on,
// one thread pinned to each, and their numeric flags read strictly (a whole valid number in range,
// else a named error and exit status 2).
#pragma once

#include <pthread.h>
#include <sched.h>

#include <cstdio>
#include <cstdlib>
#include <vector>

namespace probe {

// The allowed CPUs in order; on failure prints "TOOL: sched_getaffinity: ..." and exits with 1.
inline std::vector<int> allowed_cpus(const char* tool) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) {
    std::fprintf(stderr, "%s: ", tool);
    std::perror("sched_getaffinity");
    std::exit(1);
  }
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &allowed)) cpus.push_back(c);
  return cpus;
}

inline void pin_this_thread(int cpu) {
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  pthread_setaffinity_np(pthread_self(), sizeof one, &one);
}

// FLAG's value in (min, max] (min_open) or [min, max]; else "TOOL: FLAG: expected ..." and exit 2.
inline double parse_number(const char* tool, const char* flag, const char* text, double min, double max, bool min_open) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  const bool above_min = min_open ? v > min : v >= min;
  if (end == text || *end != '\0' || !(above_min && v <= max)) {
    std::fprintf(stderr, "%s: %s: expected a number in %c%g, %g], found '%s'\n", tool, flag, min_open ? '(' : '[', min, max, text);
    std::exit(2);
  }
  return v;
}

}  // namespace probe
