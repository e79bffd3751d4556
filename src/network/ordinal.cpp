// Ordinal decoding (see ordinal.hpp).
#include "fusion/network/ordinal.hpp"

#include <cmath>

namespace fusion {

std::size_t hard_rank(std::span<const float> logits) {
  std::size_t rank = 0;
  for (float l : logits) rank += l > 0.0f ? 1 : 0;
  return rank;
}

double decode_hard(const OrdinalBins& bins, std::span<const float> logits) {
  return bins.lo + (static_cast<double>(hard_rank(logits)) + 0.5) * bins.width;
}

double decode_soft(const OrdinalBins& bins, std::span<const float> probabilities) {
  double expected = 0.0;
  for (float p : probabilities) expected += p;
  return bins.lo + (expected + 0.5) * bins.width;
}

std::uint32_t ordinal_class(const OrdinalBins& bins, double value) {
  const double y = std::floor((value - bins.lo) / bins.width);
  if (!(y > 0.0)) return 0;  // also NaN
  const double top = static_cast<double>(bins.classes - 1);
  return static_cast<std::uint32_t>(y < top ? y : top);
}

}  // namespace fusion
