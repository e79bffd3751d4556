// The element types' conversions: bf16 rounding, the u8 activation grid (QuantParams) and the
// per-channel s8 weights of the int8 convolution (see element_type.hpp, image_view.hpp,
// direct_conv.hpp).
#include "fusion/kernels/element_type.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "fusion/kernels/image_view.hpp"
#include "kernels/direct_conv.hpp"

namespace fusion {

std::uint16_t float_to_bf16(float f) {
  std::uint32_t bits;
  std::memcpy(&bits, &f, 4);
  bits += 0x7fffu + ((bits >> 16) & 1u);
  return static_cast<std::uint16_t>(bits >> 16);
}

float bf16_to_float(std::uint16_t b) {
  const std::uint32_t bits = std::uint32_t(b) << 16;
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

QuantParams QuantParams::from_range(float lo, float hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi))
    throw std::invalid_argument("int8 quantisation: expected a finite activation range, found [" + std::to_string(lo) +
                                ", " + std::to_string(hi) + "]");
  lo = std::min(lo, 0.0f);
  hi = std::max(hi, 0.0f);
  QuantParams q;
  if (hi - lo <= 0.0f) return q;  // all zero: any grid with 0 on it
  q.scale = (hi - lo) / 255.0f;
  q.zero_point = static_cast<std::int32_t>(std::clamp(std::nearbyint(-lo / q.scale), 0.0f, 255.0f));
  return q;
}

std::uint8_t QuantParams::quantize(float x) const {
  const float q = std::nearbyint(x / scale) + static_cast<float>(zero_point);
  return static_cast<std::uint8_t>(std::clamp(q, 0.0f, 255.0f));
}

void quantize_weights_per_channel(const float* weight, std::size_t cout, std::size_t k, std::int8_t* qw, float* scales) {
  for (std::size_t n = 0; n < cout; ++n) {
    const float* w = weight + n * k;
    float max_abs = 0.0f;
    for (std::size_t i = 0; i < k; ++i) max_abs = std::max(max_abs, std::fabs(w[i]));
    scales[n] = max_abs > 0.0f ? max_abs / 127.0f : 1.0f;
    for (std::size_t i = 0; i < k; ++i)
      qw[n * k + i] = static_cast<std::int8_t>(std::clamp(std::nearbyint(w[i] / scales[n]), -127.0f, 127.0f));
  }
}

}  // namespace fusion
