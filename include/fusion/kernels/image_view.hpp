// A view of a channels-innermost activation: pixel (h, w) channel c at data[h * row_stride + w * channels + c].
// Rows may be padded (row_stride >= width * channels): a convolution with padding p reads the p
// rows and columns around the view, which the owner keeps at zero.
#pragma once

#include <cstddef>

namespace fusion {

struct ImageView {
  float* data = nullptr;  // pixel (0, 0)
  std::size_t height = 0;
  std::size_t width = 0;
  std::size_t channels = 0;
  std::size_t row_stride = 0;  // floats between rows

  float* pixel(std::size_t h, std::size_t w) const { return data + h * row_stride + w * channels; }
};

}  // namespace fusion
