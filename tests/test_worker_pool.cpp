// WorkerPool and parallel_blocks (worker_pool.hpp): every item runs exactly once for any total,
// chunk count and team size; thousands of back-to-back jobs (the generation protocol); a chunk whose
// thread stalls leaves every other chunk to the rest of the team (dynamic claiming: with a fixed
// half per thread this test would wait out its 10 s guard and fail); one pool per calling thread.
#include <doctest/doctest.h>

#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <chrono>
#include <thread>
#include <vector>

#include "fusion/kernels/parallel_blocks.hpp"
#include "fusion/kernels/worker_pool.hpp"

using namespace fusion;

TEST_CASE("worker pool: every item exactly once, any total, chunk count and team size") {
  for (int threads : {1, 2, 3, 4}) {
    WorkerPool pool(threads);
    for (std::size_t total : {1u, 2u, 7u, 64u, 1000u})
      for (std::size_t chunks : {1u, 2u, 5u, 16u, 5000u}) {
        CAPTURE(threads);
        CAPTURE(total);
        CAPTURE(chunks);
        std::vector<std::atomic<int>> hits(total);
        auto body = [](void* ctx, std::size_t b, std::size_t e) {
          auto& h = *static_cast<std::vector<std::atomic<int>>*>(ctx);
          for (std::size_t i = b; i < e; ++i) h[i].fetch_add(1);
        };
        pool.run(total, chunks, body, &hits);
        std::size_t wrong = 0;
        for (auto& h : hits) wrong += h.load() != 1;
        CHECK(wrong == 0);
      }
  }
}

TEST_CASE("worker pool: 20000 back-to-back jobs, each complete when run returns") {
  WorkerPool pool(2);
  std::atomic<std::size_t> sum{0};
  auto body = [](void* ctx, std::size_t b, std::size_t e) { static_cast<std::atomic<std::size_t>*>(ctx)->fetch_add(e - b); };
  for (std::size_t job = 0; job < 20000; ++job) {
    sum.store(0);
    pool.run(3 + job % 5, 4, body, &sum);
    REQUIRE(sum.load() == 3 + job % 5);
  }
}

// A worker that read the finished job's ticket must not claim a chunk against the next job's chunk
// count while the caller is writing it (the race that once left the count past the total and the
// caller waiting forever). Alternating chunk counts make the next job's count larger than the
// finished one's; a watchdog turns a hang into a failure.
TEST_CASE("worker pool: 300000 back-to-back jobs with alternating chunk counts never over-count") {
  WorkerPool pool(2);
  std::atomic<bool> finished{false};
  std::thread watchdog([&] {
    for (int i = 0; i < 600 && !finished.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (!finished.load()) {
      std::fprintf(stderr, "worker pool: 300000 jobs did not finish in 60 s (a lost or over-counted chunk)\n");
      std::abort();
    }
  });
  std::atomic<std::size_t> sum{0};
  auto body = [](void* ctx, std::size_t b, std::size_t e) { static_cast<std::atomic<std::size_t>*>(ctx)->fetch_add(e - b); };
  std::size_t bad = 0;
  for (std::size_t job = 0; job < 300000; ++job) {
    const std::size_t chunks = job % 2 ? 16 : 2, total = 2 + job % 29;
    sum.store(0);
    pool.run(total, chunks, body, &sum);
    bad += sum.load() != total;
  }
  finished.store(true);
  watchdog.join();
  CHECK(bad == 0);
}

TEST_CASE("worker pool: a stalled thread's unclaimed chunks are taken by the others") {
  for (int threads : {2, 3}) {
    CAPTURE(threads);
    WorkerPool pool(threads);
    struct Ctx {
      std::atomic<int> done{0};
      std::atomic<bool> timed_out{false};
    } ctx;
    constexpr std::size_t kChunks = 16;
    auto body = [](void* p, std::size_t b, std::size_t) {
      Ctx& c = *static_cast<Ctx*>(p);
      if (b == 0) {  // chunk 0 stalls its thread until every other chunk is done (10 s guard)
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
        while (c.done.load() < int(kChunks) - 1)
          if (std::chrono::steady_clock::now() > deadline) {
            c.timed_out = true;
            break;
          }
      } else {
        c.done.fetch_add(1);
      }
    };
    pool.run(kChunks, kChunks, body, &ctx);
    CHECK_FALSE(ctx.timed_out.load());
    CHECK(ctx.done.load() == int(kChunks) - 1);
  }
}

TEST_CASE("worker pool: parallel_blocks covers the range; one pool per calling thread") {
  for (int threads : {1, 2, 4}) {
    std::vector<int> hits(777, 0);
    parallel_blocks(threads, hits.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) ++hits[i];  // chunks are disjoint: no race
    });
    std::size_t wrong = 0;
    for (int h : hits) wrong += h != 1;
    CHECK(wrong == 0);
  }
  WorkerPool* a = nullptr;
  WorkerPool* b = nullptr;
  std::atomic<int> ready{0};  // both threads keep their pool until both have one
  auto get = [&](WorkerPool*& out) {
    out = &WorkerPool::for_this_thread(2);
    ready.fetch_add(1);
    while (ready.load() < 2) std::this_thread::yield();
  };
  std::thread t1([&] { get(a); });
  std::thread t2([&] { get(b); });
  t1.join();
  t2.join();
  CHECK(a != b);
  CHECK(&WorkerPool::for_this_thread(2) == &WorkerPool::for_this_thread(2));
}

