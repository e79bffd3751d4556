// The reduced-precision convolution: bf16 activations and weights, fp32 accumulation, through
// AVX-512 BF16 (`vdpbf16ps`, two multiply-adds per lane per instruction: twice the fp32 rate).
//
// Same implicit GEMM as conv2d.hpp, with K taken in pairs: each kernel row's run of KW * Cin
// bf16 values (Cin even) is read as KW * Cin / 2 32-bit pairs, one broadcast per output pixel,
// against a panel [NR f32 bias][K / 2][NR][2] bf16. The epilogue (bias, activation) runs in fp32
// and stores bf16 for the next bf16 layer or fp32 for the Linear after the last one.
// Only on CPUs with AVX512_BF16 (bf16_kernels() is null elsewhere); the accuracy cost is
// measured, not assumed (docs/results.md).
// With Intel AMX (bf16_amx_kernels(), passed by the caller), layers whose Cin is a multiple of 32 run on AMX
// tiles instead (Bf16AmxConvArgs): the same panels, the same fp32 accumulation of bf16 products
// (in another order), blocks of 2 x 16 output pixels (fewer when the output is narrower) by 32
// channels; an output row not a multiple of 16 wide ends with a run shifted left, whose pixels
// already computed are not stored again.
#pragma once

#include <cstddef>
#include <cstdint>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/conv2d.hpp"
#include "kernels/kernel_table.hpp"

namespace fusion {

// float_to_bf16, bf16_to_float, cpu_has_avx512_bf16: element_type.hpp, cpu_features.hpp.

class Conv2dBf16 {
 public:
  Conv2dBf16() = default;
  // weight [Cout][Cin][KH][KW] (Cin even), bias [Cout] or nullptr.
  // amx: the AMX kernels (bf16_amx_kernels()) to use where the shape allows; nullptr: AVX512_BF16 only.
  Conv2dBf16(const Bf16KernelTable& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
             Activation activation, float slope, const Bf16AmxKernels* amx = nullptr);

  // input: bf16 with a zero border of pad rows/columns; output: bf16 view or fp32 view.
  void run(const Bf16ImageView& input, const Bf16ImageView& output, int threads) const;
  void run(const Bf16ImageView& input, const ImageView& output, int threads) const;

  const Conv2dShape& shape() const { return shape_; }
  bool uses_amx() const { return amx_ != nullptr; }
  // The AMX kernels run layers with Cin a multiple of 32 (each kernel row's run in whole K steps).
  static bool amx_applies(const Conv2dShape& shape) { return shape.in_channels % 32 == 0; }

 private:
  void run_any(const Bf16ImageView& input, void* out, std::size_t out_h, std::size_t out_w, std::size_t out_c,
               std::size_t out_stride, bool output_bf16, int threads) const;

  void run_amx(const std::uint16_t* origin, std::size_t input_row_stride, void* out, std::size_t out_h,
               std::size_t out_w, std::size_t out_c, std::size_t out_stride, bool output_bf16, int threads) const;

  const Bf16KernelTable* kernels_ = nullptr;
  const Bf16AmxKernels* amx_ = nullptr;
  Conv2dShape shape_;
  Activation activation_ = Activation::none;
  float slope_ = 0.0f;
  std::size_t panel_bytes_ = 0;
  AlignedFloats packed_;  // raw storage of the panels
};

}  // namespace fusion
