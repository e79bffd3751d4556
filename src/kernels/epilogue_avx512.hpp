// What the AVX-512 low-precision conv kernels share after their sums (kernels_avx512_bf16.cpp,
// kernels_avx512_vnni.cpp, kernels_amx.cpp): the activation of 16 fp32
// lanes, the int8 requantisation to u8, and the store of one output pixel's 32 channels as fp32,
// bf16 or u8. Included by AVX-512-compiled kernel files only; everything here has internal
// linkage, so each file keeps its own copy compiled with its own flags (engine notes, ODR), like
// int8_epilogue_avx2.hpp for the AVX2 ones. The bf16 store exists where the file is compiled with
// AVX512_BF16.
#pragma once

#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "kernels/kernel_args.hpp"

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

// How one pixel's 32 channels are stored: the first n_valid, as `output` (f32, bf16, or u8 on the
// requantisation grid).
struct RowStore {
  __mmask16 mask0, mask1;
  bool second;  // channels 16-31 stored at all
  ElementType output;
  __m512 inv_scale, zero_point;

  RowStore(std::size_t n_valid, ElementType out, float output_inv_scale, float output_zero_point)
      : second(n_valid > 16), output(out), inv_scale(_mm512_set1_ps(output_inv_scale)),
        zero_point(_mm512_set1_ps(output_zero_point)) {
    const std::size_t n0 = n_valid < 16 ? n_valid : 16, n1 = n_valid > 16 ? n_valid - 16 : 0;
    mask0 = static_cast<__mmask16>((1u << n0) - 1u);
    mask1 = static_cast<__mmask16>((1u << n1) - 1u);
  }

  // y0: channels 0-15, y1: 16-31, activated.
  void store(void* c, __m512 y0, __m512 y1) const {
    switch (output) {
      case ElementType::int8: {
        auto* out = static_cast<std::uint8_t*>(c);
        _mm_mask_storeu_epi8(out, mask0, requantize(y0, inv_scale, zero_point));
        if (second) _mm_mask_storeu_epi8(out + 16, mask1, requantize(y1, inv_scale, zero_point));
        return;
      }
      case ElementType::bf16: {
#if defined(__AVX512BF16__)
        auto* out = static_cast<std::uint16_t*>(c);
        _mm256_mask_storeu_epi16(out, mask0, (__m256i)_mm512_cvtneps_pbh(y0));
        if (second) _mm256_mask_storeu_epi16(out + 16, mask1, (__m256i)_mm512_cvtneps_pbh(y1));
#endif
        return;
      }
      case ElementType::f32: break;
    }
    auto* out = static_cast<float*>(c);
    _mm512_mask_storeu_ps(out, mask0, y0);
    if (second) _mm512_mask_storeu_ps(out + 16, mask1, y1);
  }
};

}  // namespace
}  // namespace fusion
