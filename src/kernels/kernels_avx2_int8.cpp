// The int8 conv micro-kernels of CPUs without AVX512-VNNI (AVX2 intrinsics): the same arithmetic as
// kernels_avx512_vnni.cpp, exact s32 sums of u8 x s8 products, but through `vpmaddwd` on values
// widened to 16 bits (`vpmaddubsw` would saturate: 2 x 255 x 127 > 32767): a little faster than the
// direct fp32 convolution, slower than fp32 Winograd (docs/performance.md); it makes --precision
// int8 run, bit for bit as on AVX512-VNNI, on every AVX2 machine.
// Compiled with -mavx2 -mfma; exports only kernels_avx2_int8(), its registry entries.
//
//   acc[MR][2] (s32, 8 lanes: channel c's two half-sums in lanes 2c, 2c+1 of its half) <- 0
//   for each kernel row r, for each quad q of its run:
//     w = panel[(r * run/4 + q)][8 channels][4] s8 -> w_lo (channels 0-3), w_hi (4-7) as s16
//     x = A_i[4q .. 4q+3] as s16, repeated;  acc[i][h] += vpmaddwd(x, w_h)
//   per row: hadd -> the 8 channel sums; y = multiplier * float(acc) + offset, activation, store
#include <immintrin.h>

#include <cstring>

#include "kernels/kernel_registry.hpp"
#include "tile_rows.hpp"
#include "int8_epilogue_avx2.hpp"

namespace fusion {
namespace {

template <std::size_t MR>
[[gnu::noinline]] void int8_conv_tile(const ConvTileArgs& a) {
  __m256i acc[MR][2];
#pragma GCC unroll 8
  for (std::size_t i = 0; i < MR; ++i) {
    acc[i][0] = _mm256_setzero_si256();
    acc[i][1] = _mm256_setzero_si256();
  }
  const float* offset = static_cast<const float*>(a.panel);
  const std::int8_t* bp = reinterpret_cast<const std::int8_t*>(offset + 8);
  const std::size_t quads = a.row_run / 4;
  for (std::size_t r = 0; r < a.kernel_rows; ++r) {
    const std::uint8_t* ap[MR];
    tile_rows(a, r, ap);
    for (std::size_t q = 0; q < quads; ++q) {
      const __m256i w = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bp));
      const __m256i w_lo = _mm256_cvtepi8_epi16(_mm256_castsi256_si128(w));
      const __m256i w_hi = _mm256_cvtepi8_epi16(_mm256_extracti128_si256(w, 1));
#pragma GCC unroll 8
      for (std::size_t i = 0; i < MR; ++i) {
        std::int32_t quad;
        std::memcpy(&quad, ap[i] + 4 * q, 4);
        const __m256i x = _mm256_cvtepu8_epi16(_mm_set1_epi32(quad));
        acc[i][0] = _mm256_add_epi32(acc[i][0], _mm256_madd_epi16(x, w_lo));
        acc[i][1] = _mm256_add_epi32(acc[i][1], _mm256_madd_epi16(x, w_hi));
      }
      bp += 32;
    }
  }
  const __m256 mult = _mm256_loadu_ps(a.multiplier), off = _mm256_loadu_ps(offset);
  for (std::size_t i = 0; i < MR; ++i) {
    if (i >= a.m_valid) break;
    // hadd: [c0 c1 c4 c5 | c2 c3 c6 c7]; the 64-bit permute puts the channels in order.
    const __m256i sums = _mm256_permute4x64_epi64(_mm256_hadd_epi32(acc[i][0], acc[i][1]), _MM_SHUFFLE(3, 1, 2, 0));
    store_int8_row(a, i, sums, mult, off);
  }
}

constexpr KernelEntry entries[] = {  // constant-initialised: no start-up code compiled with this file's flags
    FUSION_CONV_TILE_ENTRY(int8, Isa::avx2, "avx2", "avx2", 6, 8, &int8_conv_tile<6>),
    FUSION_CONV_TILE_ENTRY(int8, Isa::avx2, "avx2", "avx2", 4, 8, &int8_conv_tile<4>),
    FUSION_CONV_TILE_ENTRY(int8, Isa::avx2, "avx2", "avx2", 3, 8, &int8_conv_tile<3>),
};

}  // namespace

KernelList kernels_avx2_int8() { return {entries, sizeof(entries) / sizeof(entries[0])}; }

}  // namespace fusion
