// The int8 conv micro-kernels of CPUs with AVX-VNNI but not AVX512-VNNI (Alder Lake and later
// client and Atom cores): the AVX2 kernels' panels (8 channels) and epilogue, with the four
// multiply-adds of each lane in one 256-bit `vpdpbusd` (VEX) instead of widening to 16 bits.
// Compiled with -mavx2 -mfma -mavxvnni; exports only kernels_avxvnni_int8(),
// its registry entries.
//
//   acc[MR] (s32, 8 channels) <- 0
//   for each kernel row r, for each quad q of its run:
//     w = panel[(r * run/4 + q)][8 channels][4] s8
//     acc[i] = vpdpbusd(acc[i], broadcast32(A_i[4q .. 4q+3]) (u8), w (s8))
//   y = multiplier * float(acc) + offset, activation, store
#include <immintrin.h>

#include <cstring>

#include "kernels/kernel_registry.hpp"
#include "tile_rows.hpp"
#include "int8_epilogue_avx2.hpp"

namespace fusion {
namespace {

template <std::size_t MR>
[[gnu::noinline]] void int8_conv_tile(const ConvTileArgs& a) {
  __m256i acc[MR];
#pragma GCC unroll 16
  for (std::size_t i = 0; i < MR; ++i) acc[i] = _mm256_setzero_si256();
  const float* offset = static_cast<const float*>(a.panel);
  const std::int8_t* bp = reinterpret_cast<const std::int8_t*>(offset + 8);
  const std::size_t quads = a.row_run / 4;
  for (std::size_t r = 0; r < a.kernel_rows; ++r) {
    const std::uint8_t* ap[MR];
    tile_rows(a, r, ap);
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
    store_int8_row(a, i, acc[i], mult, off);
  }
}

constexpr KernelEntry entries[] = {  // constant-initialised: no start-up code compiled with this file's flags
    FUSION_CONV_TILE_ENTRY(int8, Isa::avx2, "avxvnni", "avxvnni", 13, 8, &int8_conv_tile<13>),
    FUSION_CONV_TILE_ENTRY(int8, Isa::avx2, "avxvnni", "avxvnni", 12, 8, &int8_conv_tile<12>),
    FUSION_CONV_TILE_ENTRY(int8, Isa::avx2, "avxvnni", "avxvnni", 7, 8, &int8_conv_tile<7>),
};

}  // namespace

KernelList kernels_avxvnni_int8() { return {entries, sizeof(entries) / sizeof(entries[0])}; }

}  // namespace fusion
