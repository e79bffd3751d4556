// The int8 conv micro-kernels (AVX512-VNNI intrinsics; xsimd 8.1 does not wrap vpdpbusd).
// Compiled with -mavx512vnni on top of the AVX-512 flags; exports only kernels_avx512_vnni(), its
// registry entries.
//
//   the MR x 32 tile of conv_tile_avx512.hpp with vpdpbusd on u8 x s8 quads, exact s32 accumulators
//   from 0, then y = multiplier * float(acc) + offset, the activation, a requantised u8 or fp32 store
#include <immintrin.h>

#include <cstring>

#include "conv_tile_avx512.hpp"
#include "kernels/kernel_registry.hpp"
#include "tile_rows.hpp"

namespace fusion {
namespace {

// The int8 dot of the shared AVX-512 tile (conv_tile_avx512.hpp): exact s32 accumulators from 0,
// vpdpbusd on u8 x s8 quads, then multiplier * float(acc) + offset.
struct Int8Dot {
  using Acc = __m512i;
  using A = std::uint8_t;
  __m512 multiplier[2], offset[2];
  Int8Dot(const ConvTileArgs& a, const float* off)
      : multiplier{_mm512_loadu_ps(a.multiplier), _mm512_loadu_ps(a.multiplier + 16)},
        offset{_mm512_load_ps(off), _mm512_load_ps(off + 16)} {}
  static __m512i start(std::size_t) { return _mm512_setzero_si512(); }
  static __m512i dot(__m512i acc, __m512i x, __m512i w) { return _mm512_dpbusd_epi32(acc, x, w); }
  __m512 finish(__m512i acc, std::size_t v) const {
    return _mm512_fmadd_ps(_mm512_cvtepi32_ps(acc), multiplier[v], offset[v]);
  }
};

template <std::size_t MR>
void int8_conv_tile(const ConvTileArgs& a) {
  lowp_conv_tile_avx512<Int8Dot, MR>(a);
}

constexpr KernelEntry entries[] = {  // constant-initialised: no start-up code compiled with this file's flags
    FUSION_CONV_TILE_ENTRY(int8, Isa::avx512, "avx512vnni", "avx512vnni", 13, 32, &int8_conv_tile<13>),
    FUSION_CONV_TILE_ENTRY(int8, Isa::avx512, "avx512vnni", "avx512vnni", 12, 32, &int8_conv_tile<12>),
    FUSION_CONV_TILE_ENTRY(int8, Isa::avx512, "avx512vnni", "avx512vnni", 7, 32, &int8_conv_tile<7>),
};

}  // namespace

KernelList kernels_avx512_vnni() { return {entries, sizeof(entries) / sizeof(entries[0])}; }

}  // namespace fusion
