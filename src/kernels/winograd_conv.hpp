// The Winograd algorithm of Conv2d (conv2d.hpp), F(m x m, 3x3) (Lavin & Gray 2016), one
// implementation for the element types that have its transforms: f32 F(4x4, 3x3) (36
// multiplications per 4x4 output tile and channel pair instead of 144) and bf16 F(2x2, 3x3) (16
// instead of 36, at the `vdpbf16ps` rate). bf16 takes F(2x2): rounding the transformed operands to
// bf16 costs F(4x4), with its larger transform coefficients, many times the error of the bf16
// direct convolution and F(2x2) little more than it (bench/winograd_bf16_error.py;
// docs/performance.md). int8 has none.
// Two layer shapes:
//   3x3, stride 1, pad 1 (conv3_1, conv4_1, conv5_1): directly.
//   5x5, stride 2, pad 2 on an even-sized input (conv2, conv3): as a 3x3 stride-1 convolution of its
//     polyphase view P[y][x] = the four pixels in(2y + dy, 2x + dx), dy, dx in {0, 1}, 4 Cin channels
//     ordered (dy, dx, ci) — two runs of 2 Cin values in memory, so nothing is copied — with the
//     kernel g'[a][b][(dy, dx, ci)] = w[2a + dy][2b + dx][ci] (zero where 2a + dy or 2b + dx is 5):
//     out(oy, ox) = sum over a, b of g'[a][b] . P(oy + a - 1, ox + b - 1). 36 / 25 more taps, then
//     fewer multiplications.
// With V = Ho x Wo the output (= the virtual input), C = phases^2 Cin its channels, n = m + 2 and
// P = n^2 the transformed tile's positions:
//   tiles    T = ceil(Ho / m) * ceil(Wo / m); tile t covers output rows m ty .. m ty + m - 1 and
//            reads the n x n virtual patch from (m ty - 1, m tx - 1) (zeros outside)
//   input    V[T][P][C] of the element type = B^T d B per patch (the winograd_input kernel, in fp32
//            for bf16, rounded once); tile-major, so that the transform writes one contiguous run
//            per tile, with a cache line between tiles
//   GEMM     M[xi][t][Cout] f32 = V[xi] . U[xi] for the P positions xi: the element type's conv
//            tile with a 1x1 kernel (K = C; U[xi] = (G g' G^T)[xi], computed in double and rounded
//            to the element type once, packed like a 1x1 convolution with zero bias), one block of
//            MR tiles x NR channels at a time for all P positions into a [P][MR][NR] buffer on the
//            stack, so that M stays in cache
//   output   Y = A^T M A + bias, activation, stored fp32 or in the element type where the m x m tile
//            lies inside the output (the winograd_output kernel), on that block right after its GEMM
// The weights grow P / 9 (or P / 6.25) times; V is sized for one input size at construction, so
// `run` allocates nothing. Rounding differs from the direct GEMM: tests/test_winograd_conv.cpp
// holds it to the naive double reference like every kernel.
#pragma once

#include <cstddef>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/conv2d.hpp"
#include "fusion/kernels/image_view.hpp"
#include "kernels/kernel_table.hpp"
#include "kernels/winograd_common.hpp"

namespace fusion {

class WinogradConv {
 public:
  // m, the output tile side of element type e's algorithm: f32 4, bf16 2, int8 0 (none).
  static constexpr std::size_t tile_size(ElementType e) {
    return e == ElementType::f32 ? 4 : e == ElementType::bf16 ? 2 : 0;
  }
  // 3x3 / stride 1 / pad 1, or 5x5 / stride 2 / pad 2 with even height and width, and a Cin of
  // whole groups (bf16: even): the shapes element type e's algorithm computes on an input of
  // height x width.
  static bool applies(const Conv2dShape& shape, ElementType e, std::size_t height, std::size_t width);
  // Tiles of an output of out_height x out_width.
  static std::size_t tile_count(ElementType e, std::size_t out_height, std::size_t out_width);

  // kernels: one element type's (KernelTable::of); weight: PyTorch [Cout][Cin][KH][KW]; bias [Cout]
  // or nullptr; height x width: the input size every run will have. Throws std::invalid_argument
  // where it does not apply.
  WinogradConv(const ElementKernels& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
               Activation activation, float slope, std::size_t height, std::size_t width);

  // input [H][W][Cin] of the element type (its border is not read), output [Ho][Wo][Cout] fp32 or
  // the element type; the sizes given at construction.
  void run(const TensorView& input, const TensorView& output, int threads) const;

  const char* kernel_name() const { return kernels_->winograd_input.name; }

 private:
  void transform_input(const TensorView& input, int threads) const;
  // The GEMM and the output transform per block of (NR output channels, MR tiles).
  void multiply_and_transform_output(const TensorView& output, int threads) const;

  const ElementKernels* kernels_ = nullptr;
  Conv2dShape shape_;
  Activation activation_ = Activation::none;
  float slope_ = 0.0f;
  std::size_t height_ = 0, width_ = 0;        // input
  std::size_t tile_ = 0, positions_ = 0;      // m, P = (m + 2)^2
  winograd::Geometry geo_;                    // phases 1: 3x3 stride 1; 2: 5x5 stride 2
  std::size_t panels_ = 0, panel_bytes_ = 0;  // per xi: ceil(Cout / NR) panels of [NR f32][C / G][NR][G]
  AlignedFloats packed_;                      // raw storage: [panels][P][panel_bytes]
  AlignedFloats bias_;                        // [Cout]
  AlignedFloats zeros_;                       // raw storage of [phases * Cin] zeros: the pixels outside
  std::size_t tile_stride_ = 0;               // elements from one tile's V to the next (P C + a cache line)
  mutable AlignedFloats v_;                   // raw [T][P][C], tiles tile_stride_ apart
};

}  // namespace fusion
