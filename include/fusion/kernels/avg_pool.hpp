// Average pooling without padding (1D as height 1), channels innermost; floor output size as PyTorch.
#pragma once

#include <cstddef>

#include "fusion/kernels/image_view.hpp"
#include "fusion/kernels/kernel_path.hpp"

namespace fusion {

struct AvgPoolShape {
  std::size_t kernel_h = 1, kernel_w = 1, stride_h = 1, stride_w = 1;
};

// (in - kernel) / stride + 1, or 0 when the kernel does not fit.
std::size_t pool_output_size(std::size_t in, std::size_t kernel, std::size_t stride);

// input [H][W][C] -> output [Ho][Wo][C]; output.height/width must be the pooled sizes.
void avg_pool(const KernelTable& kernels, const AvgPoolShape& shape, const ImageView& input, const ImageView& output);

}  // namespace fusion
