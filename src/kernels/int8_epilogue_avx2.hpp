// The epilogue of the 8-channel int8 conv tiles (kernels_avx2_int8.cpp, kernels_avxvnni_int8.cpp):
// the s32 sums of one output pixel -> y = multiplier * float(sum) + offset, the activation, then a
// u8 store requantised as clamp(round(y * inv_scale) + zero_point, 0, 255) or an fp32 store of the
// first n_valid channels. Included by AVX2-compiled kernel files only; everything here has internal
// linkage, so each file keeps its own copy compiled with its own flags (engine notes, ODR).
#pragma once

#include <immintrin.h>

#include <cstdint>

#include "kernels/kernel_args.hpp"

namespace fusion {
namespace {

inline __m256 activate_int8_epilogue(__m256 x, Activation act, float slope) {
  if (act == Activation::relu) return _mm256_max_ps(x, _mm256_setzero_ps());
  if (act == Activation::leaky_relu) {
    const __m256 negative = _mm256_cmp_ps(x, _mm256_setzero_ps(), _CMP_LT_OQ);
    return _mm256_blendv_ps(x, _mm256_mul_ps(x, _mm256_set1_ps(slope)), negative);
  }
  return x;
}

// sums: the 8 channel sums of row i, in channel order; multiplier, offset: this panel's [8].
inline void store_int8_row(const ConvTileArgs& a, std::size_t i, __m256i sums, __m256 multiplier, __m256 offset) {
  const __m256 y = activate_int8_epilogue(_mm256_fmadd_ps(_mm256_cvtepi32_ps(sums), multiplier, offset), a.activation,
                                          a.slope);
  if (a.output == ElementType::int8) {
    const __m256 scaled = _mm256_fmadd_ps(y, _mm256_set1_ps(a.output_inv_scale), _mm256_set1_ps(a.output_zero_point));
    const __m256i q = _mm256_min_epi32(_mm256_max_epi32(_mm256_cvtps_epi32(scaled), _mm256_setzero_si256()),
                                       _mm256_set1_epi32(255));
    alignas(32) std::int32_t v[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(v), q);
    auto* c = static_cast<std::uint8_t*>(a.c_rows[i]);
    for (std::size_t n = 0; n < a.n_valid; ++n) c[n] = static_cast<std::uint8_t>(v[n]);
  } else {
    const __m256i mask = _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(a.n_valid)),
                                            _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    _mm256_maskstore_ps(static_cast<float*>(a.c_rows[i]), mask, y);
  }
}

}  // namespace
}  // namespace fusion
