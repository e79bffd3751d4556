// Small helpers shared by the tests: random data, padded activation buffers, the ISA loop and the
// location of the test data folder.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/cpu_features.hpp"
#include "fusion/kernels/image_view.hpp"

namespace fusion::test {

inline std::vector<float> random_floats(std::size_t n, std::uint32_t seed, float lo = -1.0f, float hi = 1.0f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> dist(lo, hi);
  std::vector<float> v(n);
  for (float& x : v) x = dist(rng);
  return v;
}

// Powers of two in {±1/4, ±1/2, ±1, ±2} and zero: products and their sums stay exact in float for
// the sizes used, so any indexing error shows as an exact mismatch.
inline std::vector<float> power_of_two_floats(std::size_t n, std::uint32_t seed) {
  static const float values[] = {0.25f, 0.5f, 1.0f, 2.0f, -0.25f, -0.5f, -1.0f, -2.0f, 0.0f};
  std::mt19937 rng(seed);
  std::vector<float> v(n);
  for (float& x : v) x = values[rng() % 9];
  return v;
}

// An owned [H][W][C] activation with a zero border of ph rows and pw columns, filled from dense data.
struct PaddedImage {
  AlignedFloats storage;
  ImageView view;
  PaddedImage(std::size_t h, std::size_t w, std::size_t c, std::size_t ph, std::size_t pw,
              const std::vector<float>* dense = nullptr)
      : storage((h + 2 * ph) * (w + 2 * pw) * c) {
    const std::size_t stride = (w + 2 * pw) * c;
    view = ImageView{storage.data() + ph * stride + pw * c, h, w, c, stride};
    if (dense)
      for (std::size_t y = 0; y < h; ++y)
        for (std::size_t x = 0; x < w; ++x)
          for (std::size_t ch = 0; ch < c; ++ch) view.pixel(y, x)[ch] = (*dense)[(y * w + x) * c + ch];
  }
};

inline std::string test_data_dir() { return FUSION_TEST_DATA_DIR; }

}  // namespace fusion::test
