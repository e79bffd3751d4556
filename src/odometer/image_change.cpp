// The block-mean image change (fusion/odometer/image_change.hpp): one pass per block over both images.
#include "fusion/odometer/image_change.hpp"

#include <algorithm>
#include <cmath>

namespace fusion {

double block_mean_change(std::span<const std::uint8_t> prev, std::span<const std::uint8_t> cur, std::size_t width,
                         std::size_t height, std::size_t block) noexcept {
  if (width == 0 || height == 0 || block == 0 || prev.size() < width * height * 3 || cur.size() < width * height * 3)
    return 0.0;
  double total = 0.0;
  std::size_t blocks = 0;
  for (std::size_t y0 = 0; y0 < height; y0 += block) {
    const std::size_t y1 = std::min(height, y0 + block);
    for (std::size_t x0 = 0; x0 < width; x0 += block) {
      const std::size_t x1 = std::min(width, x0 + block);
      // Per channel: the sum of cur - prev over the block's pixels.
      long long diff[3] = {0, 0, 0};
      for (std::size_t y = y0; y < y1; ++y) {
        const std::size_t row = (y * width + x0) * 3;
        for (std::size_t i = 0; i < (x1 - x0) * 3; ++i) diff[i % 3] += int(cur[row + i]) - int(prev[row + i]);
      }
      const double pixels = double((y1 - y0) * (x1 - x0));
      for (long long d : diff) total += std::abs(double(d)) / pixels;
      blocks += 3;
    }
  }
  return total / double(blocks);
}

}  // namespace fusion
