// cpu_gap_probe: what the machine takes from a thread that never stops, per CPU, and the tail it
// sets for a frame of a given length on a team of one thread per CPU.
//   cpu_gap_probe [--seconds 5] [--frame-ms 4.6]
// One spinning thread is pinned to each allowed CPU and reads the steady clock in a loop; a jump of
// more than 20 µs between two reads is time the CPU ran something else (another process, a kernel
// thread, an interrupt, or the hypervisor running another guest). A gap during which the thread's
// context-switch count (getrusage RUSAGE_THREAD) grew was a switch in this kernel: another task
// ran (bench/sched_trace.sh names it); one without was an interrupt or the hypervisor, which no
// scheduler in this guest sees: a thread stuck that way looks running to its CPU clock, so the
// engine's worker pool cannot move it, and the team waits for its chunk at the layer's end.
// Prints per CPU the share of time lost and the gaps over 0.5 ms, of each kind, then cuts the run
// into windows of --frame-ms and gives the p50 / p99 of the time lost in a window over all CPUs.
// A team that shares a frame's work perfectly over the CPUs still needs frame + lost / CPUs in
// such a window, so (frame + p99 lost / CPUs) / (frame + p50 lost / CPUs) is the p99 / p50 no
// thread placement can beat beside the same interference (the frame's own work taken as
// --frame-ms); the same with the unseen gaps counted in full estimates a team whose thread stuck
// on an unseen gap holds up its layer. Run it quiet or beside a neighbour (bench/contention.sh's
// conditions) at nice 0, as the engine runs. Benchmarks measure; nothing here passes or fails.
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>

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
struct Gap {
  double begin_us, length_us;  // from the run's start
  bool switched;               // the thread was switched out in this kernel during it
};

long context_switches() {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return u.ru_nvcsw + u.ru_nivcsw;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 5.0, frame_ms = 4.6;
  for (int i = 1; i < argc; ++i) {
    if (i + 1 < argc && std::strcmp(argv[i], "--seconds") == 0) {
      seconds = probe::parse_number("cpu_gap_probe", "--seconds", argv[++i], 0.0, 600.0, true);
    } else if (i + 1 < argc && std::strcmp(argv[i], "--frame-ms") == 0) {
      frame_ms = probe::parse_number("cpu_gap_probe", "--frame-ms", argv[++i], 0.0, 10000.0, true);
    } else {
      std::fprintf(stderr, "usage: cpu_gap_probe [--seconds 5] [--frame-ms 4.6]; found '%s'\n", argv[i]);
      return 2;
    }
  }
  const std::vector<int> cpus = probe::allowed_cpus("cpu_gap_probe");
  std::vector<std::vector<Gap>> gaps(cpus.size());
  for (auto& g : gaps) g.reserve(1 << 20);
  const Clock::time_point start = Clock::now() + std::chrono::milliseconds(50);  // every thread started
  const Clock::time_point end = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  std::vector<std::thread> threads;
  for (std::size_t k = 0; k < cpus.size(); ++k)
    threads.emplace_back([&, k] {
      probe::pin_this_thread(cpus[k]);
      while (Clock::now() < start) {
      }
      long switches = context_switches();
      Clock::time_point last = Clock::now();
      while (last < end) {
        const Clock::time_point now = Clock::now();
        const double us = std::chrono::duration<double, std::micro>(now - last).count();
        if (us > 20.0 && gaps[k].size() < gaps[k].capacity()) {
          const long after = context_switches();
          gaps[k].push_back({std::chrono::duration<double, std::micro>(last - start).count(), us, after != switches});
          switches = after;
          last = Clock::now();  // the system call's own time is not a gap
          continue;
        }
        last = now;
      }
    });
  for (std::thread& t : threads) t.join();

  const double run_us = seconds * 1e6, frame_us = frame_ms * 1e3;
  const std::size_t windows = std::size_t(run_us / frame_us);
  std::vector<double> lost(windows, 0.0), lost_unseen(windows, 0.0);  // µs per window, summed over the CPUs
  std::printf("cpu_gap_probe: %zu CPUs, %.1f s, gaps over 20 us\n", cpus.size(), seconds);
  for (std::size_t k = 0; k < cpus.size(); ++k) {
    double total[2] = {0.0, 0.0}, longest[2] = {0.0, 0.0};
    std::size_t count[2] = {0, 0}, over_half_ms[2] = {0, 0};
    for (const Gap& g : gaps[k]) {
      const int kind = g.switched ? 0 : 1;
      total[kind] += g.length_us;
      longest[kind] = std::max(longest[kind], g.length_us);
      ++count[kind];
      over_half_ms[kind] += g.length_us > 500.0;
      // Spread the gap over the windows it overlaps.
      for (double b = g.begin_us, e = g.begin_us + g.length_us; b < e;) {
        const std::size_t w = std::size_t(b / frame_us);
        if (w >= windows) break;
        const double w_end = double(w + 1) * frame_us, piece = std::min(e, w_end) - b;
        lost[w] += piece;
        if (!g.switched) lost_unseen[w] += piece;
        b += piece;
      }
    }
    std::printf("  cpu %d: %.2f %% of the time lost; switched out: %.2f %% in %zu gaps, %zu over 0.5 ms, the longest %.0f us;"
                " unseen (interrupt or hypervisor): %.2f %% in %zu gaps, %zu over 0.5 ms, the longest %.0f us\n",
                cpus[k], 100.0 * (total[0] + total[1]) / run_us, 100.0 * total[0] / run_us, count[0], over_half_ms[0],
                longest[0], 100.0 * total[1] / run_us, count[1], over_half_ms[1], longest[1]);
  }
  if (windows == 0) {
    std::printf("  (the run is shorter than one %.2f ms window)\n", frame_ms);
    return 0;
  }
  const double n = double(cpus.size());
  // The frame in each window: perfect sharing of every gap, or of the seen ones with the unseen in full.
  std::vector<double> shared(windows), unseen_full(windows);
  for (std::size_t w = 0; w < windows; ++w) {
    shared[w] = frame_us + lost[w] / n;
    unseen_full[w] = frame_us + (lost[w] - lost_unseen[w]) / n + lost_unseen[w];
  }
  auto ratio = [&](std::vector<double>& v) {
    std::sort(v.begin(), v.end());
    return v[windows * 99 / 100] / v[windows / 2];
  };
  std::sort(lost.begin(), lost.end());
  std::printf("  windows of %.2f ms: %zu; lost per window over all CPUs: p50 %.3f ms, p99 %.3f ms, max %.3f ms\n",
              frame_ms, windows, lost[windows / 2] / 1e3, lost[windows * 99 / 100] / 1e3, lost.back() / 1e3);
  std::printf("  p99 / p50 of a %.2f ms frame on %zu threads: %.3f with every gap shared perfectly (the bound); "
              "%.3f with the unseen gaps in full\n", frame_ms, cpus.size(), ratio(shared), ratio(unseen_full));
  return 0;
}