// Each thread starts on its own part (the caller on the first, worker k on the k-th) and only then
// steals from the back of another's: in every part the owner's chunks are a prefix and the thieves'
// a suffix. This is what keeps a layer's blocks of one image region on the core that wrote that
// region in the layer before (docs/performance.md). Checked per job: the caller's first chunk is
// its own, and in every part the chunks past the prefix one thread ran from the front are another
// thread's. Not every job can pass on a loaded machine (3 threads on 2 CPUs beside busy processes):
// a worker may not run at all for a whole job, and then two thieves take its part from the back in
// turn, its front chunk included, which is right. So at least half of the jobs must pass; with
// thieves claiming from the front instead, none of the 20 does (the mutation this test catches).
TEST_CASE("worker pool: each thread claims its own part from the front, others steal from the back") {
  for (int threads : {2, 3}) {
    CAPTURE(threads);
    WorkerPool pool(threads);
    constexpr std::size_t kChunks = 60;
    constexpr int kJobs = 20;
    struct Ctx {
      std::thread::id caller;
      std::atomic<std::thread::id> owner[kChunks];
    } ctx;
    ctx.caller = std::this_thread::get_id();
    // Every chunk sleeps, so that every thread takes part; the caller's twice as long, so that the
    // workers, done with their own parts first, steal the rest of the caller's while it still
    // claims its own: thieves from the front would interleave with it there. (Twice: the workers
    // are kept off the caller's CPU, and beside a busy neighbour on theirs they wake late.)
    auto body = [](void* p, std::size_t b, std::size_t) {
      Ctx& c = *static_cast<Ctx*>(p);
      c.owner[b].store(std::this_thread::get_id());
      const bool caller = std::this_thread::get_id() == c.caller;
      std::this_thread::sleep_for(std::chrono::microseconds(caller ? 600 : 300));
    };
    int passed = 0, stolen = 0;
    for (int job = 0; job < kJobs; ++job) {
      pool.run(kChunks, kChunks, body, &ctx);
      bool ok = ctx.owner[0].load() == std::this_thread::get_id();  // the caller's first chunk is its own
      for (int part = 0; part < threads; ++part) {
        const std::size_t begin = kChunks * part / threads, end = kChunks * (part + 1) / threads;
        const std::thread::id first = ctx.owner[begin].load();
        std::size_t k = begin;
        while (k < end && ctx.owner[k].load() == first) ++k;  // the prefix one thread ran from the front
        for (std::size_t j = k; j < end; ++j)                 // past it: only chunks stolen from the back,
          ok = ok && ctx.owner[j].load() != first;            // never the front thread's again
      }
      passed += ok;
      stolen += ctx.owner[kChunks / threads - 1].load() != std::this_thread::get_id();  // the caller's last chunk
    }
    CAPTURE(passed);
    CAPTURE(stolen);
    CHECK(2 * passed >= kJobs);
    CHECK(2 * stolen >= kJobs);  // the order of steals was really tested
  }
}

