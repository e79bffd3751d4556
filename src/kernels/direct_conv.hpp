// The direct algorithm of Conv2d (conv2d.hpp), one implementation for every element type: an
// implicit GEMM over packed weights, the input read in place through row pointers.
//
//   M = Ho * Wo output pixels, N = Cout, K = KH * KW * Cin ordered (kh, kw, ci), taken in groups of
//   G = 4 bytes (f32 1, bf16 2, int8 4 values: Cin must be a multiple of G).
//   Panels [ceil(N / NR)][NR f32 bias][K / G][NR][G] of the element type, packed once at
//   construction (conv_tiles.hpp), zero past Cout. Tiles of MR x NR through the element type's conv
//   micro-kernels (kernel_table.hpp's selection), threaded as (N tile, M tile) pairs.
// What differs by element type is only the packing and the epilogue constants:
//   f32   the weights as they are
//   bf16  the weights rounded to bf16 (round to nearest even); fp32 accumulation of `vdpbf16ps`
//   int8  activations x = s_in * (q - z_in), q u8 on the plan's input grid (QuantParams); weights
//         w = s_w[n] * qw, qw in [-127, 127], s_w[n] = max_k |w[n][k]| / 127 per output channel.
//         conv(x)[n] = s_in s_w[n] (sum_k q_k qw[n][k] - z_in sum_k qw[n][k]) + bias[n]: the kernel
//         sums q * qw exactly in s32 and the epilogue applies multiplier[n] = s_in s_w[n] and the
//         panel's f32 row offset[n] = bias[n] - multiplier[n] z_in sum_k qw[n][k]. The zero border
//         of the input view must hold z_in (the quantised 0), which the sum over all K taps assumes.
// Outputs are fp32 or the element type (bf16, or u8 requantised onto the output view's grid).
// With Intel AMX (the element kernels' amx entry, where the plan asks), layers whose Cin fills
// whole 64-byte K steps (bf16: Cin % 32, int8: Cin % 64) run on AMX tiles instead: the same panels
// and sums (bf16 in another order), blocks of 2 x 16 output pixels (fewer when the output is
// narrower) by 32 channels; an output row not a multiple of 16 wide ends with a run shifted left,
// whose pixels already computed are not stored again.
#pragma once

#include <cstddef>
#include <cstdint>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/conv2d.hpp"
#include "fusion/kernels/image_view.hpp"
#include "kernels/kernel_table.hpp"

namespace fusion {

// Per output channel symmetric weight quantisation: qw [Cout][K] with K = Cin * KH * KW in
// PyTorch's order, scales [Cout] (max |w| / 127; 1 for an all-zero channel).
void quantize_weights_per_channel(const float* weight, std::size_t cout, std::size_t k, std::int8_t* qw, float* scales);

class DirectConv {
 public:
  // kernels: one element type's (KernelTable::of); weight [Cout][Cin][KH][KW], bias [Cout] or
  // nullptr; input: int8's input grid; amx: run on the AMX kernel where there is one and the shape
  // applies. Throws std::invalid_argument for a Cin that is not a multiple of the group, or an
  // invalid int8 input grid.
  DirectConv(const ElementKernels& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
             Activation activation, float slope, QuantParams input, bool amx);

  // input: the element type, with a border of pad rows / columns (zeros, int8: the zero point);
  // output: fp32 or the element type. The caller checks the element types.
  void run(const TensorView& input, const TensorView& output, int threads) const;

  bool uses_amx() const { return amx_; }
  // Whether the AMX kernels take this shape in element type e: each kernel row's run in whole
  // 64-byte K steps.
  static bool amx_applies(const Conv2dShape& shape, ElementType e) {
    return e != ElementType::f32 && (shape.in_channels * element_size(e)) % 64 == 0;
  }
  // The kernel that runs an output of m pixels (the AMX kernel, or the least-waste conv tile).
  const char* kernel_name(std::size_t m) const;

 private:
  void run_amx(const unsigned char* origin, const TensorView& input, const TensorView& output, float inv_scale,
               float zero_point, int threads) const;

  const ElementKernels* kernels_ = nullptr;
  Conv2dShape shape_;
  Activation activation_ = Activation::none;
  float slope_ = 0.0f;
  bool amx_ = false;
  std::size_t panel_bytes_ = 0;
  AlignedFloats packed_;      // raw storage of the panels
  AlignedFloats multiplier_;  // int8: [panels * NR]
};

}  // namespace fusion
