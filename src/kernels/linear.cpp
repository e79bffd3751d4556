// The Linear operator: stores the weights in its element type once, rounds the input per call in
// bf16, and splits rows over threads (see linear.hpp).
#include "fusion/kernels/linear.hpp"

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include "fusion/kernels/parallel_blocks.hpp"
#include "kernels/kernel_table.hpp"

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

Linear::Linear(const KernelTable& kernels, std::size_t out, std::size_t in, const float* weight, const float* bias,
               Activation activation, float slope, ElementType element)
    : element_(element), out_(out), in_(in), activation_(activation), slope_(slope), bias_(out) {
  if (element == ElementType::int8)
    throw std::invalid_argument("Linear: element type int8: expected f32 or bf16 (the int8 precision keeps its Linear "
                                "layers in fp32)");
  const ElementKernels& k = kernels.of(element);
  if (!k.runs || !k.linear)
    throw std::invalid_argument("Linear " + std::string(element_type_name(element)) +
                                ": expected a CPU with AVX512_BF16 on the avx512 path, found the " +
                                std::string(isa_name(kernels.isa)) + " path without it");
  kernel_ = k.linear.fn;
  kernel_name_ = k.linear.name;
  if (bias && out) std::memcpy(bias_.data(), bias, out * sizeof(float));
  switch (element) {
    case ElementType::f32:
      row_stride_ = in;
      weight_ = AlignedFloats(out * in);
      if (out != 0 && in != 0) std::memcpy(weight_.data(), weight, out * in * sizeof(float));
      return;
    case ElementType::bf16: {
      row_stride_ = (in + 31) / 32 * 32;
      weight_ = AlignedFloats((out * row_stride_ + 1) / 2);
      input_ = AlignedFloats((row_stride_ + 1) / 2);
      auto* w = reinterpret_cast<std::uint16_t*>(weight_.data());
      std::memset(w, 0, out * row_stride_ * sizeof(std::uint16_t));
      for (std::size_t r = 0; r < out; ++r)
        for (std::size_t k = 0; k < in; ++k) w[r * row_stride_ + k] = float_to_bf16(weight[r * in + k]);
      if (row_stride_) std::memset(input_.data(), 0, row_stride_ * sizeof(std::uint16_t));
      return;
    }
    case ElementType::int8: break;
  }
}

void Linear::run(const float* x, float* y, int threads) const {
  const void* input = x;
  if (element_ == ElementType::bf16) {
    auto* scratch = reinterpret_cast<std::uint16_t*>(input_.data());
    for (std::size_t k = 0; k < in_; ++k) scratch[k] = round_to_bf16(x[k]);
    input = scratch;
  }
  const std::size_t groups = (out_ + 3) / 4;
  auto run_groups = [&](std::size_t g0, std::size_t g1) {
    const std::size_t r0 = g0 * 4, r1 = g1 * 4 < out_ ? g1 * 4 : out_;
    if (r0 >= r1) return;
    kernel_(LinearArgs{weight_.data(), row_stride_, input, in_, bias_.data(), y, r0, r1, activation_, slope_});
  };
  parallel_blocks(threads, groups, run_groups);
}

}  // namespace fusion
