// A team of worker threads for one calling thread, built to degrade gracefully when another process
// takes part of a core (issue 11):
//   - work is cut into more chunks than threads and each chunk is claimed from one atomic ticket, so
//     a chunk a descheduled worker has not started is taken by whoever is running (the caller
//     included): a frame beside a busy neighbour costs about the 1-thread frame, never the
//     sum of a static half and a wait for a thread that is not running;
//   - idle workers spin for kSpinMicroseconds (layers follow each other within microseconds), then
//     block in the kernel (a Linux futex), so a waiting worker does not burn the core its neighbour
//     needs; the caller waits for the last chunk the same way. A count of blocked threads lets a
//     publisher skip the wake-up syscall when nobody sleeps.
//   - optionally (ThreadPinning::distinct_cpus) the calling thread and each worker are pinned to
//     distinct CPUs of the caller's allowed set, its current CPU first. Without it the kernel's
//     wake-up placement may queue a woken worker behind the caller on one CPU while a busy
//     neighbour holds the other, and the frame runs single-threaded (measured beside a niced
//     training process: README "Performance"). The caller's previous affinity is restored when the
//     pool is destroyed. With fewer allowed CPUs than threads nothing is pinned.
// Which chunk a thread runs never changes an item's arithmetic: results are identical for any
// thread count. `run` allocates nothing; the workers are started at construction.
//
//   pool.run(total, chunks, body, ctx): body(ctx, begin, end) over [0, total) cut into `chunks`
//   contiguous chunks (chunk c = [total·c/chunks, total·(c+1)/chunks)), returns when all are done.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <thread>
#include <vector>

namespace fusion {

enum class ThreadPinning { none = 0, distinct_cpus = 1 };

class WorkerPool {
 public:
  using Body = void (*)(void* ctx, std::size_t begin, std::size_t end);
  static constexpr int kSpinMicroseconds = 50;

  // threads - 1 workers; threads <= 1: none (run calls body itself). Constructed on the thread that
  // will call `run` (pinning pins that thread).
  explicit WorkerPool(int threads, ThreadPinning pinning = ThreadPinning::none);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return threads_; }
  ThreadPinning pinning() const { return pinning_; }
  bool pinned() const { return pinned_; }  // pinning asked for and done
  void run(std::size_t total, std::size_t chunks, Body body, void* ctx) noexcept;

  // The calling thread's pool of `threads` (created on its first use, or when the count changes;
  // a new pool keeps the previous one's pinning).
  static WorkerPool& for_this_thread(int threads);
  // The same, recreated when the pinning differs too (Network::run calls this once per frame).
  static WorkerPool& for_this_thread(int threads, ThreadPinning pinning);

 private:
  void worker_loop();
  bool run_chunks(std::uint32_t generation) noexcept;  // claims and runs chunks of that job

  void pin_threads();

  int threads_;
  ThreadPinning pinning_ = ThreadPinning::none;
  bool pinned_ = false;
  std::vector<unsigned char> caller_affinity_;  // the caller's cpu_set_t before pinning
  std::vector<std::thread> workers_;
  // The job. Written by the caller before it publishes `ticket_` (release); read by a worker only
  // after it claimed a chunk of that generation from `ticket_` (acquire), and never rewritten before
  // every chunk of it is done.
  // Before it rewrites them, the caller closes the finished job's ticket (index kClosed), so that
  // a worker holding that job's ticket can no longer claim a chunk against the new fields (its
  // compare-exchange fails). total_ and chunks_ are atomic because a worker reads chunks_ to
  // decide whether to try a claim.
  static constexpr std::uint32_t kClosed = 0xffffffffu;  // above any chunk count (run clamps to kClosed - 1)
  Body body_ = nullptr;
  void* ctx_ = nullptr;
  std::atomic<std::size_t> total_{0}, chunks_{0};
  std::atomic<std::uint64_t> ticket_{0};        // generation << 32 | next chunk to claim
  std::atomic<std::uint32_t> generation_{0};    // what idle workers wait on (a futex word)
  std::atomic<std::uint32_t> chunks_done_{0};   // what the caller waits on (a futex word)
  std::atomic<int> generation_waiters_{0}, done_waiters_{0};  // threads blocked (or about to) on each
  std::atomic<bool> stop_{false};
};

}  // namespace fusion
