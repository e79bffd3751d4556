// Splitting [0, total) into one contiguous block per thread, the way every operator threads.
//
// One thread: a plain call, no OpenMP region (a serialised region allocates its team each time).
// Several: always the full team, block t = [total·t/n, total·(t+1)/n); a constant team size lets
// libgomp reuse its team, so a frame loop allocates nothing, and which thread computes an item
// never changes its arithmetic.
#pragma once

#include <omp.h>

#include <cstddef>

namespace fusion {

template <class Fn>  // Fn: void(std::size_t begin, std::size_t end)
void parallel_blocks(int threads, std::size_t total, const Fn& fn) {
  if (threads <= 1) {
    fn(std::size_t{0}, total);
    return;
  }
#pragma omp parallel num_threads(threads)
  {
    const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t n = static_cast<std::size_t>(omp_get_num_threads());
    fn(total * t / n, total * (t + 1) / n);
  }
}

}  // namespace fusion