TEST_CASE("parallel_blocks: PartedBlocks visits every (n tile, m tile) once, part by part") {
  for (std::size_t parts : {1u, 2u, 3u, 5u})
    for (std::size_t m_tiles : {1u, 2u, 7u, 16u})
      for (std::size_t n_tiles : {1u, 3u, 8u}) {
        CAPTURE(parts);
        CAPTURE(m_tiles);
        CAPTURE(n_tiles);
        const PartedBlocks order{m_tiles, n_tiles, parts};
        std::vector<int> seen(m_tiles * n_tiles, 0);
        std::size_t previous_part = 0;
        bool parts_in_order = true;
        for (std::size_t b = 0; b < order.count(); ++b) {
          std::size_t nt = n_tiles, mt = m_tiles;
          order.block(b, nt, mt);
          REQUIRE(nt < n_tiles);
          REQUIRE(mt < m_tiles);
          ++seen[nt * m_tiles + mt];
          std::size_t part = 0;  // the part holding m tile mt
          while (part + 1 < parts && mt >= m_tiles * (part + 1) / parts) ++part;
          parts_in_order = parts_in_order && part >= previous_part;
          previous_part = part;
        }
        std::size_t wrong = 0;
        for (int s : seen) wrong += s != 1;
        CHECK(wrong == 0);
        CHECK(parts_in_order);
      }
}

// The pool keeps every worker off the CPU the caller is on: here a caller thread the application
// pinned to one CPU (which the pool leaves as it is), whose workers go to the process's other CPUs.
// A job in which the caller moved a stalled worker to its own CPU (a rescue: the next test) does
// not count, since that worker may then finish there.
namespace {
struct PlacementProbe {
  std::thread::id caller;
  int caller_cpu = -1;
  int worker_sleep_us = 0;  // > 0: the worker's chunks sleep this long first (a stalled worker), and
                            // the caller's wait (up to 2 s) until the worker has started one
  std::atomic<bool> worker_started{false};
  std::atomic<int> worker_chunks{0}, worker_chunks_on_caller_cpu{0}, worker_allowed_caller_cpu{0};
  static void body(void* p, std::size_t, std::size_t) {
    PlacementProbe& c = *static_cast<PlacementProbe*>(p);
    const bool worker = std::this_thread::get_id() != c.caller;
    if (worker) c.worker_started = true;
    if (worker && c.worker_sleep_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(c.worker_sleep_us));
    if (!worker && c.worker_sleep_us > 0) {  // so that the caller cannot steal the worker's chunk first
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(2);
      while (!c.worker_started.load() && std::chrono::steady_clock::now() < give_up) std::this_thread::yield();
    }
    const auto end = std::chrono::steady_clock::now() + std::chrono::microseconds(30);  // short: no rescue
    while (std::chrono::steady_clock::now() < end) {
    }
    if (!worker) return;
    c.worker_chunks.fetch_add(1);
    c.worker_chunks_on_caller_cpu.fetch_add(sched_getcpu() == c.caller_cpu ? 1 : 0);
    cpu_set_t mine;
    CPU_ZERO(&mine);
    pthread_getaffinity_np(pthread_self(), sizeof mine, &mine);
    c.worker_allowed_caller_cpu.fetch_add(CPU_ISSET(c.caller_cpu, &mine) ? 1 : 0);
  }
  void reset() { worker_chunks = 0, worker_chunks_on_caller_cpu = 0, worker_allowed_caller_cpu = 0, worker_started = false; }
};

// Runs `fn(pool, probe, one_cpu)` on a new thread pinned to the process's first CPU, with a
// pool of 2; false when that thread could not be pinned.
template <class Fn>
bool with_pinned_caller(PlacementProbe& probe, Fn fn) {
  cpu_set_t process;
  CPU_ZERO(&process);
  if (pthread_getaffinity_np(pthread_self(), sizeof process, &process) != 0) return false;
  for (int c = 0; c < CPU_SETSIZE && probe.caller_cpu < 0; ++c)
    if (CPU_ISSET(c, &process)) probe.caller_cpu = c;
  bool ok = false;
  std::thread caller([&] {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(probe.caller_cpu, &one);
    if (pthread_setaffinity_np(pthread_self(), sizeof one, &one) != 0) return;
    probe.caller = std::this_thread::get_id();
    WorkerPool pool(2);
    fn(pool, one);
    ok = true;
  });
  caller.join();
  return ok;
}
}  // namespace

