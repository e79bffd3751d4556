// Linear layer at batch 1: y = act(W x + b), W [out][in], rows split over threads in groups of four
// (results do not depend on the split). Memory-bound: each weight is read once per frame. The
// element type is a parameter:
//   f32   weights copied as they are: weight_ [out][in] floats
//   bf16  weights rounded to bf16 once at construction, x rounded to bf16 per call, products summed
//         in fp32 by `vdpbf16ps` (AVX512_BF16 only); half the
//         weight bytes. weight_ [out][row_stride] bf16 with row_stride = in rounded up to 32, zero
//         past in; input_ [row_stride] bf16, the call's x rounded (the object's scratch)
// Input and output are fp32 either way.
#pragma once

#include <cstddef>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/element_type.hpp"
#include "fusion/kernels/kernel_path.hpp"

namespace fusion {
struct LinearArgs;
using LinearFn = void (*)(const LinearArgs&);
}  // namespace fusion

namespace fusion {

class Linear {
 public:
  Linear() = default;
  // weight: [out][in] fp32; bias: [out] (kept fp32) or nullptr for zero. Throws
  // std::invalid_argument for an element type the kernel path cannot run (bf16 without AVX512_BF16,
  // int8: the int8 precision keeps its Linear layers in fp32).
  Linear(const KernelTable& kernels, std::size_t out, std::size_t in, const float* weight, const float* bias,
         Activation activation, float slope = 0.0f, ElementType element = ElementType::f32);

  // x: [in], y: [out]; may not alias. Not reentrant in bf16 (x is rounded into the object's scratch).
  void run(const float* x, float* y, int threads) const;

  std::size_t out_features() const { return out_; }
  std::size_t in_features() const { return in_; }
  ElementType element() const { return element_; }
  const char* kernel_name() const { return kernel_name_; }

 private:
  LinearFn kernel_ = nullptr;  // the path's linear_rows kernel of the element type
  const char* kernel_name_ = "";
  ElementType element_ = ElementType::f32;
  std::size_t out_ = 0, in_ = 0, row_stride_ = 0;  // row_stride_: elements of one weight row
  Activation activation_ = Activation::none;
  float slope_ = 0.0f;
  AlignedFloats weight_;         // raw storage: [out][row_stride_] of the element type
  AlignedFloats bias_;           // [out]
  mutable AlignedFloats input_;  // bf16: raw storage of [row_stride_] bf16
};

}  // namespace fusion
