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

// Blocks (n tile, m tile) ordered part-major: the m tiles cut into `parts` contiguous parts, each
// part's blocks contiguous and panel-major inside (parts = 1: plain panel-major).
struct PartedBlocks {
  std::size_t m_tiles, n_tiles, parts;
  std::size_t count() const { return m_tiles * n_tiles; }
  void block(std::size_t b, std::size_t& nt, std::size_t& mt) const {
    std::size_t p = 0;
    while (p + 1 < parts && b >= n_tiles * (m_tiles * (p + 1) / parts)) ++p;
    const std::size_t m_begin = m_tiles * p / parts, m_count = m_tiles * (p + 1) / parts - m_begin;
    const std::size_t local = b - n_tiles * m_begin;
    nt = local / m_count;
    mt = m_begin + local % m_count;
  }
};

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
