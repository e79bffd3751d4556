// Winograd F(2x2, 3x3) convolution in bf16: 16 multiplications per 2x2 output tile and channel
// instead of 36, at the `vdpbf16ps` rate of the bf16 direct convolution (conv2d_bf16.hpp). The same
// two layer shapes as the fp32 WinogradConv (winograd_conv.hpp): 3x3 / stride 1 / pad 1 directly, and
// 5x5 / stride 2 / pad 2 on an even-sized input as a 3x3 convolution of its polyphase view (4 Cin
// channels (dy, dx, ci); 36 / 25 more taps, then 2.25x fewer multiplications).
// F(2x2) and not fp32's F(4x4): rounding the transformed operands to bf16 costs F(4x4), with its
// larger transform coefficients, many times the error of the bf16 direct convolution and F(2x2)
// little more than it (bench/winograd_bf16_error.py; docs/performance.md).
// With V = Ho x Wo the output (= the virtual input) and C = phases^2 Cin its channels:
//   tiles    T = ceil(Ho / 2) * ceil(Wo / 2); tile t covers output rows 2 ty .. 2 ty + 1 and reads the
//            4x4 virtual patch from (2 ty - 1, 2 tx - 1) (zeros outside)
//   input    V[T][16][C] bf16  = B^T d B per patch, in fp32, rounded once (table's winograd_input); tile-major, so
//            that the transform writes one contiguous run per tile
//   GEMM     M[xi][T][Cout] f32 = V[xi] . U[xi] for the 16 xi: the bf16 conv tile with a 1x1 kernel
//            (K = C; U[xi] = (G g' G^T)[xi], computed in double and rounded to bf16 once, packed
//            like a 1x1 Conv2dBf16 with zero bias), one block of MR tiles x NR channels at a time
//            for all 16 xi into a [16][MR][NR] buffer on the stack (26 KB), so that M never leaves L1
//   output   Y = A^T M A + bias, activation, stored as bf16 (or fp32) where the 2x2 tile lies inside
//            the output (table's winograd_output), on that block right after its GEMM
// Buffers are sized for one input size at construction: `run` allocates nothing.
// tests/test_winograd_bf16_conv.cpp holds it to the naive double reference like every kernel.
#pragma once

#include <cstddef>
#include <cstdint>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/conv2d.hpp"
#include "kernels/conv2d_bf16.hpp"
#include "kernels/kernel_table.hpp"
#include "kernels/winograd_conv.hpp"

namespace fusion {

class WinogradBf16Conv {
 public:
  static constexpr std::size_t kTile = 2;  // output pixels per tile side
  // The shapes WinogradConv::applies to (Cin even, as every bf16 convolution).
  static bool applies(const Conv2dShape& shape, std::size_t height, std::size_t width);
  static std::size_t tile_count(std::size_t out_height, std::size_t out_width);

  WinogradBf16Conv() = default;
  // weight: PyTorch [Cout][Cin][KH][KW]; bias [Cout] or nullptr; height x width: the input size
  // every run will have. Throws std::invalid_argument where it does not apply.
  WinogradBf16Conv(const Bf16KernelTable& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
                   Activation activation, float slope, std::size_t height, std::size_t width);

  // input [H][W][Cin] bf16 (its border is not read); output [Ho][Wo][Cout] bf16 or fp32.
  void run(const Bf16ImageView& input, const Bf16ImageView& output, int threads) const;
  void run(const Bf16ImageView& input, const ImageView& output, int threads) const;

 private:
  void check_sizes(const Bf16ImageView& input, std::size_t out_h, std::size_t out_w, std::size_t out_c) const;
  void transform_input(const Bf16ImageView& input, int threads) const;
  // The GEMM and the output transform per block of (NR output channels, MR tiles): M stays in L1.
  void multiply_and_transform_output(void* out, std::size_t row_stride, bool output_bf16, int threads) const;

  const Bf16KernelTable* kernels_ = nullptr;
  Conv2dShape shape_;
  Activation activation_ = Activation::none;
  float slope_ = 0.0f;
  std::size_t height_ = 0, width_ = 0;  // input
  WinogradGeometry geo_;                // phases 1: 3x3 stride 1; 2: 5x5 stride 2
  std::size_t panels_ = 0, panel_bytes_ = 0;  // per xi: ceil(Cout / NR) panels of [NR f32][C / 2][NR][2] bf16
  AlignedFloats packed_;                      // raw storage: [panels][16][panel_bytes]
  AlignedFloats bias_;                        // [Cout]
  AlignedFloats zeros_;                       // raw storage of [phases * Cin] bf16 zeros: pixels outside
  std::size_t tile_stride_ = 0;               // bf16 elements from one tile's V to the next (16 C + 32)
  mutable AlignedFloats v_;                   // raw [T][16][C] bf16, tiles tile_stride_ apart
};

}  // namespace fusion
