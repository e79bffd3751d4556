// Winograd F(4x4, 3x3) convolution for 3x3, stride 1, pad 1 layers (Lavin & Gray 2016): 36
// multiplications per 4x4 output tile and channel pair instead of 144, for the camera's conv3_1,
// conv4_1 and conv5_1 shapes.
//
//   tiles    T = ceil(H / 4) * ceil(W / 4); tile t covers output rows 4 ty .. 4 ty + 3 and reads the
//            6x6 input patch from (4 ty - 1, 4 tx - 1) (zeros outside the image)
//   input    V[36][T][Cin]   = B^T d B per patch           (table's winograd.input, threaded over T)
//   GEMM     M[xi][T][Cout]  = V[xi] · U[xi], for the 36 xi (the conv tile micro-kernel with a 1x1
//            kernel: K = Cin; U[xi] = (G g G^T)[xi] packed like a 1x1 Conv2d, zero bias)
//   output   Y = A^T M A + bias, activation, stored where the 4x4 tile lies inside the output
//            (table's winograd.output, threaded over T)
// The weights grow 4x (36 / 9 values per channel pair); the buffers for V and M are sized for one
// input size at construction, so `run` allocates nothing. Rounding differs from the direct GEMM:
// tests/test_winograd_conv.cpp holds it to the naive double reference like every kernel.
#pragma once

#include <cstddef>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/conv2d.hpp"
#include "fusion/kernels/image_view.hpp"
#include "fusion/kernels/kernel_table.hpp"

namespace fusion {

class WinogradConv {
 public:
  static constexpr std::size_t kTile = 4;  // output pixels per tile side
  // 3x3 kernel, stride 1, padding 1: the only shape this algorithm computes.
  static bool applies(const Conv2dShape& shape);
  static std::size_t tile_count(std::size_t height, std::size_t width);

  // weight: PyTorch [Cout][Cin][3][3]; bias [Cout] or nullptr; height x width: the input (= output)
  // size every run will have. Throws std::invalid_argument for a shape it does not apply to.
  WinogradConv(const KernelTable& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
               Activation activation, float slope, std::size_t height, std::size_t width);

  // input [H][W][Cin] (its border is not read), output [H][W][Cout]; the sizes given at construction.
  void run(const ImageView& input, const ImageView& output, int threads) const;

  std::size_t height() const { return height_; }
  std::size_t width() const { return width_; }

 private:
  void transform_input(const ImageView& input, int threads) const;
  void multiply(int threads) const;
  void transform_output(const ImageView& output, int threads) const;

  const KernelTable* kernels_ = nullptr;
  Conv2dShape shape_;
  Activation activation_ = Activation::none;
  float slope_ = 0.0f;
  std::size_t height_ = 0, width_ = 0, tiles_w_ = 0, tiles_ = 0;
  std::size_t panels_ = 0, panel_floats_ = 0;  // per xi: ceil(Cout / NR) panels of NR + Cin * NR
  AlignedFloats packed_;                        // [36][panels][panel_floats]
  AlignedFloats bias_;                          // [Cout]
  AlignedFloats zeros_;                         // [Cin]: the patch pixels outside the image
  mutable AlignedFloats v_, m_;                 // [36][T][Cin], [36][T][Cout]
};

}  // namespace fusion
