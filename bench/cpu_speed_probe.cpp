// cpu_speed_probe: how fast the machine runs a thread per CPU, over time, for compute and for memory
// traffic apart. cpu_gap_probe sees the time a CPU ran something else; this sees a CPU that keeps
// running the thread but slower, which no scheduler in this guest shows: a hypervisor's memory
// (pages moved or split under the guest, another guest's traffic) or a shared core.
//   cpu_speed_probe [--seconds 60] [--block-seconds 10] [--memory-mb 64] [--huge-pages]
// One thread is pinned to each allowed CPU and alternates two fixed units of work, timing each:
//   - compute: 2 million multiply-adds on 8 independent accumulators in registers (no memory);
//   - memory: one float read per 64-byte line over the next 4 MiB of its own buffer of --memory-mb
//     MiB, written once at the start (a page walk every 4 KiB with small pages: the TLB part).
// Prints per CPU, per block of --block-seconds, each unit's p50, p99 and max and its share of units
// over 1.2x the whole run's median ("slow"), then the drift: last block's p99 over the first's.
// A frame of the engine is both kinds at once; a memory p99 that grows over a run while compute
// stays level is the machine, not the thread placement (docs/performance.md).
// --huge-pages asks for transparent huge pages on the buffers (madvise), to tell the TLB's part.
// Benchmarks measure; nothing here passes or fails.
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "probe_cpus.hpp"

namespace {

using Clock = std::chrono::steady_clock;
struct Unit {
  double at_s;                  // from the run's start
  double compute_ms, memory_ms;
};

// 8 independent chains, so that the unit measures the core's throughput, not one chain's latency.
float compute_unit(float seed) {
  float a[8];
  for (int k = 0; k < 8; ++k) a[k] = seed + float(k);
  const float m = 0.999999f, c = 1e-7f;
  for (int i = 0; i < 250000; ++i)
    for (int k = 0; k < 8; ++k) a[k] = a[k] * m + c;
  float s = 0;
  for (float x : a) s += x;
  return s;
}

constexpr std::size_t kSliceFloats = std::size_t(1) << 20;  // 4 MiB a memory unit
constexpr std::size_t kLineFloats = 16;                      // one read per 64-byte line

struct Percentiles {
  double p50, p99, max, slow_percent;
};
Percentiles percentiles(std::vector<double> v, double median_all) {
  std::sort(v.begin(), v.end());
  std::size_t slow = 0;
  for (double x : v) slow += x > 1.2 * median_all;
  return {v[v.size() / 2], v[v.size() * 99 / 100], v.back(), 100.0 * double(slow) / double(v.size())};
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 60.0, block_s = 10.0, memory_mb = 64.0;
  bool huge_pages = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--huge-pages") {
      huge_pages = true;
    } else if ((a == "--seconds" || a == "--block-seconds" || a == "--memory-mb") && i + 1 < argc) {
      const char* v = argv[++i];
      const char* tool = "cpu_speed_probe";
      if (a == "--seconds") seconds = probe::parse_number(tool, "--seconds", v, 1, 3600, false);
      else if (a == "--block-seconds") block_s = probe::parse_number(tool, "--block-seconds", v, 1, 3600, false);
      else memory_mb = probe::parse_number(tool, "--memory-mb", v, 8, 4096, false);
    } else {
      std::fprintf(stderr, "usage: cpu_speed_probe [--seconds 60] [--block-seconds 10] [--memory-mb 64] [--huge-pages]; found '%s'\n",
                   a.c_str());
      return 2;
    }
  }
  if (block_s > seconds) {
    std::fprintf(stderr, "cpu_speed_probe: --block-seconds: expected at most --seconds (%g), found %g\n", seconds, block_s);
    return 2;
  }
  const std::vector<int> cpus = probe::allowed_cpus("cpu_speed_probe");
  const std::size_t floats = std::size_t(memory_mb * 1048576.0) / sizeof(float) / kSliceFloats * kSliceFloats;

  std::vector<std::vector<Unit>> units(cpus.size());
  std::vector<float> sinks(cpus.size() * 16, 0.0f);  // one cache line per thread
  std::vector<int> failed(cpus.size(), 0);
  const auto start = Clock::now();
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < cpus.size(); ++t)
    threads.emplace_back([&, t] {
      probe::pin_this_thread(cpus[t]);
      void* raw = nullptr;
      if (posix_memalign(&raw, std::size_t(2) << 20, floats * sizeof(float)) != 0) {
        failed[t] = 1;
        return;
      }
      float* buffer = static_cast<float*>(raw);
      if (huge_pages) madvise(buffer, floats * sizeof(float), MADV_HUGEPAGE);  // a hint: errors ignored
      for (std::size_t i = 0; i < floats; ++i) buffer[i] = float(i & 255);
      units[t].reserve(std::size_t(seconds * 4000));
      float acc = 0;
      std::size_t pos = 0;
      for (;;) {
        const auto t0 = Clock::now();
        const double at = std::chrono::duration<double>(t0 - start).count();
        if (at >= seconds) break;
        acc += compute_unit(acc * 1e-9f);
        const auto t1 = Clock::now();
        for (std::size_t i = pos; i < pos + kSliceFloats; i += kLineFloats) acc += buffer[i];
        pos = (pos + kSliceFloats) % floats;
        const auto t2 = Clock::now();
        units[t].push_back({at, std::chrono::duration<double, std::milli>(t1 - t0).count(),
                            std::chrono::duration<double, std::milli>(t2 - t1).count()});
      }
      sinks[t * 16] = acc;
      std::free(buffer);
    });
  for (std::thread& th : threads) th.join();

  std::printf("cpu_speed_probe: %zu CPUs, %.0f s, %.0f MiB per thread%s, blocks of %.0f s\n", cpus.size(), seconds,
              double(floats * sizeof(float)) / 1048576.0, huge_pages ? " (huge pages asked)" : "", block_s);
  for (std::size_t t = 0; t < cpus.size(); ++t) {
    if (failed[t] || units[t].empty()) {
      std::printf("  cpu %d: no units (buffer allocation failed)\n", cpus[t]);
      continue;
    }
    std::vector<double> compute, memory;
    for (const Unit& u : units[t]) compute.push_back(u.compute_ms), memory.push_back(u.memory_ms);
    const double mc = percentiles(compute, 1).p50, mm = percentiles(memory, 1).p50;
    std::printf("  cpu %d: %zu units, median compute %.3f ms, memory %.3f ms\n", cpus[t], units[t].size(), mc, mm);
    double first_c = 0, first_m = 0, last_c = 0, last_m = 0;
    for (double b = 0; b + block_s <= seconds + 1e-9; b += block_s) {
      std::vector<double> c, m;
      for (const Unit& u : units[t])
        if (u.at_s >= b && u.at_s < b + block_s) c.push_back(u.compute_ms), m.push_back(u.memory_ms);
      if (c.empty()) continue;
      const Percentiles pc = percentiles(c, mc), pm = percentiles(m, mm);
      std::printf("    %5.0f s: compute p50 %.3f p99 %.3f max %.2f slow %4.1f %% | memory p50 %.3f p99 %.3f max %.2f slow %4.1f %%\n",
                  b, pc.p50, pc.p99, pc.max, pc.slow_percent, pm.p50, pm.p99, pm.max, pm.slow_percent);
      if (first_c == 0) first_c = pc.p99, first_m = pm.p99;
      last_c = pc.p99, last_m = pm.p99;
    }
    std::printf("    drift (last block's p99 / first's): compute %.2fx, memory %.2fx\n", last_c / first_c, last_m / first_m);
  }
  return 0;
}
