// Winograd F(4x4, 3x3) convolution (Lavin & Gray 2016): 36 multiplications per 4x4 output tile and
// channel pair instead of 144. Two layer shapes:
//   3x3, stride 1, pad 1 (conv3_1, conv4_1, conv5_1): directly.
//   5x5, stride 2, pad 2 on an even-sized input (conv2, conv3): as a 3x3 stride-1 convolution of its
//     polyphase view P[y][x] = the four pixels in(2y + dy, 2x + dx), dy, dx in {0, 1}, 4 Cin channels
//     ordered (dy, dx, ci) — two runs of 2 Cin floats in memory, so nothing is copied — with the
//     kernel g'[a][b][(dy, dx, ci)] = w[2a + dy][2b + dx][ci] (zero where 2a + dy or 2b + dx is 5):
//     out(oy, ox) = sum over a, b of g'[a][b] . P(oy + a - 1, ox + b - 1). 36 / 25 more taps, then 4x
//     fewer multiplications.
// With V = Ho x Wo the output (= the virtual input) and C = phases^2 Cin its channels:
//   tiles    T = ceil(Ho / 4) * ceil(Wo / 4); tile t covers output rows 4 ty .. 4 ty + 3 and reads the
//            6x6 virtual patch from (4 ty - 1, 4 tx - 1) (zeros outside)
//   input    V[36][T][C]     = B^T d B per patch           (table's winograd.input, threaded over T)
//   GEMM     M[xi][T][Cout]  = V[xi] . U[xi], for the 36 xi (the conv tile micro-kernel with a 1x1
//            kernel: K = C; U[xi] = (G g' G^T)[xi] packed like a 1x1 Conv2d, zero bias)
//   output   Y = A^T M A + bias, activation, stored where the 4x4 tile lies inside the output
//            (table's winograd.output, threaded over T)
// The weights grow 36 / 9 (or 36 / 6.25) times; the buffers for V and M are sized for one input size
// at construction, so `run` allocates nothing. Rounding differs from the direct GEMM:
// tests/test_winograd_conv.cpp holds it to the naive double reference like every kernel.
#pragma once

#include <cstddef>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/conv2d.hpp"
#include "fusion/kernels/image_view.hpp"
#include "kernels/kernel_table.hpp"

namespace fusion {

// The virtual input of a Winograd convolution (this one's and winograd_bf16_conv.hpp's): a 3x3
// stride-1 convolution's input (phases 1), or a 5x5 stride-2 one's polyphase view (phases 2:
// channel (dy, dx, ci) of virtual pixel (y, x) is input pixel (2y + dy, 2x + dx)), cut into square
// tiles of output pixels.
struct WinogradGeometry {
  std::size_t phases = 1;
  std::size_t out_h = 0, out_w = 0;  // = the virtual input's size
  std::size_t channels = 0;          // phases^2 Cin
  std::size_t tiles_w = 0, tiles = 0;
};

class WinogradConv {
 public:
  static constexpr std::size_t kTile = 4;  // output pixels per tile side
  // 3x3 / stride 1 / pad 1, or 5x5 / stride 2 / pad 2 with even height and width: the shapes this
  // algorithm computes, on an input of height x width.
  static bool applies(const Conv2dShape& shape, std::size_t height, std::size_t width);
  // Tiles of an output of out_height x out_width.
  static std::size_t tile_count(std::size_t out_height, std::size_t out_width);

  // weight: PyTorch [Cout][Cin][KH][KW]; bias [Cout] or nullptr; height x width: the input size
  // every run will have. Throws std::invalid_argument where it does not apply.
  WinogradConv(const KernelTable& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
               Activation activation, float slope, std::size_t height, std::size_t width);

  // input [H][W][Cin] (its border is not read), output [Ho][Wo][Cout]; the sizes given at construction.
  void run(const ImageView& input, const ImageView& output, int threads) const;


 private:
  void transform_input(const ImageView& input, int threads) const;
  void multiply(int threads) const;
  void transform_output(const ImageView& output, int threads) const;

  const KernelTable* kernels_ = nullptr;
  Conv2dShape shape_;
  Activation activation_ = Activation::none;
  float slope_ = 0.0f;
  std::size_t height_ = 0, width_ = 0;          // input
  WinogradGeometry geo_;                        // phases 1: 3x3 stride 1; 2: 5x5 stride 2
  std::size_t panels_ = 0, panel_floats_ = 0;  // per xi: ceil(Cout / NR) panels of NR + C * NR
  AlignedFloats packed_;                        // [36][panels][panel_floats]
  AlignedFloats bias_;                          // [Cout]
  AlignedFloats zeros_;                         // [phases * Cin]: the patch pixels outside the image
  mutable AlignedFloats v_, m_;                 // [36][T][C], [36][T][Cout]
};

}  // namespace fusion
