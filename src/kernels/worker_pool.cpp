// WorkerPool (see worker_pool.hpp): a part of the chunks per thread, claimed from its front by its
// owner and stolen from its back by the others; spin-then-block waits; the moves of a preempted
// thread to an idle team member's CPU (a worker to the caller's, the caller to a worker's).
#include "fusion/kernels/worker_pool.hpp"

#include <linux/futex.h>
#include <pthread.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <chrono>
#include <climits>
#include <cstring>
#include <memory>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace fusion {

namespace {

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#elif defined(__aarch64__)
  __asm__ volatile("yield");
#endif
}

// A 4-byte std::atomic is its value (static_assert below), so its address is a futex word.
static_assert(sizeof(std::atomic<std::uint32_t>) == 4);
void futex_wait(const std::atomic<std::uint32_t>& word, std::uint32_t old, const timespec* timeout = nullptr) {
  syscall(SYS_futex, reinterpret_cast<const std::uint32_t*>(&word), FUTEX_WAIT_PRIVATE, old, timeout, nullptr, 0);
}
void futex_wake_all(const std::atomic<std::uint32_t>& word) {
  syscall(SYS_futex, reinterpret_cast<const std::uint32_t*>(&word), FUTEX_WAKE_PRIVATE, INT_MAX, nullptr, nullptr, 0);
}

// Spins while `word` equals `old` for up to `spin_us` (kSpinMicroseconds), then blocks until it changes.
// `waiters` counts the threads that may be blocked, so that a store with no one blocked skips the
// wake-up syscall (both sides seq_cst: the waiter's increment is ordered before its re-check, the
// storer's store before its read of the count).
// With a `give_up` time: returns false if the word still equals `old` then (true once it changed).
using Clock = std::chrono::steady_clock;
bool spin_then_wait(const std::atomic<std::uint32_t>& word, std::uint32_t old, std::atomic<int>& waiters,
                    Clock::time_point give_up = Clock::time_point::max(),
                    int spin_us = WorkerPool::kSpinMicroseconds) {
  const auto spin_end = Clock::now() + std::chrono::microseconds(spin_us);
  for (unsigned i = 1;; ++i) {
    if (word.load(std::memory_order_acquire) != old) return true;
    cpu_relax();
    if ((i & 63) == 0 && Clock::now() >= spin_end) break;
  }
  waiters.fetch_add(1, std::memory_order_seq_cst);
  bool changed = true;
  while (word.load(std::memory_order_seq_cst) == old) {  // futex_wait returns on a wake, a change, EINTR or the timeout
    if (give_up == Clock::time_point::max()) {
      futex_wait(word, old);
      continue;
    }
    const auto left = give_up - Clock::now();
    if (left <= Clock::duration::zero()) {
      changed = false;
      break;
    }
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
    const timespec timeout{time_t(ns / 1000000000), long(ns % 1000000000)};
    futex_wait(word, old, &timeout);
  }
  waiters.fetch_sub(1, std::memory_order_relaxed);
  return changed;
}

void wake_waiters(const std::atomic<std::uint32_t>& word, const std::atomic<int>& waiters) {
  if (waiters.load(std::memory_order_seq_cst) > 0) futex_wake_all(word);
}

}  // namespace

WorkerPool::WorkerPool(int threads) : threads_(threads < 1 ? 1 : threads), parts_(std::size_t(threads_)) {
  if (threads_ > 1) {
    caller_thread_ = pthread_self();
    watches_stalls_ = pthread_getcpuclockid(caller_thread_, &caller_clock_) == 0 && caller_cpu_ns() >= 0;
    caller_mask_.resize(sizeof(cpu_set_t));
  }
  workers_.reserve(std::size_t(threads_ - 1));
  // Workers start from generation 0, whenever their thread actually starts: a job (or the stop)
  // published before that is then seen at once, not waited past.
  for (int i = 1; i < threads_; ++i) workers_.emplace_back([this, i] { worker_loop(std::size_t(i)); });
  if (watches_stalls_) {
    worker_clocks_.resize(workers_.size());
    for (std::size_t i = 0; i < workers_.size(); ++i)
      if (pthread_getcpuclockid(workers_[i].native_handle(), &worker_clocks_[i]) != 0) watches_stalls_ = false;
  }
}

