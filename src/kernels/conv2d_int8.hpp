// The int8 convolution: u8 activations, s8 weights, exact s32 accumulation through AVX512-VNNI
// (`vpdpbusd`: four multiply-adds per 32-bit lane per instruction, four times the fp32 rate).
//
// Quantisation (the scheme of most int8 runtimes):
//   activations  x = scale * (q - zero_point), q in [0, 255], one (scale, zero_point) per tensor,
//                calibrated on real inputs (QuantParams::from_range). An asymmetric u8 keeps the
//                resolution of LeakyReLU outputs, whose negative side is 0.1x the positive one.
//   weights      w = s_w[n] * qw, qw in [-127, 127], s_w[n] = max_k |w[n][k]| / 127 per output channel.
// Then conv(x)[n] = s_in * s_w[n] * (sum_k q_k qw[n][k] - z_in sum_k qw[n][k]) + bias[n]: the
// micro-kernel sums q * qw in s32 and the epilogue applies multiplier[n] = s_in * s_w[n] and
// offset[n] = bias[n] - multiplier[n] * z_in * sum_k qw[n][k] in fp32. The zero border the padded
// view keeps must hold z_in (the quantised 0), which the sum over all K taps assumes.
// Same implicit GEMM and tiles as conv2d.hpp; Cin must be a multiple of 4 (each kernel row's run of
// KW * Cin bytes is read as whole quads).
// With Intel AMX (int8_amx_kernels(), passed by the caller), layers whose Cin is a multiple of 64
// run on AMX tiles instead (Int8AmxConvArgs): the same panels, the same exact s32 sums, the same
// epilogue, so the same bytes out; blocks as conv_tiles::for_each_amx_block.
#pragma once

#include <cstddef>
#include <cstdint>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/conv2d.hpp"
#include "kernels/kernel_table.hpp"

namespace fusion {

// U8ImageView and QuantParams: image_view.hpp; cpu_has_avx512_vnni, cpu_has_avx_vnni: cpu_features.hpp.

// Per output channel symmetric weight quantisation: qw [Cout][K] with K = Cin * KH * KW in
// PyTorch's order, scales [Cout] (max |w| / 127; 1 for an all-zero channel).
void quantize_weights_per_channel(const float* weight, std::size_t cout, std::size_t k, std::int8_t* qw, float* scales);

class Conv2dInt8 {
 public:
  Conv2dInt8() = default;
  // weight [Cout][Cin][KH][KW] (Cin a multiple of 4), bias [Cout] or nullptr, input: the
  // calibrated quantisation of the input tensor.
  // amx: the AMX kernels (int8_amx_kernels()) to use where the shape allows; nullptr: `kernels` only.
  Conv2dInt8(const Int8KernelTable& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
             Activation activation, float slope, QuantParams input, const Int8AmxKernels* amx = nullptr);

  // input: u8 with a border of pad rows/columns holding input().zero_point.
  // output: u8 requantised with `output` params, or fp32.
  void run(const U8ImageView& input, const U8ImageView& output, QuantParams output_params, int threads) const;
  void run(const U8ImageView& input, const ImageView& output, int threads) const;

  const Conv2dShape& shape() const { return shape_; }
  QuantParams input() const { return input_; }
  bool uses_amx() const { return amx_ != nullptr; }
  // The AMX kernels run layers with Cin a multiple of 64 (each kernel row's run in whole K steps).
  static bool amx_applies(const Conv2dShape& shape) { return shape.in_channels % 64 == 0; }

 private:
  void run_any(const U8ImageView& input, void* out, std::size_t out_h, std::size_t out_w, std::size_t out_c,
               std::size_t out_stride, bool output_u8, QuantParams output_params, int threads) const;

  void run_amx(const std::uint8_t* origin, std::size_t input_row_stride, void* out, std::size_t out_h,
               std::size_t out_w, std::size_t out_c, std::size_t out_stride, bool output_u8, float inv_scale,
               float zero_point, int threads) const;

  const Int8KernelTable* kernels_ = nullptr;
  const Int8AmxKernels* amx_ = nullptr;
  Conv2dShape shape_;
  Activation activation_ = Activation::none;
  float slope_ = 0.0f;
  QuantParams input_;
  std::size_t panel_bytes_ = 0;
  AlignedFloats packed_;      // raw storage of the panels
  AlignedFloats multiplier_;  // [panels * NR]
};

}  // namespace fusion