TEST_CASE("worker pool: the workers are kept off the caller's CPU, and a pinned caller is never moved") {
  PlacementProbe probe;
  bool pinned = false, caller_untouched = false;
  int counted_jobs = 0, worker_chunks = 0, on_caller_cpu = 0, allowed_caller_cpu = 0;
  REQUIRE(with_pinned_caller(probe, [&](WorkerPool& pool, const cpu_set_t& one) {
    for (int job = 0; job < 40; ++job) {
      probe.reset();
      const std::uint64_t rescues = pool.rescues();
      pool.run(64, 64, &PlacementProbe::body, &probe);
      if (pool.rescues() != rescues) continue;
      ++counted_jobs;
      worker_chunks += probe.worker_chunks.load();
      on_caller_cpu += probe.worker_chunks_on_caller_cpu.load();
      allowed_caller_cpu += probe.worker_allowed_caller_cpu.load();
    }
    pinned = pool.pinned();
    cpu_set_t now;
    CPU_ZERO(&now);
    caller_untouched = pthread_getaffinity_np(pthread_self(), sizeof now, &now) == 0 && CPU_EQUAL(&now, &one);
  }));
  CHECK(caller_untouched);  // the caller's affinity is the application's, untouched by the pool
  cpu_set_t process;
  CPU_ZERO(&process);
  REQUIRE(pthread_getaffinity_np(pthread_self(), sizeof process, &process) == 0);
  if (CPU_COUNT(&process) < 2) {
    CHECK_FALSE(pinned);  // one CPU: nowhere else to go
    return;
  }
  CHECK(pinned);
  MESSAGE(counted_jobs << " of 40 jobs without a rescue, " << worker_chunks << " chunks run by the worker in them");
  CHECK(on_caller_cpu == 0);
  CHECK(allowed_caller_cpu == 0);
}

