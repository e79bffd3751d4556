// The int8 conv micro-kernels (AVX512-VNNI intrinsics; xsimd 8.1 does not wrap vpdpbusd).
// Compiled with -mavx512vnni on top of the AVX-512 flags; exports only kernels_avx512_vnni(), its
// registry entries.
//
//   acc[MR][2] (s32, 16 channels each) <- 0
//   for each kernel row r, for each quad q of its run:
//     w0, w1 = panel[(r * run/4 + q)][32 channels][4]        (two zmm of s8 quads)
//     acc[i][v] = vpdpbusd(acc[i][v], broadcast32(A_i[4q .. 4q+3]) (u8), w_v (s8))
//   y = multiplier * float(acc) + offset, activation, masked store as requantised u8 or fp32
#include <immintrin.h>

#include <cstring>

#include "epilogue_avx512.hpp"
#include "kernels/kernel_registry.hpp"

namespace fusion {
namespace {

template <std::size_t MR>
[[gnu::noinline]] void int8_conv_tile(const ConvTileArgs& a) {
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
    for (std::size_t i = 0; i < MR; ++i) ap[i] = static_cast<const std::uint8_t*>(a.a_rows[i]) + r * a.input_row_stride;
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
  const RowStore out(a.n_valid, a.output, a.output_inv_scale, a.output_zero_point);
  for (std::size_t i = 0; i < MR; ++i) {
    if (i >= a.m_valid) break;
    const __m512 y0 = activate(_mm512_fmadd_ps(_mm512_cvtepi32_ps(acc[i][0]), mult0, off0), a.activation, a.slope);
    const __m512 y1 = activate(_mm512_fmadd_ps(_mm512_cvtepi32_ps(acc[i][1]), mult1, off1), a.activation, a.slope);
    out.store(a.c_rows[i], y0, y1);
  }
}

constexpr KernelEntry entries[] = {  // constant-initialised: no start-up code compiled with this file's flags
    FUSION_CONV_TILE_ENTRY(int8, Isa::avx512, "avx512vnni", "avx512vnni", 13, 32, &int8_conv_tile<13>),
    FUSION_CONV_TILE_ENTRY(int8, Isa::avx512, "avx512vnni", "avx512vnni", 12, 32, &int8_conv_tile<12>),
    FUSION_CONV_TILE_ENTRY(int8, Isa::avx512, "avx512vnni", "avx512vnni", 7, 32, &int8_conv_tile<7>),
};

}  // namespace

KernelList kernels_avx512_vnni() { return {entries, sizeof(entries) / sizeof(entries[0])}; }

}  // namespace fusion
