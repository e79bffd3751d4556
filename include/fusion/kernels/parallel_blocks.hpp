// Splitting [0, total) over the calling thread's WorkerPool, the way every operator threads.
//
// One thread: a plain call. Several: [0, total) is cut into up to kChunksPerThread chunks per thread
// (contiguous, in order), claimed dynamically by whichever thread of the pool is running
// (worker_pool.hpp): a worker that another process keeps off its core leaves its share to the
// others instead of stalling the layer. Items are independent, so which thread computes an item
// never changes its arithmetic (1 and 2 threads are bit-identical, ctest golden / odometer).
#pragma once

#include <cstddef>

#include "fusion/kernels/worker_pool.hpp"

namespace fusion {

inline constexpr std::size_t kChunksPerThread = 8;

template <class Fn>  // Fn: void(std::size_t begin, std::size_t end)
void parallel_blocks(int threads, std::size_t total, const Fn& fn) {
  if (threads <= 1 || total <= 1) {
    fn(std::size_t{0}, total);
    return;
  }
  auto body = [](void* ctx, std::size_t begin, std::size_t end) { (*static_cast<const Fn*>(ctx))(begin, end); };
  WorkerPool::for_this_thread(threads).run(total, std::size_t(threads) * kChunksPerThread, body,
                                           const_cast<Fn*>(&fn));
}

}  // namespace fusion