// The workers on every CPU the process may use (the main thread's set and the caller's) except the
// one the caller is on now, left alone when that leaves none; the caller is never moved. Called
// from `run` when the caller's CPU changed.
void WorkerPool::keep_workers_off(int caller_cpu) noexcept {
  workers_kept_off_ = caller_cpu;
  cpu_set_t allowed, main_thread;
  CPU_ZERO(&allowed);
  CPU_ZERO(&main_thread);
  if (pthread_getaffinity_np(pthread_self(), sizeof allowed, &allowed) != 0) return;
  if (sched_getaffinity(getpid(), sizeof main_thread, &main_thread) == 0) CPU_OR(&allowed, &allowed, &main_thread);
  cpu_set_t others = allowed;
  if (caller_cpu >= 0 && caller_cpu < CPU_SETSIZE) CPU_CLR(caller_cpu, &others);
  if (CPU_COUNT(&others) == 0) {  // the caller may use one CPU only: leave the workers where they are
    pinned_ = false;
    return;
  }
  bool ok = true;
  for (std::thread& t : workers_) ok = pthread_setaffinity_np(t.native_handle(), sizeof others, &others) == 0 && ok;
  pinned_ = ok;
}

// Every worker (or only worker `only`: the stalled one a watch found) onto `cpu` (the
// caller's): a runnable worker not running there is migrated at once. The next run's check of the
// caller's CPU finds workers_kept_off_ unset and puts them back.
void WorkerPool::bring_workers_to(int cpu, std::size_t only) noexcept {
  workers_kept_off_ = -1;
  ++rescues_;
  if (cpu < 0 || cpu >= CPU_SETSIZE) return;
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  for (std::size_t i = 0; i < workers_.size(); ++i)
    if (only == kAllWorkers || i == only) pthread_setaffinity_np(workers_[i].native_handle(), sizeof one, &one);
}

WorkerPool::~WorkerPool() {
  stop_.store(true, std::memory_order_seq_cst);
  generation_.fetch_add(1, std::memory_order_seq_cst);
  wake_waiters(generation_, generation_waiters_);
  for (std::thread& t : workers_) t.join();
}

namespace {
thread_local std::unique_ptr<WorkerPool> this_thread_pool;
}

WorkerPool& WorkerPool::for_this_thread(int threads) {
  std::unique_ptr<WorkerPool>& pool = this_thread_pool;
  if (!pool || pool->threads() != threads) {
    pool.reset();  // the old team stops before the new one starts
    pool = std::make_unique<WorkerPool>(threads);
  }
  return *pool;
}

namespace {
constexpr std::uint64_t part_word(std::uint32_t generation, std::size_t front, std::size_t back) {
  return std::uint64_t(generation) << 32 | std::uint64_t(front) << 16 | std::uint64_t(back);
}
}  // namespace

// One chunk from the front (the owner) or the back (a thief) of `part`, if that part belongs to
// `generation` and is not empty.
bool WorkerPool::claim(std::size_t part, bool from_back, std::uint32_t generation, std::size_t& chunk) noexcept {
  std::atomic<std::uint64_t>& word = parts_[part].word;
  std::uint64_t w = word.load(std::memory_order_acquire);
  for (;;) {
    if (std::uint32_t(w >> 32) != generation) return false;  // another job now: not ours to claim
    const std::size_t front = (w >> 16) & 0xffffu, back = w & 0xffffu;
    if (front >= back) return false;
    const std::uint64_t next = from_back ? part_word(generation, front, back - 1) : part_word(generation, front + 1, back);
    if (word.compare_exchange_weak(w, next, std::memory_order_acq_rel, std::memory_order_acquire)) {
      chunk = from_back ? back - 1 : front;
      return true;
    }
  }
}

