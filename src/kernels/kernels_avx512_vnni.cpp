// The int8 conv micro-kernels (AVX512-VNNI intrinsics; xsimd 8.1 does not wrap vpdpbusd).
// Compiled with -mavx512vnni on top of the AVX-512 flags; exports only int8_kernel_table_avx512vnni().
//
//   acc[MR][2] (s32, 16 channels each) <- 0
//   for each kernel row r, for each quad q of its run:
//     w0, w1 = panel[(r * run/4 + q)][32 channels][4]        (two zmm of s8 quads)
//     acc[i][v] = vpdpbusd(acc[i][v], broadcast32(A_i[4q .. 4q+3]) (u8), w_v (s8))
//   y = multiplier * float(acc) + offset, activation, masked store as requantised u8 or fp32
#include <immintrin.h>

#include <cstring>

#include "epilogue_avx512.hpp"
#include "kernels/conv2d_int8.hpp"

namespace fusion {
namespace {

template <std::size_t MR>
[[gnu::noinline]] void int8_conv_tile(const Int8ConvTileArgs& a) {
  __m512i acc[MR][2];
#pragma GCC unroll 16
  for (std::size_t i = 0; i < MR; ++i) {
    acc[i][0] = _mm512_setzero_si512();
    acc[i][1] = _mm512_setzero_si512();
  }
  const float* offset = static_cast<const float*>(a.panel);
  const std::int8_t* bp = reinterpret_cast<const std::int8_t*>(offset + 32);
  const std::size_t quads = a.row_run / 4;
  for (std::size_t r = 0; r < a.kernel_rows; ++r) {
    const std::uint8_t* ap[MR];
#pragma GCC unroll 16
    for (std::size_t i = 0; i < MR; ++i) ap[i] = a.a_rows[i] + r * a.input_row_stride;
    for (std::size_t q = 0; q < quads; ++q) {
      const __m512i w0 = _mm512_load_si512(bp);
      const __m512i w1 = _mm512_load_si512(bp + 64);
#pragma GCC unroll 16
      for (std::size_t i = 0; i < MR; ++i) {
        std::int32_t quad;
        std::memcpy(&quad, ap[i] + 4 * q, 4);
        const __m512i x = _mm512_set1_epi32(quad);
        acc[i][0] = _mm512_dpbusd_epi32(acc[i][0], x, w0);
        acc[i][1] = _mm512_dpbusd_epi32(acc[i][1], x, w1);
      }
      bp += 128;
    }
  }
  const __m512 mult0 = _mm512_loadu_ps(a.multiplier), mult1 = _mm512_loadu_ps(a.multiplier + 16);
  const __m512 off0 = _mm512_load_ps(offset), off1 = _mm512_load_ps(offset + 16);
  const __m512 inv_scale = _mm512_set1_ps(a.output_inv_scale), zero_point = _mm512_set1_ps(a.output_zero_point);
  const std::size_t n0 = a.n_valid < 16 ? a.n_valid : 16;
  const std::size_t n1 = a.n_valid > 16 ? a.n_valid - 16 : 0;
  const __mmask16 mask0 = static_cast<__mmask16>((1u << n0) - 1u);
  const __mmask16 mask1 = static_cast<__mmask16>((1u << n1) - 1u);
  for (std::size_t i = 0; i < MR; ++i) {
    if (i >= a.m_valid) break;
    const __m512 y0 = activate(_mm512_fmadd_ps(_mm512_cvtepi32_ps(acc[i][0]), mult0, off0), a.activation, a.slope);
    const __m512 y1 = activate(_mm512_fmadd_ps(_mm512_cvtepi32_ps(acc[i][1]), mult1, off1), a.activation, a.slope);
    if (a.output_u8) {
      auto* c = static_cast<std::uint8_t*>(a.c_rows[i]);
      _mm_mask_storeu_epi8(c, mask0, requantize(y0, inv_scale, zero_point));
      if (n1) _mm_mask_storeu_epi8(c + 16, mask1, requantize(y1, inv_scale, zero_point));
    } else {
      auto* c = static_cast<float*>(a.c_rows[i]);
      _mm512_mask_storeu_ps(c, mask0, y0);
      if (n1) _mm512_mask_storeu_ps(c + 16, mask1, y1);
    }
  }
}

const Int8KernelTable table = {
    "avx512vnni",
    32,
    {
        {"int8_conv_gemm_bias_act_13x32__avx512vnni", 13, &int8_conv_tile<13>},
        {"int8_conv_gemm_bias_act_12x32__avx512vnni", 12, &int8_conv_tile<12>},
        {"int8_conv_gemm_bias_act_7x32__avx512vnni", 7, &int8_conv_tile<7>},
    },
    3,
};

}  // namespace

const Int8KernelTable& int8_kernel_table_avx512vnni() { return table; }

}  // namespace fusion
