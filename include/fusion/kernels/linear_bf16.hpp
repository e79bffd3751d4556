// The bf16 Linear layer at batch 1 (the bf16 precision's camera.fc and laser.fc): y = act(W x + b)
// with W rounded to bf16 once at construction and x rounded to bf16 per call, products summed in
// fp32 by `vdpbf16ps` (AVX512_BF16 only: bf16_kernels() is null elsewhere). Half the weight bytes
// of the fp32 Linear, which is memory-bound at batch 1 (each weight is read once per frame).
//
//   weight_ [out][row_stride] bf16, row_stride = in rounded up to 32, zero past in
//   input_  [in] bf16, the call's x rounded (the object's scratch: one run at a time)
//   rows split over threads in groups of four, as linear.hpp: results do not depend on the split
#pragma once

#include <cstddef>
#include <cstdint>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/kernel_table.hpp"

namespace fusion {

class LinearBf16 {
 public:
  LinearBf16() = default;
  // weight: [out][in] fp32, rounded to bf16; bias: [out] (kept fp32) or nullptr for zero.
  LinearBf16(const Bf16KernelTable& kernels, std::size_t out, std::size_t in, const float* weight, const float* bias,
             Activation activation, float slope = 0.0f);

  // x: [in] fp32, y: [out]; may not alias. Not reentrant (x is rounded into the object's scratch).
  void run(const float* x, float* y, int threads) const;

  std::size_t out_features() const { return out_; }
  std::size_t in_features() const { return in_; }

 private:
  const Bf16KernelTable* kernels_ = nullptr;
  std::size_t out_ = 0, in_ = 0, row_stride_ = 0;
  Activation activation_ = Activation::none;
  float slope_ = 0.0f;
  AlignedFloats weight_;  // raw storage: [out][row_stride_] bf16
  AlignedFloats bias_;    // [out]
  mutable AlignedFloats input_;  // raw storage: [row_stride_] bf16
};

}  // namespace fusion