bool WorkerPool::run_chunks(std::uint32_t generation, std::size_t self) noexcept {
  bool ran = false;
  std::size_t victim = self;  // the own part first, then the others in turn
  for (std::size_t tried = 0; tried < parts_.size();) {
    std::size_t c;
    if (!claim(victim, victim != self, generation, c)) {
      victim = (victim + 1) % parts_.size();
      ++tried;
      continue;
    }
    // Claimed: the job cannot change before this chunk is counted, so these are its values.
    const std::size_t total = total_.load(std::memory_order_relaxed), chunks = chunks_.load(std::memory_order_relaxed);
    parts_[self].busy.store(1, std::memory_order_relaxed);
    body_(ctx_, total * c / chunks, total * (c + 1) / chunks);
    parts_[self].busy.store(0, std::memory_order_relaxed);
    ran = true;
    if (chunks_done_.fetch_add(1, std::memory_order_seq_cst) + 1 == std::uint32_t(chunks)) wake_waiters(chunks_done_, done_waiters_);
  }
  return ran;
}

void WorkerPool::worker_loop(std::size_t self) {
  std::uint32_t seen = 0;
  int spin_us = kSpinMicroseconds;
  for (;;) {
    spin_then_wait(generation_, seen, generation_waiters_, Clock::time_point::max(), spin_us);
    if (stop_.load(std::memory_order_acquire)) return;
    seen = generation_.load(std::memory_order_acquire);
    run_chunks(seen, self);
    // Having moved the caller here, block at once: this CPU is the caller's now.
    spin_us = watches_stalls_ && watch_caller(seen) ? 0 : kSpinMicroseconds;
  }
}

namespace {
long long cpu_clock_ns(clockid_t clock) noexcept {
  timespec t{};
  if (clock_gettime(clock, &t) != 0) return -1;
  return (long long)t.tv_sec * 1000000000LL + t.tv_nsec;
}
}  // namespace

long long WorkerPool::caller_cpu_ns() const noexcept { return cpu_clock_ns(caller_clock_); }

// The caller with no chunk left while workers still run theirs: it spins (keeping
// its CPU for a worker it may move there) in windows of kWatchMicroseconds, for at most
// kWatchLimitMicroseconds; a worker inside a chunk whose CPU time advanced by less than half a
// window is waiting for its CPU behind a neighbour: it is moved to the caller's CPU, and the caller
// then blocks at once to give it that CPU. After the limit it blocks (spinning kSpinMicroseconds
// first) like every other wait.
void WorkerPool::wait_moving_stalled_workers(std::uint32_t chunks) noexcept {
  constexpr std::size_t kMaxWatched = 16;
  long long before[kMaxWatched];
  bool busy_before[kMaxWatched];
  const std::size_t watched = workers_.size() < kMaxWatched ? workers_.size() : kMaxWatched;
  const auto give_up = Clock::now() + std::chrono::microseconds(kWatchLimitMicroseconds);
  for (std::size_t i = 0; i < watched; ++i) {
    busy_before[i] = parts_[i + 1].busy.load(std::memory_order_relaxed);
    before[i] = cpu_clock_ns(worker_clocks_[i]);
  }
  // Wall time read after the CPU times at a window's start and before them at its end, so that a
  // delay of the watcher itself between the reads can only make a worker look more running.
  auto t0 = Clock::now();
  bool moved = false;
  while (!moved && t0 < give_up) {
    const auto window_end = t0 + std::chrono::microseconds(kWatchMicroseconds);
    for (unsigned k = 1;; ++k) {
      if (chunks_done_.load(std::memory_order_acquire) == chunks) return;
      cpu_relax();
      if ((k & 63) == 0 && Clock::now() >= window_end) break;
    }
    const auto t1 = Clock::now();
    const long long wall = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
    for (std::size_t i = 0; i < watched; ++i) {
      const bool busy = parts_[i + 1].busy.load(std::memory_order_relaxed);
      const long long now = cpu_clock_ns(worker_clocks_[i]);
      // Inside a chunk at both ends of the window (one that started a chunk within it may have
      // been asleep before), and running less than half of it.
      const bool stalled = now >= 0 && before[i] >= 0 && busy && busy_before[i] && 2 * (now - before[i]) < wall;
      busy_before[i] = busy;
      std::uint32_t idle = 0;  // one move at a time in the team: a worker may be moving the caller
      if (stalled && team_move_.compare_exchange_strong(idle, 1, std::memory_order_seq_cst)) {
        bring_workers_to(workers_kept_off_ >= 0 ? workers_kept_off_ : sched_getcpu(), i);
        team_move_.store(0, std::memory_order_seq_cst);
        wake_waiters(team_move_, move_waiters_);
        moved = true;
      }
      before[i] = now;
    }
    t0 = Clock::now();
  }
  for (;;) {
    const std::uint32_t done = chunks_done_.load(std::memory_order_acquire);
    if (done == chunks) return;
    spin_then_wait(chunks_done_, done, done_waiters_, Clock::time_point::max(), moved ? 0 : kSpinMicroseconds);
  }
}

