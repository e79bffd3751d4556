// 2D convolution (and 1D, as height 1) as an implicit GEMM over packed weights.
//
//   M = Ho * Wo output pixels, N = Cout, K = KH * KW * Cin, ordered (kh, kw, ci).
//   Weights are packed once, at construction, into panels [ceil(N / NR)][NR bias + K * NR],
//   zero-padded past Cout. The input is read in place through row pointers (no im2col buffer):
//   for output pixel (ho, wo) and kernel row kh the K-slice is KW * Cin contiguous floats at
//   input.pixel(ho * sh + kh - ph, wo * sw - pw), so the input view needs ph rows and pw columns of
//   zero border around it. Bias and activation are fused into the store.
//   Work is split over threads as (N tile, M tile) pairs, N-major, in chunks claimed dynamically
//   (parallel_blocks.hpp).
// A 3x3 stride-1 or 5x5 stride-2 layer may instead be computed by Winograd F(4x4, 3x3) (winograd_conv.hpp),
// chosen at construction with a ConvPlan; `run` is the same call either way.
#pragma once

#include <cstddef>
#include <memory>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/image_view.hpp"
#include "fusion/kernels/kernel_table.hpp"

namespace fusion {

struct Conv2dShape {
  std::size_t in_channels = 0, out_channels = 0;
  std::size_t kernel_h = 1, kernel_w = 1;
  std::size_t stride_h = 1, stride_w = 1;
  std::size_t pad_h = 0, pad_w = 0;
};

// (in + 2 pad - kernel) / stride + 1, or 0 when the kernel does not fit.
std::size_t conv_output_size(std::size_t in, std::size_t kernel, std::size_t stride, std::size_t pad);

class WinogradConv;

// How a Conv2d computes. winograd: only where WinogradConv::applies(shape, height, width), for an input of
// height x width (its buffers are sized at construction).
enum class ConvAlgorithm { direct = 0, winograd = 1 };
struct ConvPlan {
  ConvAlgorithm algorithm = ConvAlgorithm::direct;
  std::size_t height = 0, width = 0;
};

class Conv2d {
 public:
  Conv2d();
  // weight: PyTorch layout [Cout][Cin][KH][KW]; bias: [Cout] or nullptr for zero.
  // Throws std::invalid_argument for a Winograd plan on a shape it does not apply to.
  Conv2d(const KernelTable& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
         Activation activation, float slope = 0.0f, const ConvPlan& plan = {});
  Conv2d(Conv2d&&) noexcept;
  Conv2d& operator=(Conv2d&&) noexcept;
  ~Conv2d();

  // input: [H][W][Cin] with the border described above; output: [Ho][Wo][Cout].
  void run(const ImageView& input, const ImageView& output, int threads) const;

  const Conv2dShape& shape() const { return shape_; }
  ConvAlgorithm algorithm() const { return winograd_ ? ConvAlgorithm::winograd : ConvAlgorithm::direct; }
  // The FLOPs of the direct convolution (what GFLOP/s figures count, whichever algorithm runs).
  std::size_t flops(std::size_t out_height, std::size_t out_width) const {
    return 2 * out_height * out_width * shape_.out_channels * shape_.kernel_h * shape_.kernel_w * shape_.in_channels;
  }

 private:
  const KernelTable* kernels_ = nullptr;
  Conv2dShape shape_;
  Activation activation_ = Activation::none;
  float slope_ = 0.0f;
  std::size_t panel_floats_ = 0;  // NR + K * NR
  AlignedFloats packed_;                  // direct only
  std::unique_ptr<WinogradConv> winograd_;  // ConvAlgorithm::winograd only
};

}  // namespace fusion
