// The int8 conv micro-kernels of CPUs with AVX-VNNI but not AVX512-VNNI (Alder Lake and later
// client and Atom cores): the AVX2 kernels' panels (8 channels) and epilogue, with the four
// multiply-adds of each lane in one 256-bit `vpdpbusd` (VEX) instead of widening to 16 bits.
// Compiled with -mavx2 -mfma -mavxvnni; exports only int8_kernel_table_avxvnni().
//
//   acc[MR] (s32, 8 channels) <- 0
//   for each kernel row r, for each quad q of its run:
//     w = panel[(r * run/4 + q)][8 channels][4] s8
//     acc[i] = vpdpbusd(acc[i], broadcast32(A_i[4q .. 4q+3]) (u8), w (s8))
//   y = multiplier * float(acc) + offset, activation, store
#include <immintrin.h>

#include <cstring>

#include "fusion/kernels/conv2d_int8.hpp"

namespace fusion {
namespace {

inline __m256 activate(__m256 x, Activation act, float slope) {
  if (act == Activation::relu) return _mm256_max_ps(x, _mm256_setzero_ps());
  if (act == Activation::leaky_relu) {
    const __m256 negative = _mm256_cmp_ps(x, _mm256_setzero_ps(), _CMP_LT_OQ);
    return _mm256_blendv_ps(x, _mm256_mul_ps(x, _mm256_set1_ps(slope)), negative);
  }
  return x;
}

template <std::size_t MR>
[[gnu::noinline]] void int8_conv_tile(const Int8ConvTileArgs& a) {
  __m256i acc[MR];
#pragma GCC unroll 16
  for (std::size_t i = 0; i < MR; ++i) acc[i] = _mm256_setzero_si256();
  const float* offset = static_cast<const float*>(a.panel);
  const std::int8_t* bp = reinterpret_cast<const std::int8_t*>(offset + 8);
  const std::size_t quads = a.row_run / 4;
  for (std::size_t r = 0; r < a.kernel_rows; ++r) {
    const std::uint8_t* ap[MR];
#pragma GCC unroll 16
    for (std::size_t i = 0; i < MR; ++i) ap[i] = a.a_rows[i] + r * a.input_row_stride;
    for (std::size_t q = 0; q < quads; ++q) {
      const __m256i w = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bp));
#pragma GCC unroll 16
      for (std::size_t i = 0; i < MR; ++i) {
        std::int32_t quad;
        std::memcpy(&quad, ap[i] + 4 * q, 4);
        acc[i] = _mm256_dpbusd_avx_epi32(acc[i], _mm256_set1_epi32(quad), w);
      }
      bp += 32;
    }
  }
  const __m256 mult = _mm256_loadu_ps(a.multiplier), off = _mm256_loadu_ps(offset);
  for (std::size_t i = 0; i < MR; ++i) {
    if (i >= a.m_valid) break;
    const __m256i sums = acc[i];
    const __m256 y = activate(_mm256_fmadd_ps(_mm256_cvtepi32_ps(sums), mult, off), a.activation, a.slope);
    if (a.output_u8) {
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
}

const Int8KernelTable table = {
    "avxvnni",
    8,
    {
        {"int8_conv_gemm_bias_act_13x8__avxvnni", 13, &int8_conv_tile<13>},
        {"int8_conv_gemm_bias_act_12x8__avxvnni", 12, &int8_conv_tile<12>},
        {"int8_conv_gemm_bias_act_7x8__avxvnni", 7, &int8_conv_tile<7>},
    },
    3,
};

}  // namespace

const Int8KernelTable& int8_kernel_table_avxvnni() { return table; }

}  // namespace fusion
