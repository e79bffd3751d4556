// WorkerPool (see worker_pool.hpp): a part of the chunks per thread, claimed from its front by its
// owner and stolen from its back by the others; spin-then-block waits.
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
#include <stdexcept>
#include <string>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace fusion {

namespace {

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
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

// Spins while `word` equals `old` for up to kSpinMicroseconds, then blocks until it changes.
// `waiters` counts the threads that may be blocked, so that a store with no one blocked skips the
// wake-up syscall (both sides seq_cst: the waiter's increment is ordered before its re-check, the
// storer's store before its read of the count).
// With a `give_up` time: returns false if the word still equals `old` then (true once it changed).
using Clock = std::chrono::steady_clock;
bool spin_then_wait(const std::atomic<std::uint32_t>& word, std::uint32_t old, std::atomic<int>& waiters,
                    Clock::time_point give_up = Clock::time_point::max()) {
  const auto spin_end = Clock::now() + std::chrono::microseconds(WorkerPool::kSpinMicroseconds);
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

std::string_view thread_pinning_name(ThreadPinning pinning) {
  switch (pinning) {
    case ThreadPinning::none: return "none";
    case ThreadPinning::distinct_cpus: return "distinct-cpus";
    case ThreadPinning::workers_off_caller_cpu: return "workers-off-caller-cpu";
  }
  return "unknown";
}

ThreadPinning parse_thread_pinning(std::string_view name) {
  for (ThreadPinning p : {ThreadPinning::none, ThreadPinning::distinct_cpus, ThreadPinning::workers_off_caller_cpu})
    if (name == thread_pinning_name(p)) return p;
  throw std::invalid_argument("thread pinning: expected none, distinct-cpus or workers-off-caller-cpu, found '" +
                              std::string(name) + "'");
}

WorkerPool::WorkerPool(int threads, ThreadPinning pinning)
    : threads_(threads < 1 ? 1 : threads), pinning_(pinning), parts_(std::size_t(threads_)) {
  workers_.reserve(std::size_t(threads_ - 1));
  // Workers start from generation 0, whenever their thread actually starts: a job (or the stop)
  // published before that is then seen at once, not waited past.
  for (int i = 1; i < threads_; ++i) workers_.emplace_back([this, i] { worker_loop(std::size_t(i)); });
  if (pinning_ == ThreadPinning::distinct_cpus && threads_ > 1) pin_threads();
}

// The caller on its current CPU, worker i on the i-th allowed CPU after it (in the order of the
// caller's allowed set, wrapping); nothing when fewer CPUs are allowed than there are threads.
void WorkerPool::pin_threads() {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (pthread_getaffinity_np(pthread_self(), sizeof allowed, &allowed) != 0) return;
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &allowed)) cpus.push_back(c);
  if (cpus.size() < std::size_t(threads_)) return;
  const int current = sched_getcpu();
  std::size_t first = 0;
  for (std::size_t i = 0; i < cpus.size(); ++i)
    if (cpus[i] == current) first = i;
  auto pin = [&](pthread_t thread, std::size_t k) {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpus[(first + k) % cpus.size()], &one);
    return pthread_setaffinity_np(thread, sizeof one, &one) == 0;
  };
  caller_affinity_.resize(sizeof allowed);
  std::memcpy(caller_affinity_.data(), &allowed, sizeof allowed);
  bool ok = pin(pthread_self(), 0);
  for (std::size_t i = 0; i < workers_.size(); ++i) ok = pin(workers_[i].native_handle(), i + 1) && ok;
  pinned_ = ok;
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

// Every worker onto `cpu` (the caller's): a runnable worker not running there is migrated at once.
// The next run's check of the caller's CPU finds workers_kept_off_ unset and puts them back.
void WorkerPool::bring_workers_to(int cpu) noexcept {
  workers_kept_off_ = -1;
  ++rescues_;
  if (cpu < 0 || cpu >= CPU_SETSIZE) return;
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  for (std::thread& t : workers_) pthread_setaffinity_np(t.native_handle(), sizeof one, &one);
}

WorkerPool::~WorkerPool() {
  stop_.store(true, std::memory_order_seq_cst);
  generation_.fetch_add(1, std::memory_order_seq_cst);
  wake_waiters(generation_, generation_waiters_);
  for (std::thread& t : workers_) t.join();
  if (!caller_affinity_.empty()) {  // destroyed on the thread that created it (for_this_thread)
    cpu_set_t before;
    std::memcpy(&before, caller_affinity_.data(), sizeof before);
    pthread_setaffinity_np(pthread_self(), sizeof before, &before);
  }
}

namespace {
thread_local std::unique_ptr<WorkerPool> this_thread_pool;
}

WorkerPool& WorkerPool::for_this_thread(int threads) {
  const ThreadPinning pinning = this_thread_pool ? this_thread_pool->pinning() : ThreadPinning::none;
  return for_this_thread(threads, pinning);
}

WorkerPool& WorkerPool::for_this_thread(int threads, ThreadPinning pinning) {
  std::unique_ptr<WorkerPool>& pool = this_thread_pool;
  if (!pool || pool->threads() != threads || pool->pinning() != pinning) {
    pool.reset();  // restores the caller's affinity first, so the new pool starts from it
    pool = std::make_unique<WorkerPool>(threads, pinning);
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
    body_(ctx_, total * c / chunks, total * (c + 1) / chunks);
    ran = true;
    if (chunks_done_.fetch_add(1, std::memory_order_seq_cst) + 1 == std::uint32_t(chunks)) wake_waiters(chunks_done_, done_waiters_);
  }
  return ran;
}

void WorkerPool::worker_loop(std::size_t self) {
  std::uint32_t seen = 0;
  for (;;) {
    spin_then_wait(generation_, seen, generation_waiters_);
    if (stop_.load(std::memory_order_acquire)) return;
    seen = generation_.load(std::memory_order_acquire);
    run_chunks(seen, self);
  }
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
  if (pinning_ == ThreadPinning::workers_off_caller_cpu) {
    const int cpu = sched_getcpu();  // the vDSO: no system call
    if (cpu != workers_kept_off_) keep_workers_off(cpu);
  }
  const std::uint32_t generation = generation_.load(std::memory_order_relaxed) + 1;
  // Every part of the previous job is empty (run returned only when all its chunks were done), so
  // nobody can claim against these fields while they are rewritten; the new words carry the new
  // generation, so a compare-exchange prepared on an old word fails.
  body_ = body;
  ctx_ = ctx;
  total_.store(total, std::memory_order_relaxed);
  chunks_.store(chunks, std::memory_order_relaxed);
  chunks_done_.store(0, std::memory_order_relaxed);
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
  const bool may_rescue = pinning_ == ThreadPinning::workers_off_caller_cpu && pinned_;
  for (;;) {
    const std::uint32_t done = chunks_done_.load(std::memory_order_acquire);
    if (done == std::uint32_t(chunks)) return;
    if (!may_rescue || workers_kept_off_ < 0) {
      spin_then_wait(chunks_done_, done, done_waiters_);
      continue;
    }
    if (!spin_then_wait(chunks_done_, done, done_waiters_, Clock::now() + std::chrono::microseconds(kRescueMicroseconds)))
      bring_workers_to(workers_kept_off_);
  }
}

}  // namespace fusion
