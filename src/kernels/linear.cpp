// Linear operator: copies the weights once and splits rows over threads (see linear.hpp).
#include "fusion/kernels/linear.hpp"

#include "fusion/kernels/parallel_blocks.hpp"

#include <cstring>

namespace fusion {

Linear::Linear(const KernelTable& kernels, std::size_t out, std::size_t in, const float* weight,
               const float* bias, Activation activation, float slope)
    : kernels_(&kernels), out_(out), in_(in), activation_(activation), slope_(slope),
      weight_(out * in), bias_(out) {
  if (out != 0 && in != 0) std::memcpy(weight_.data(), weight, out * in * sizeof(float));
  if (bias && out) std::memcpy(bias_.data(), bias, out * sizeof(float));
}

void Linear::run(const float* x, float* y, int threads) const {
  // Rows in groups of 4; each thread takes a contiguous range. Per-row arithmetic does not depend
  // on the split, so results are identical for any thread count.
  const std::size_t groups = (out_ + 3) / 4;
  auto run_groups = [&](std::size_t g0, std::size_t g1) {
    const std::size_t r0 = g0 * 4, r1 = g1 * 4 < out_ ? g1 * 4 : out_;
    if (r0 >= r1) return;
    LinearArgs args{weight_.data(), in_, x, in_, bias_.data(), y, r0, r1, activation_, slope_};
    kernels_->linear(args);
  };
  parallel_blocks(threads, groups, run_groups);
}

}  // namespace fusion
