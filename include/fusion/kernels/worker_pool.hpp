// A team of worker threads for one calling thread, built to degrade gracefully when another process
// takes part of a core and to keep each thread on the same part of the data from one
// layer to the next:
//   - work is cut into more chunks than threads; thread i (the caller is 0, worker k is k) owns the
//     i-th contiguous part of the chunks and claims them from its front, one at a time; a thread
//     whose part is empty steals the chunks another thread has not started from the back of that
//     thread's part. A chunk a descheduled worker has not started is taken by whoever is running
//     (the caller included): a frame beside a busy neighbour costs about the 1-thread frame, never
//     the sum of a static half and a wait for a thread that is not running. On a quiet machine each
//     thread runs its own part, so a layer whose blocks are ordered by image region
//     (PartedBlocks, parallel_blocks.hpp) reads mostly what the same core wrote in the previous
//     layer, which makes the frame faster than chunks claimed from one shared ticket in turn
//     (docs/performance.md).
//   - idle workers spin for kSpinMicroseconds (layers follow each other within microseconds), then
//     block in the kernel (a Linux futex), so a waiting worker does not burn the core its neighbour
//     needs; the caller waits for the last chunk the same way. A count of blocked threads lets a
//     publisher skip the wake-up syscall when nobody sleeps.
//   - the workers are kept off the CPU the caller is on (re-checked at every run, their affinity
//     rewritten only when the caller has moved; left alone when the caller may use one CPU only).
//     Otherwise the kernel's wake-up placement may queue a woken worker behind the caller on one
//     CPU while a busy neighbour holds the other, and the frame runs single-threaded (measured
//     beside a niced training process: docs/performance.md). Whichever team thread is waiting for
//     a CPU behind a neighbour is moved to the CPU of one that has nothing left to do, told by its thread CPU
//     clock (a thread whose CPU time advanced by less than half the wall time over
//     kWatchMicroseconds is not running), so that it runs at once instead of waiting out the
//     neighbour's time slice (up to a scheduler tick and more, seen in traces):
//       - the caller with no chunk left spins (keeping its CPU) and watches the workers inside a
//         chunk; a stalled one is pinned to the caller's CPU and the caller blocks, handing it
//         over;
//       - a worker with no chunk left while the caller is still inside `run` watches the caller
//         the same way when it should be running (it holds a chunk, or it was woken at the job's
//         end); a stalled caller is pinned to the worker's CPU and the worker blocks. The caller
//         restores its own affinity before `run` returns, so outside `run` it is never left
//         pinned, and it is moved only to a CPU its affinity allowed (never when that is one CPU).
//     Both watches end after kWatchLimitMicroseconds: then they block like every other wait.
//     Where a thread CPU clock cannot be read, the caller instead moves every worker to its CPU
//     after kRescueMicroseconds without a finished chunk.
// Which chunk a thread runs never changes an item's arithmetic: results are identical for any
// thread count. `run` allocates nothing; the workers are started at construction.
//
//   pool.run(total, chunks, body, ctx): body(ctx, begin, end) over [0, total) cut into `chunks`
//   contiguous chunks (chunk c = [total·c/chunks, total·(c+1)/chunks); at most kMaxChunks), returns
//   when all are done. Thread i's part: chunks [chunks·i/threads, chunks·(i+1)/threads).
#pragma once

#include <pthread.h>
#include <time.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <thread>
#include <vector>

namespace fusion {

class WorkerPool {
 public:
  using Body = void (*)(void* ctx, std::size_t begin, std::size_t end);
  static constexpr int kSpinMicroseconds = 50;
  static constexpr std::size_t kMaxChunks = 0xffff;  // a part's front and back are 16-bit fields
  // Without thread CPU clocks: how long the caller waits for a worker's next chunk before it moves the
  // workers to its own CPU (a worker preempted on its CPU by a neighbour would wait out the
  // neighbour's slice; a running one finishes a chunk well within this).
  static constexpr int kRescueMicroseconds = 200;
  // The window over which an idle thread measures another's CPU time, and how
  // long it watches in all before it blocks (a running caller finishes its chunk well within it).
  static constexpr int kWatchMicroseconds = 30;
  static constexpr int kWatchLimitMicroseconds = 3000;

