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
// part's blocks contiguous and panel-major inside (parts = 1: plain panel-major). With parts = the
// thread count, part i is worker-pool thread i's own part, so a thread keeps one image region from
// layer to layer; each thread then reads all the layer's weights, so layers use it only while
// their (packed) weights fit these budgets (chosen, not tuned: the paper network's early layers are
// far below them, conv4 (2.4 MB) and the bf16 Winograd conv4_1 / conv5_1 (8.4 MB) above):
inline constexpr std::size_t kRegionFirstMaxWeightBytes = std::size_t(1) << 20;           // direct convolutions
inline constexpr std::size_t kRegionFirstMaxWinogradWeightBytes = std::size_t(9) << 19;  // bf16 Winograd U (4.5 MB)
inline std::size_t region_parts(int threads, std::size_t weight_bytes, std::size_t budget) {
  return threads > 1 && weight_bytes <= budget ? std::size_t(threads) : 1;
}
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
