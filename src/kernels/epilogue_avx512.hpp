// What the AVX-512 low-precision conv kernels share after their sums (kernels_avx512_bf16.cpp,
// kernels_avx512_vnni.cpp, kernels_amx_bf16.cpp, kernels_amx_int8.cpp): the activation of 16 fp32
// lanes and the int8 requantisation to u8. Included by AVX-512-compiled kernel files only;
// everything here has internal linkage, so each file keeps its own copy compiled with its own
// flags (engine notes, ODR), like int8_epilogue_avx2.hpp for the AVX2 ones.
#pragma once

#include <immintrin.h>

#include "kernels/kernel_table.hpp"

namespace fusion {
namespace {

inline __m512 activate(__m512 x, Activation act, float slope) {
  if (act == Activation::relu) return _mm512_max_ps(x, _mm512_setzero_ps());
  if (act == Activation::leaky_relu) {
    const __mmask16 negative = _mm512_cmp_ps_mask(x, _mm512_setzero_ps(), _CMP_LT_OQ);
    return _mm512_mask_mul_ps(x, negative, x, _mm512_set1_ps(slope));
  }
  return x;
}

// round(y * inv_scale) + zero_point, clamped to 0..255, as 16 bytes.
inline __m128i requantize(__m512 y, __m512 inv_scale, __m512 zero_point) {
  const __m512i q = _mm512_cvtps_epi32(_mm512_fmadd_ps(y, inv_scale, zero_point));  // round to nearest even
  return _mm512_cvtusepi32_epi8(_mm512_max_epi32(q, _mm512_setzero_si512()));       // unsigned saturation at 255
}

}  // namespace
}  // namespace fusion
