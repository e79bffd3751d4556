// Ordinal decoding of one head (docs/spec.md §6): K - 1 logits -> a value.
//   hard (paper): rank = #{k : logit_k > 0}, value = lo + (rank + 0.5) * width (bin centre)
//   soft:         E[y] = sum_k sigmoid(logit_k), value = lo + (E[y] + 0.5) * width
//   flat-prior:   the class distribution p_k = P(y > k - 1) - P(y > k) (clipped at 0) times
//                 1 / prior_k, the training pairs' label histogram divided out, renormalised:
//                 value = lo + (sum k w_k / sum w_k + 0.5) * width, w_k = p_k / prior_k. A head
//                 that is unsure falls back toward its training labels' mean under soft decoding
//                 (slow frames read long, fast ones short); this takes that prior out again.
// and the class of a value: clamp(floor((v - lo) / width), 0, K - 1).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "fusion/model/model_config.hpp"

namespace fusion {

std::size_t hard_rank(std::span<const float> logits);
double decode_hard(const OrdinalBins& bins, std::span<const float> logits);
// `probabilities` are the sigmoids of the logits.
double decode_soft(const OrdinalBins& bins, std::span<const float> probabilities);
// `inverse_prior` [K]: 1 / prior_k (> 0). NaN probabilities give NaN.
double decode_flat_prior(const OrdinalBins& bins, std::span<const float> probabilities,
                         std::span<const double> inverse_prior);
// The spread of the rank distribution a head's outputs imply, in bins (the per-frame confidence of
// the embedding API, docs/embedding.md). Read as P(y > k) = p_k: E[y] = sum p_k and
// E[y^2] = sum (2k + 1) p_k, so the standard deviation is sqrt(max(0, E[y^2] - E[y]^2)); to it is
// added sum_k max(0, p_{k+1} - p_k), how far the outputs break the ordinal order (0 for a head
// whose sigmoids decrease). 0: every output certain and consistent.
double ordinal_spread(std::span<const float> probabilities);
// One number per frame from the predicted standard deviations of its motion:
// 1 / (1 + (sigma_d / scale_d + sigma_theta / scale_theta) / 2), in (0, 1]; 1 = certain, 0.5 = the
// two deviations at their scales on average; 0 for a NaN or negative deviation.
double spread_confidence(double sigma_d_m, double sigma_theta_rad, double scale_d_m, double scale_theta_rad);
std::uint32_t ordinal_class(const OrdinalBins& bins, double value);

// The probability mass a head puts in each of its two outermost classes: below = P(y = 0) =
// 1 - p_0, above = P(y = K - 1) = p_{K-2}. A head cannot say how far beyond its range a motion lies:
// a motion beyond the top bin and one just inside it both pile into the top class (training labels
// beyond the range are clamped into it). The Odometer calls a head out of range when either mass
// reaches its threshold (OdometerConfig::edge_probability; docs/embedding.md).
struct OrdinalEdges {
  double below = 0.0, above = 0.0;
};
OrdinalEdges ordinal_edges(std::span<const float> probabilities);

}  // namespace fusion