// A stalled worker (here: it sleeps 20 ms in its chunk, so its CPU time stops while it is inside a
// chunk) is moved to the caller's CPU while the caller waits, so it finishes there, and the next
// run puts it back off that CPU.
TEST_CASE("worker pool: a stalled worker is moved to the caller's CPU, and back off it on the next run") {
  cpu_set_t process;
  CPU_ZERO(&process);
  REQUIRE(pthread_getaffinity_np(pthread_self(), sizeof process, &process) == 0);
  if (CPU_COUNT(&process) < 2) return;  // one CPU: nothing is ever moved
  PlacementProbe probe;
  bool stalled = false, rescued = false, finished_on_caller_cpu = false, measured_after = false;
  int after_allowed_caller_cpu = 0;
  REQUIRE(with_pinned_caller(probe, [&](WorkerPool& pool, const cpu_set_t&) {
    pool.run(4, 4, &PlacementProbe::body, &probe);  // places the workers off the caller's CPU
    // Two chunks: the caller's, which waits until the worker has started its own, and the worker's.
    for (int attempt = 0; attempt < 3 && !stalled; ++attempt) {
      probe.reset();
      probe.worker_sleep_us = 20000;
      const std::uint64_t before = pool.rescues();
      pool.run(2, 2, &PlacementProbe::body, &probe);
      stalled = probe.worker_chunks.load() == 1;
      rescued = pool.rescues() > before;
      finished_on_caller_cpu = probe.worker_chunks_on_caller_cpu.load() == 1;
    }
    probe.worker_sleep_us = 0;
    for (int job = 0; job < 20 && !measured_after; ++job) {
      probe.reset();
      const std::uint64_t before = pool.rescues();
      pool.run(64, 64, &PlacementProbe::body, &probe);
      if (pool.rescues() != before || probe.worker_chunks.load() == 0) continue;
      measured_after = true;
      after_allowed_caller_cpu = probe.worker_allowed_caller_cpu.load();
    }
  }));
  REQUIRE(stalled);  // the worker took its chunk (in one of 3 tries)
  CHECK(rescued);
  CHECK(finished_on_caller_cpu);
  if (measured_after) CHECK(after_allowed_caller_cpu == 0);  // put back off the caller's CPU
}

// The caller tells a worker waiting for its CPU from one running a long chunk by its CPU
// time: a worker that spins 5 ms in its chunk is not moved. On a busy machine (CI runs two suites at once) the worker may
// really be preempted, and then moving it is right: only the runs in which the worker's own CPU
// time shows that it ran nearly the whole chunk are counted (at most 500 µs lost: a migration by a
// wrong move costs tens of µs, a neighbour's time slice milliseconds), fewer than half of them may
// see a move (a kernel thread's 20–100 µs on the worker's CPU is a real stall), and the check is
// skipped, with a message, when fewer than 4 of 10 runs count or when two threads spinning 20 ms
// first did not both get 97 % of a CPU (a loaded machine: a move there ends a real preemption
// early, which then looks like a run without one).
TEST_CASE("worker pool: a worker that runs a long chunk is left where it is") {
  cpu_set_t process;
  CPU_ZERO(&process);
  REQUIRE(pthread_getaffinity_np(pthread_self(), sizeof process, &process) == 0);
  if (CPU_COUNT(&process) < 2) return;
  struct LongChunk {
    std::thread::id caller;
    std::atomic<bool> worker_started{false}, ran_throughout{false};
    std::atomic<int> worker_chunks{0};
    static long long thread_cpu_ns() {
      timespec t{};
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
      return (long long)t.tv_sec * 1000000000LL + t.tv_nsec;
    }
    static void body(void* p, std::size_t, std::size_t) {
      LongChunk& c = *static_cast<LongChunk*>(p);
      const bool worker = std::this_thread::get_id() != c.caller;
      if (!worker) {  // wait until the worker has its chunk, so that the caller cannot steal it
        const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(2);
        while (!c.worker_started.load() && std::chrono::steady_clock::now() < give_up) std::this_thread::yield();
        return;
      }
      c.worker_started = true;
      const long long cpu0 = thread_cpu_ns();
      const auto t0 = std::chrono::steady_clock::now(), end = t0 + std::chrono::milliseconds(5);
      auto now = t0;
      while ((now = std::chrono::steady_clock::now()) < end) {
      }
      const long long wall = std::chrono::duration_cast<std::chrono::nanoseconds>(now - t0).count();
      c.ran_throughout = wall - (thread_cpu_ns() - cpu0) < 500000;
      c.worker_chunks.fetch_add(1);
    }
  } probe;
  probe.caller = std::this_thread::get_id();
  std::atomic<int> unloaded{0};
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE && cpus.size() < 2; ++c)
    if (CPU_ISSET(c, &process)) cpus.push_back(c);
  auto spin_20ms = [&](int cpu) {  // on one CPU each (a new thread starts beside its parent)
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    if (pthread_setaffinity_np(pthread_self(), sizeof one, &one) != 0) return;
    const long long cpu0 = LongChunk::thread_cpu_ns();
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(20)) {
    }
    const double wall = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
    unloaded += double(LongChunk::thread_cpu_ns() - cpu0) >= 0.97 * wall;
  };
  std::thread first(spin_20ms, cpus[0]), second(spin_20ms, cpus[1]);
  first.join();
  second.join();
  if (unloaded.load() < 2) {
    MESSAGE("skipped: the machine is loaded (two spinning threads did not both get 97 % of a CPU)");
    return;
  }
  WorkerPool pool(2);
  pool.run(4, 4, &LongChunk::body, &probe);
  int checked = 0, moved_while_running = 0;
  for (int attempt = 0; attempt < 10; ++attempt) {
    probe.worker_started = false;
    probe.ran_throughout = false;
    probe.worker_chunks = 0;
    const std::uint64_t before = pool.rescues();
    pool.run(2, 2, &LongChunk::body, &probe);
    if (probe.worker_chunks.load() != 1 || !probe.ran_throughout.load()) continue;
    ++checked;
    moved_while_running += pool.rescues() != before;
  }
  MESSAGE(checked << " of 10 runs in which the worker ran nearly its whole chunk, moved in " << moved_while_running);
  if (checked >= 4) CHECK(2 * moved_while_running < checked);
}

