// The bf16 conv micro-kernels (AVX-512 BF16 intrinsics; xsimd 8.1 does not wrap vdpbf16ps).
// Compiled with -mavx512bf16 on top of the AVX-512 flags; exports only bf16_kernel_table_avx512().
//
//   acc[MR][2] (fp32, 16 channels each) <- bias
//   for each kernel row r, for each pair p of its run:
//     w0, w1 = panel[(r * run/2 + p)][32 channels][2]          (two zmm of bf16 pairs)
//     acc[i][v] = vdpbf16ps(acc[i][v], broadcast32(A_i[2p, 2p+1]), w_v)
//   activation in fp32, masked store as bf16 or fp32
#include <immintrin.h>

#include <cstring>

#include "fusion/kernels/conv2d_bf16.hpp"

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

template <std::size_t MR>
[[gnu::noinline]] void bf16_conv_tile(const Bf16ConvTileArgs& a) {
  __m512 acc[MR][2];
  const float* bias = static_cast<const float*>(a.panel);
  const __m512 bias0 = _mm512_load_ps(bias), bias1 = _mm512_load_ps(bias + 16);
#pragma GCC unroll 16
  for (std::size_t i = 0; i < MR; ++i) {
    acc[i][0] = bias0;
    acc[i][1] = bias1;
  }
  const std::uint16_t* bp = reinterpret_cast<const std::uint16_t*>(bias + 32);
  const std::size_t pairs = a.row_run / 2;
  for (std::size_t r = 0; r < a.kernel_rows; ++r) {
    const std::uint16_t* ap[MR];
#pragma GCC unroll 16
    for (std::size_t i = 0; i < MR; ++i) ap[i] = a.a_rows[i] + r * a.input_row_stride;
    for (std::size_t p = 0; p < pairs; ++p) {
      const __m512bh w0 = (__m512bh)_mm512_load_si512(bp);
      const __m512bh w1 = (__m512bh)_mm512_load_si512(bp + 32);
#pragma GCC unroll 16
      for (std::size_t i = 0; i < MR; ++i) {
        std::int32_t pair;
        std::memcpy(&pair, ap[i] + 2 * p, 4);
        const __m512bh x = (__m512bh)_mm512_set1_epi32(pair);
        acc[i][0] = _mm512_dpbf16_ps(acc[i][0], x, w0);
        acc[i][1] = _mm512_dpbf16_ps(acc[i][1], x, w1);
      }
      bp += 64;
    }
  }
  const std::size_t n0 = a.n_valid < 16 ? a.n_valid : 16;
  const std::size_t n1 = a.n_valid > 16 ? a.n_valid - 16 : 0;
  const __mmask16 mask0 = static_cast<__mmask16>((1u << n0) - 1u);
  const __mmask16 mask1 = static_cast<__mmask16>((1u << n1) - 1u);
  for (std::size_t i = 0; i < MR; ++i) {
    if (i >= a.m_valid) break;
    const __m512 y0 = activate(acc[i][0], a.activation, a.slope);
    const __m512 y1 = activate(acc[i][1], a.activation, a.slope);
    if (a.output_bf16) {
      auto* c = static_cast<std::uint16_t*>(a.c_rows[i]);
      _mm256_mask_storeu_epi16(c, mask0, (__m256i)_mm512_cvtneps_pbh(y0));
      if (n1) _mm256_mask_storeu_epi16(c + 16, mask1, (__m256i)_mm512_cvtneps_pbh(y1));
    } else {
      auto* c = static_cast<float*>(a.c_rows[i]);
      _mm512_mask_storeu_ps(c, mask0, y0);
      if (n1) _mm512_mask_storeu_ps(c + 16, mask1, y1);
    }
  }
}

const Bf16KernelTable table = {
    32,
    {
        {"bf16_conv_gemm_bias_act_13x32__avx512bf16", 13, &bf16_conv_tile<13>},
        {"bf16_conv_gemm_bias_act_12x32__avx512bf16", 12, &bf16_conv_tile<12>},
        {"bf16_conv_gemm_bias_act_7x32__avx512bf16", 7, &bf16_conv_tile<7>},
    },
    3,
};

}  // namespace

const Bf16KernelTable& bf16_kernel_table_avx512() { return table; }

}  // namespace fusion
