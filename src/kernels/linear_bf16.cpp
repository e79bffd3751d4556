// The bf16 Linear operator: rounds the weights once, the input per call, and splits rows over
// threads (see linear_bf16.hpp).
#include "fusion/kernels/linear_bf16.hpp"

#include <cstring>
#include <stdexcept>

#include "fusion/kernels/conv2d_bf16.hpp"
#include "fusion/kernels/parallel_blocks.hpp"

namespace fusion {
namespace {

// float_to_bf16's rounding (to nearest even) inline, so that the per-call loop vectorizes.
inline std::uint16_t round_to_bf16(float f) {
  std::uint32_t bits;
  std::memcpy(&bits, &f, 4);
  bits += 0x7fffu + ((bits >> 16) & 1u);
  return static_cast<std::uint16_t>(bits >> 16);
}

}  // namespace

LinearBf16::LinearBf16(const Bf16KernelTable& kernels, std::size_t out, std::size_t in, const float* weight,
                       const float* bias, Activation activation, float slope)
    : kernels_(&kernels), out_(out), in_(in), row_stride_((in + 31) / 32 * 32), activation_(activation), slope_(slope),
      weight_((out * row_stride_ + 1) / 2), bias_(out), input_((row_stride_ + 1) / 2) {
  if (!kernels.linear) throw std::invalid_argument("LinearBf16: this kernel path has no bf16 Linear");
  auto* w = reinterpret_cast<std::uint16_t*>(weight_.data());
  std::memset(w, 0, out * row_stride_ * sizeof(std::uint16_t));
  for (std::size_t r = 0; r < out; ++r)
    for (std::size_t k = 0; k < in; ++k) w[r * row_stride_ + k] = float_to_bf16(weight[r * in + k]);
  if (bias && out) std::memcpy(bias_.data(), bias, out * sizeof(float));
  if (row_stride_) std::memset(input_.data(), 0, row_stride_ * sizeof(std::uint16_t));
}

void LinearBf16::run(const float* x, float* y, int threads) const {
  auto* xb = reinterpret_cast<std::uint16_t*>(input_.data());
  for (std::size_t k = 0; k < in_; ++k) xb[k] = round_to_bf16(x[k]);
  const std::size_t groups = (out_ + 3) / 4;
  auto run_groups = [&](std::size_t g0, std::size_t g1) {
    const std::size_t r0 = g0 * 4, r1 = g1 * 4 < out_ ? g1 * 4 : out_;
    if (r0 >= r1) return;
    const Bf16LinearArgs args{reinterpret_cast<const std::uint16_t*>(weight_.data()), row_stride_, xb, in_,
                              bias_.data(), y, r0, r1, activation_, slope_};
    kernels_->linear(args);
  };
  parallel_blocks(threads, groups, run_groups);
}

}  // namespace fusion