// A caller that does not run while a worker has nothing left (here its chunk
// sleeps 20 ms: to its CPU clock that is a caller waiting for a CPU) is moved to that worker's
// CPU, so it finishes its chunk there, and before `run` returns it has its own affinity back.
namespace {
struct CallerProbe {
  std::thread::id caller;
  int caller_sleep_us = 0;
  std::atomic<int> caller_cpu_after_sleep{-1}, worker_cpu{-1}, chunks{0};
  static void body(void* p, std::size_t begin, std::size_t end) {
    CallerProbe& c = *static_cast<CallerProbe*>(p);
    c.chunks.fetch_add(int(end - begin));
    if (std::this_thread::get_id() != c.caller) {
      c.worker_cpu = sched_getcpu();
      return;
    }
    if (c.caller_sleep_us <= 0) return;
    std::this_thread::sleep_for(std::chrono::microseconds(c.caller_sleep_us));
    c.caller_cpu_after_sleep = sched_getcpu();
  }
  void reset() { caller_cpu_after_sleep = -1, worker_cpu = -1, chunks = 0; }
};
bool same_affinity_as(const cpu_set_t& before) {
  cpu_set_t now;
  CPU_ZERO(&now);
  return pthread_getaffinity_np(pthread_self(), sizeof now, &now) == 0 && CPU_EQUAL(&now, &before);
}
}  // namespace