// A worker with no chunk left of job `generation`, while the caller is still inside that job's
// `run`: every kWatchMicroseconds, if the caller should be running (the job is done, so it was
// woken or is about to see it; or it is not blocked in its wait, so it is running a chunk or
// spinning) but its CPU time advanced by less than half the wall time, it is waiting for a CPU:
// move it here. Gives up when the caller leaves `run`, a new job or the stop comes, the caller
// blocks waiting for another worker, or after kWatchLimitMicroseconds.
bool WorkerPool::watch_caller(std::uint32_t generation) noexcept {
  if (!job_watchable_.load(std::memory_order_relaxed)) return false;
  const auto give_up = Clock::now() + std::chrono::microseconds(kWatchLimitMicroseconds);
  // The caller should be running: the job is done (it was woken, or is about to see it), or it is
  // not blocked in its wait (it runs a chunk or spins). Checked at both ends of a window.
  auto caller_should_run = [this] {
    return chunks_done_.load(std::memory_order_acquire) == std::uint32_t(chunks_.load(std::memory_order_relaxed)) ||
           done_waiters_.load(std::memory_order_acquire) == 0;
  };
  bool should_run_before = caller_should_run();
  long long c0 = caller_cpu_ns();
  if (c0 < 0) return false;
  auto t0 = Clock::now();  // after the CPU time at a window's start, before it at its end (as above)
  for (;;) {
    const auto window_end = t0 + std::chrono::microseconds(kWatchMicroseconds);
    for (unsigned i = 1;; ++i) {
      if (generation_.load(std::memory_order_acquire) != generation ||
          caller_left_.load(std::memory_order_acquire) == generation)
        return false;
      // The caller blocked on another worker's chunk (3 threads or more): that worker watches it.
      if (done_waiters_.load(std::memory_order_acquire) > 0 &&
          chunks_done_.load(std::memory_order_acquire) != std::uint32_t(chunks_.load(std::memory_order_relaxed)))
        return false;
      cpu_relax();
      if ((i & 63) == 0 && Clock::now() >= window_end) break;
    }
    const auto t1 = Clock::now();
    const bool should_run = caller_should_run();
    const long long c1 = caller_cpu_ns();
    if (c1 < 0) return false;
    const long long wall = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
    if (should_run && should_run_before && 2 * (c1 - c0) < wall) return move_caller_here(generation);
    if (t1 >= give_up) return false;
    should_run_before = should_run;
    c0 = c1;
    t0 = Clock::now();
  }
}

// Pins the caller to this worker's CPU if it is still inside job `generation`'s `run` and its
// affinity allows this CPU (and another: a caller pinned to one CPU is left alone). The caller's
// end of `run` (finish_caller_move) sees team_move_ != 0: a seq_cst compare-exchange here, then
// the load of caller_left_, against the caller's store of caller_left_, then its load of
// team_move_. Generation read after caller_left_: if it is still `generation`, caller_left_
// could not yet be later than it.
bool WorkerPool::move_caller_here(std::uint32_t generation) noexcept {
  std::uint32_t idle = 0;
  if (!team_move_.compare_exchange_strong(idle, 1, std::memory_order_seq_cst)) return false;
  const std::uint32_t left = caller_left_.load(std::memory_order_seq_cst);
  const std::uint32_t current = generation_.load(std::memory_order_seq_cst);
  bool moved = false, here = false;
  const int cpu = sched_getcpu();
  if (left != generation && current == generation && cpu == caller_cpu_.load(std::memory_order_relaxed)) {
    here = true;  // the caller waits for this very CPU (the worker was moved to it): block, and it runs
  } else if (left != generation && current == generation) {
    cpu_set_t before;
    CPU_ZERO(&before);
    if (cpu >= 0 && cpu < CPU_SETSIZE && pthread_getaffinity_np(caller_thread_, sizeof before, &before) == 0 &&
        CPU_ISSET(cpu, &before) && CPU_COUNT(&before) > 1) {
      std::memcpy(caller_mask_.data(), &before, sizeof before);
      cpu_set_t one;
      CPU_ZERO(&one);
      CPU_SET(cpu, &one);
      moved = pthread_setaffinity_np(caller_thread_, sizeof one, &one) == 0;
    }
  }
  team_move_.store(moved ? 2 : 0, std::memory_order_seq_cst);
  wake_waiters(team_move_, move_waiters_);
  if (moved) caller_moves_.fetch_add(1, std::memory_order_relaxed);
  return moved || here;
}

