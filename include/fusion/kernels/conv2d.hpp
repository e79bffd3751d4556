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
// The plan (ConvPlan) chooses the element type and the algorithm at construction; `run` is the same
// call for all of them, on TensorViews of the plan's element type:
//   direct    every element type (src/kernels/direct_conv.hpp): f32; bf16 with fp32 accumulation
//             (on Intel AMX tiles where the plan asks and the CPU and shape allow); int8 on the
//             plan's input grid (AMX likewise)
//   winograd  f32 F(4x4, 3x3) and bf16 F(2x2, 3x3) (src/kernels/winograd_conv.hpp) for a 3x3
//             stride-1 or 5x5 stride-2 layer
// Outputs are fp32 or the element type (bf16; int8: u8 on the output view's grid).
#pragma once

#include <cstddef>
#include <memory>

#include "fusion/kernels/image_view.hpp"
#include "fusion/kernels/kernel_path.hpp"

namespace fusion {

struct Conv2dShape {
  std::size_t in_channels = 0, out_channels = 0;
  std::size_t kernel_h = 1, kernel_w = 1;
  std::size_t stride_h = 1, stride_w = 1;
  std::size_t pad_h = 0, pad_w = 0;
};

// (in + 2 pad - kernel) / stride + 1, or 0 when the kernel does not fit.
std::size_t conv_output_size(std::size_t in, std::size_t kernel, std::size_t stride, std::size_t pad);

class DirectConv;
class WinogradConv;

// How a Conv2d computes. winograd: only where winograd_applies(shape, element, height, width), for
// an input of height x width (its buffers are sized at construction).
enum class ConvAlgorithm { direct = 0, winograd = 1 };
struct ConvPlan {
  ConvAlgorithm algorithm = ConvAlgorithm::direct;
  std::size_t height = 0, width = 0;
  ElementType element = ElementType::f32;
  bool amx = false;   // bf16, int8 direct: Intel AMX tiles where the CPU grants them and the shape applies
  QuantParams input = {};  // int8: the input's grid
};

class Conv2d {
 public:
  Conv2d();
  // weight: PyTorch layout [Cout][Cin][KH][KW]; bias: [Cout] or nullptr for zero.
  // Throws std::invalid_argument for a Winograd plan on a shape it does not apply to, and for an
  // element type the kernel path cannot run (bf16 without AVX512_BF16, int8 on sse2).
  Conv2d(const KernelTable& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
         Activation activation, float slope = 0.0f, const ConvPlan& plan = {});
  Conv2d(Conv2d&&) noexcept;
  Conv2d& operator=(Conv2d&&) noexcept;
  ~Conv2d();

  // input: [H][W][Cin] of the plan's element type with the border described above; output:
  // [Ho][Wo][Cout], fp32 or the plan's element type. Throws std::invalid_argument for views of
  // other element types.
  void run(const TensorView& input, const TensorView& output, int threads) const;
  void run(const ImageView& input, const ImageView& output, int threads) const;  // f32

  const Conv2dShape& shape() const { return shape_; }
  ElementType element() const { return element_; }
  ConvAlgorithm algorithm() const { return winograd_ ? ConvAlgorithm::winograd : ConvAlgorithm::direct; }
  bool uses_amx() const;
  // What a plan can ask, before a Conv2d is made: whether the Winograd algorithm of element type e
  // (f32: F(4x4, 3x3); bf16: F(2x2, 3x3); int8: none) computes this shape on an input of height x
  // width, over how many tiles of an out_height x out_width output, and whether the direct
  // algorithm of e runs on Intel AMX here (the CPU grants the tiles and the shape's Cin fits).
  static bool winograd_applies(const Conv2dShape& shape, ElementType e, std::size_t height, std::size_t width);
  static std::size_t winograd_tiles(ElementType e, std::size_t out_height, std::size_t out_width);
  static bool direct_runs_on_amx(const Conv2dShape& shape, ElementType e);
  // The input channels a layer of element type e reads in one group (K is taken in groups of 4 bytes:
  // f32 1, bf16 2, int8 4): its Cin must be a multiple of it.
  static constexpr std::size_t channel_group(ElementType e) { return 4 / element_size(e); }
  // "direct", "winograd_f4x4", "bf16", "winograd_f2x2_bf16" or "int8" (fusion info's names).
  const char* algorithm_name() const;
  // The micro-kernel that runs an output of out_height x out_width (the registry's name; for
  // Winograd its input transform).
  const char* kernel_name(std::size_t out_height, std::size_t out_width) const;
  // The FLOPs of the direct convolution (what GFLOP/s figures count, whichever algorithm runs).
  std::size_t flops(std::size_t out_height, std::size_t out_width) const {
    return 2 * out_height * out_width * shape_.out_channels * shape_.kernel_h * shape_.kernel_w * shape_.in_channels;
  }

 private:
  Conv2dShape shape_;
  ElementType element_ = ElementType::f32;
  std::unique_ptr<DirectConv> direct_;      // the direct algorithm, or
  std::unique_ptr<WinogradConv> winograd_;  // the Winograd one
};

}  // namespace fusion