TEST_CASE("worker pool: a caller that does not run is moved to the idle worker's CPU, and gets its affinity back") {
  cpu_set_t before;
  CPU_ZERO(&before);
  REQUIRE(pthread_getaffinity_np(pthread_self(), sizeof before, &before) == 0);
  if (CPU_COUNT(&before) < 2) return;  // one CPU: nowhere to move to
  CallerProbe probe;
  probe.caller = std::this_thread::get_id();
  bool worker_ran = false, moved = false, finished_on_worker_cpu = false, restored = true;
  {
    WorkerPool pool(2);
    pool.run(4, 4, &CallerProbe::body, &probe);  // places the worker off the caller's CPU
    for (int attempt = 0; attempt < 3 && !(worker_ran && moved); ++attempt) {
      probe.reset();
      probe.caller_sleep_us = 20000;
      const std::uint64_t moves = pool.caller_moves();
      pool.run(2, 2, &CallerProbe::body, &probe);  // the caller's chunk 0 sleeps, the worker's chunk 1 does not
      CHECK(probe.chunks.load() == 2);
      restored = restored && same_affinity_as(before);
      worker_ran = probe.worker_cpu.load() >= 0;
      moved = pool.caller_moves() > moves;
      finished_on_worker_cpu = probe.caller_cpu_after_sleep.load() == probe.worker_cpu.load();
    }
    // A caller that runs is not moved: many short jobs, its affinity its own after each.
    probe.caller_sleep_us = 0;
    const std::uint64_t moves = pool.caller_moves();
    for (int job = 0; job < 200; ++job) {
      probe.reset();
      pool.run(64, 64, &CallerProbe::body, &probe);
      REQUIRE(probe.chunks.load() == 64);
      restored = restored && same_affinity_as(before);
    }
    MESSAGE((pool.caller_moves() - moves) << " moves in 200 short jobs of a running caller");
  }
  REQUIRE(worker_ran);  // the worker took its chunk (in one of 3 tries)
  CHECK(moved);
  CHECK(finished_on_worker_cpu);
  CHECK(restored);
  CHECK(same_affinity_as(before));
}

TEST_CASE("worker pool: a caller the application pinned to one CPU is never moved") {
  cpu_set_t process;
  CPU_ZERO(&process);
  REQUIRE(pthread_getaffinity_np(pthread_self(), sizeof process, &process) == 0);
  if (CPU_COUNT(&process) < 2) return;
  int first = 0;
  while (!CPU_ISSET(first, &process)) ++first;
  std::uint64_t moves = 1;
  bool untouched = false;
  std::thread caller([&] {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(first, &one);
    if (pthread_setaffinity_np(pthread_self(), sizeof one, &one) != 0) return;
    CallerProbe probe;
    probe.caller = std::this_thread::get_id();
    probe.caller_sleep_us = 5000;
    WorkerPool pool(2);
    for (int job = 0; job < 3; ++job) pool.run(2, 2, &CallerProbe::body, &probe);
    moves = pool.caller_moves();
    untouched = same_affinity_as(one);
  });
  caller.join();
  CHECK(moves == 0);
  CHECK(untouched);
}

// Moves racing the caller's end of `run`: callers whose chunks now and then sleep a little (so
// that a worker may decide to move the caller just as it finishes); every chunk runs once, and
// the caller's affinity is its own after every run.
TEST_CASE("worker pool: a caller that sleeps at random keeps every chunk once and its affinity") {
  cpu_set_t before;
  CPU_ZERO(&before);
  REQUIRE(pthread_getaffinity_np(pthread_self(), sizeof before, &before) == 0);
  struct Racer {
    std::thread::id caller;
    std::atomic<int> runs[64];
    unsigned seed = 1;
    static void body(void* p, std::size_t begin, std::size_t end) {
      Racer& r = *static_cast<Racer*>(p);
      for (std::size_t i = begin; i < end; ++i) r.runs[i].fetch_add(1);
      if (std::this_thread::get_id() != r.caller) return;
      r.seed = r.seed * 1103515245u + 12345u;
      const unsigned us = (r.seed >> 16) % 8 == 0 ? 20 + (r.seed >> 20) % 200 : 0;
      if (us) std::this_thread::sleep_for(std::chrono::microseconds(us));
    }
  } racer;
  racer.caller = std::this_thread::get_id();
  WorkerPool pool(3);
  std::size_t wrong = 0, not_restored = 0;
  for (int job = 0; job < 300; ++job) {
    for (auto& r : racer.runs) r = 0;
    const std::size_t chunks = 2 + std::size_t(job % 7);
    pool.run(64, chunks, &Racer::body, &racer);
    for (auto& r : racer.runs) wrong += r.load() != 1;
    not_restored += !same_affinity_as(before);
  }
  MESSAGE(pool.caller_moves() << " caller moves in 300 jobs");
  CHECK(wrong == 0);
  CHECK(not_restored == 0);
}
