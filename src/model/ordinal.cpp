// Ordinal decoding (see ordinal.hpp).
#include "fusion/model/ordinal.hpp"

#include <cmath>
#include <limits>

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

double decode_flat_prior(const OrdinalBins& bins, std::span<const float> probabilities,
                         std::span<const double> inverse_prior) {
  const std::size_t k = probabilities.size() + 1;  // classes
  if (inverse_prior.size() != k) return std::numeric_limits<double>::quiet_NaN();
  double weight = 0.0, moment = 0.0;
  for (std::size_t c = 0; c < k; ++c) {
    const double above = c == 0 ? 1.0 : double(probabilities[c - 1]);  // P(y > c - 1)
    const double beyond = c + 1 < k ? double(probabilities[c]) : 0.0;  // P(y > c)
    const double p = above - beyond;
    const double w = (p > 0.0 ? p : (p == p ? 0.0 : p)) * inverse_prior[c];  // NaN stays NaN
    weight += w;
    moment += double(c) * w;
  }
  return bins.lo + (moment / weight + 0.5) * bins.width;
}

double ordinal_spread(std::span<const float> probabilities) {
  double mean = 0.0, second = 0.0, disorder = 0.0;
  for (std::size_t k = 0; k < probabilities.size(); ++k) {
    const double p = probabilities[k];
    mean += p;
    second += double(2 * k + 1) * p;
    if (k + 1 < probabilities.size() && probabilities[k + 1] > probabilities[k])
      disorder += double(probabilities[k + 1]) - p;
  }
  const double variance = second - mean * mean;
  return std::sqrt(variance > 0.0 ? variance : 0.0) + disorder;
}

double spread_confidence(double sigma_d_m, double sigma_theta_rad, double scale_d_m, double scale_theta_rad) {
  const double s = 0.5 * (sigma_d_m / scale_d_m + sigma_theta_rad / scale_theta_rad);
  return s >= 0.0 ? 1.0 / (1.0 + s) : 0.0;  // NaN or a negative deviation: no confidence
}

std::uint32_t ordinal_class(const OrdinalBins& bins, double value) {
  const double y = std::floor((value - bins.lo) / bins.width);
  if (!(y > 0.0)) return 0;  // also NaN
  const double top = static_cast<double>(bins.classes - 1);
  return static_cast<std::uint32_t>(y < top ? y : top);
}

OrdinalEdges ordinal_edges(std::span<const float> probabilities) {
  if (probabilities.empty()) return {1.0, 1.0};  // K = 1: the only class is both edges
  return {1.0 - double(probabilities.front()), double(probabilities.back())};
}

}  // namespace fusion
