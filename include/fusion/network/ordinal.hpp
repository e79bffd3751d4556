// Ordinal decoding of one head (spec §6): K - 1 logits -> a value.
//   hard (paper): rank = #{k : logit_k > 0}, value = lo + (rank + 0.5) * width (bin centre)
//   soft:         E[y] = sum_k sigmoid(logit_k), value = lo + (E[y] + 0.5) * width
// and the class of a value: clamp(floor((v - lo) / width), 0, K - 1).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "fusion/network/model_config.hpp"

namespace fusion {

std::size_t hard_rank(std::span<const float> logits);
double decode_hard(const OrdinalBins& bins, std::span<const float> logits);
// `probabilities` are the sigmoids of the logits.
double decode_soft(const OrdinalBins& bins, std::span<const float> probabilities);
std::uint32_t ordinal_class(const OrdinalBins& bins, double value);

}  // namespace fusion