// The caller, done with job `caller_left_`: waits out a move in progress, then gives itself back
// the affinity it had (it runs on a CPU of that set, so nothing migrates).
void WorkerPool::finish_caller_move() noexcept {
  if (team_move_.load(std::memory_order_seq_cst) == 0) return;
  spin_then_wait(team_move_, 1, move_waiters_);
  if (team_move_.load(std::memory_order_acquire) == 2) {
    cpu_set_t before;
    std::memcpy(&before, caller_mask_.data(), sizeof before);
    pthread_setaffinity_np(pthread_self(), sizeof before, &before);
    caller_cpu_.store(sched_getcpu(), std::memory_order_relaxed);
  }
  team_move_.store(0, std::memory_order_seq_cst);
}

void WorkerPool::run(std::size_t total, std::size_t chunks, Body body, void* ctx) noexcept {
  if (total == 0) return;
  if (chunks > total) chunks = total;
  if (chunks < 1) chunks = 1;
  if (chunks > kMaxChunks) chunks = kMaxChunks;
  if (threads_ <= 1 || chunks == 1) {
    body(ctx, 0, total);
    return;
  }
  const int cpu = sched_getcpu();  // the vDSO: no system call
  caller_cpu_.store(cpu, std::memory_order_relaxed);
  if (cpu != workers_kept_off_) keep_workers_off(cpu);
  const std::uint32_t generation = generation_.load(std::memory_order_relaxed) + 1;
  // Every part of the previous job is empty (run returned only when all its chunks were done), so
  // nobody can claim against these fields while they are rewritten; the new words carry the new
  // generation, so a compare-exchange prepared on an old word fails.
  body_ = body;
  ctx_ = ctx;
  total_.store(total, std::memory_order_relaxed);
  chunks_.store(chunks, std::memory_order_relaxed);
  chunks_done_.store(0, std::memory_order_relaxed);
  job_watchable_.store(watches_stalls_ && pthread_equal(pthread_self(), caller_thread_), std::memory_order_relaxed);
  const std::size_t parts = parts_.size();
  for (std::size_t i = 0; i < parts; ++i)
    parts_[i].word.store(part_word(generation, chunks * i / parts, chunks * (i + 1) / parts), std::memory_order_release);
  generation_.store(generation, std::memory_order_seq_cst);
  wake_waiters(generation_, generation_waiters_);
  run_chunks(generation, 0);
  // The chunks claimed by workers: wait for the last one (spin, then block). Kept off the caller's
  // CPU, a worker that finishes no chunk for kRescueMicroseconds is most likely preempted by a
  // neighbour on its own CPU, where it would wait out the neighbour's time slice: it is moved to the
  // caller's CPU, which the caller leaves idle while it waits, and the next run puts it back.
  const bool may_rescue = pinned_;
  if (watches_stalls_ && may_rescue && workers_kept_off_ >= 0) {
    wait_moving_stalled_workers(std::uint32_t(chunks));
    caller_left_.store(generation, std::memory_order_seq_cst);
    finish_caller_move();
    return;
  }
  for (;;) {
    const std::uint32_t done = chunks_done_.load(std::memory_order_acquire);
    if (done == std::uint32_t(chunks)) break;
    if (!may_rescue || workers_kept_off_ < 0) {
      spin_then_wait(chunks_done_, done, done_waiters_);
      continue;
    }
    if (!spin_then_wait(chunks_done_, done, done_waiters_, Clock::now() + std::chrono::microseconds(kRescueMicroseconds)))
      bring_workers_to(workers_kept_off_);
  }
  if (watches_stalls_) {
    caller_left_.store(generation, std::memory_order_seq_cst);
    finish_caller_move();
  }
}

}  // namespace fusion