  // threads - 1 workers; threads <= 1: none (run calls body itself). Constructed on the thread that
  // will call `run` (the one the workers watch and may move).
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return threads_; }
  bool pinned() const { return pinned_; }  // the workers are kept off the caller's CPU
  std::uint64_t rescues() const { return rescues_; }  // times workers were moved to the caller's CPU
  // Times a worker moved the caller to its own CPU.
  std::uint64_t caller_moves() const { return caller_moves_.load(std::memory_order_relaxed); }
  void run(std::size_t total, std::size_t chunks, Body body, void* ctx) noexcept;

  // The calling thread's pool of `threads` (created on its first use, or when the count changes).
  static WorkerPool& for_this_thread(int threads);

 private:
  void worker_loop(std::size_t self);
  bool run_chunks(std::uint32_t generation, std::size_t self) noexcept;  // claims and runs chunks of that job
  bool claim(std::size_t part, bool from_back, std::uint32_t generation, std::size_t& chunk) noexcept;

  void keep_workers_off(int caller_cpu) noexcept;
  static constexpr std::size_t kAllWorkers = ~std::size_t(0);
  void bring_workers_to(int cpu, std::size_t only = kAllWorkers) noexcept;
  void wait_moving_stalled_workers(std::uint32_t chunks) noexcept;
  bool watch_caller(std::uint32_t generation) noexcept;       // true: the caller was moved here
  bool move_caller_here(std::uint32_t generation) noexcept;
  void finish_caller_move() noexcept;                          // the caller, before `run` returns
  long long caller_cpu_ns() const noexcept;                    // < 0: unreadable

  int threads_;
  bool pinned_ = false;
  int workers_kept_off_ = -2;  // the caller CPU the workers' affinity excludes (< 0: none)
  std::uint64_t rescues_ = 0;
  // The moves. watches_stalls_: the team watches for stalled threads both ways (the caller the
  // workers, a worker the caller), false when a thread CPU clock is unreadable. The caller's thread
  // and CPU clock; the generation of the last job the caller finished waiting for (stored before
  // it checks team_move_, the Dekker pair of a mover's compare-exchange then load of it); team_move_, one
  // move at a time in the team (two threads moving each other at once would swap CPUs, the one
  // moved last queueing behind the neighbour), is 0 (none), 1 (a move in progress: a worker
  // moving the caller, or the caller a worker) or 2 (the caller moved: caller_mask_ holds its
  // cpu_set_t before), a futex word the caller waits on while it is 1.
  bool watches_stalls_ = false;
  pthread_t caller_thread_{};
  clockid_t caller_clock_{};
  std::atomic<std::uint32_t> caller_left_{0};
  std::atomic<bool> job_watchable_{false};  // this job's run is on caller_thread_ (written before the job is published)
  std::atomic<std::uint32_t> team_move_{0};
  std::atomic<int> caller_cpu_{-1};  // where the caller was at its last check (run's start, a restore)
  std::atomic<int> move_waiters_{0};
  std::vector<unsigned char> caller_mask_;
  std::vector<clockid_t> worker_clocks_;  // [threads - 1]
  std::atomic<std::uint64_t> caller_moves_{0};
  std::vector<std::thread> workers_;
  // The job. Written by the caller before it publishes the parts (release); read by a worker only
  // after it claimed a chunk of that generation from a part (acquire), and never rewritten before
  // every chunk of it is done. A part word is generation << 32 | front << 16 | back (chunk
  // indices, front == back: empty); a claim is a compare-exchange on the whole word, so a thread
  // that read a finished job's word cannot claim against the next job's (its generation differs).
  struct alignas(64) Part {
    std::atomic<std::uint64_t> word{0};
    std::atomic<std::uint32_t> busy{0};  // thread i is inside a chunk (the caller's watch reads it)
  };
  Body body_ = nullptr;
  void* ctx_ = nullptr;
  std::atomic<std::size_t> total_{0}, chunks_{0};
  std::vector<Part> parts_;                     // [threads]: one cache line each
  std::atomic<std::uint32_t> generation_{0};    // what idle workers wait on (a futex word)
  std::atomic<std::uint32_t> chunks_done_{0};   // what the caller waits on (a futex word)
  std::atomic<int> generation_waiters_{0}, done_waiters_{0};  // threads blocked (or about to) on each
  std::atomic<bool> stop_{false};
};

}  // namespace fusion
