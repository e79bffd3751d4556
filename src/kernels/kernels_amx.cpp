// The convolution block on Intel AMX tiles, bf16 and int8 (see AmxConvArgs in kernel_args.hpp).
// Compiled with -mamx-tile -mamx-bf16 -mamx-int8 on top of the AVX-512 BF16 and VNNI flags (every
// CPU with AMX has them all); exports only kernels_amx(), its registry entries. Only called where
// the registry found AMX and the OS's permission (instruction_set_runs).
//
//   tiles:  C0 C1 = run 0 x channels 0-15, 16-31    [rows][16] fp32 (bf16) or s32 (int8)
//           C2 C3 = run 1 x channels 0-15, 16-31
//           A4 A5 = run 0, run 1: rows pixels x 64 bytes of K (32 bf16 or 64 u8), rows a_pixel_stride bytes apart
//           B6 B7 = 16 K groups x 16 channels x G (panel rows are 128 bytes: both halves)
//   for each kernel row r, for each 64-byte step along its run:
//     C0 += A4 B6, C1 += A4 B7, C2 += A5 B6, C3 += A5 B7   (tdpbf16ps: fp32 accumulation; tdpbusd: exact s32)
//   then the AVX-512 kernels' epilogue per pixel: bf16 y = act(C + bias); int8 y = act(multiplier *
//   float(C) + offset), exactly as kernels_avx512_vnni.cpp; stored fp32, bf16 or requantised u8
#include <immintrin.h>

#include <cstdint>

#include "amx_tiles.hpp"
#include "epilogue_avx512.hpp"
#include "kernels/kernel_registry.hpp"

namespace fusion {
namespace {

constexpr std::size_t kPanelRowBytes = 128;  // one K group of 32 channels

// C += A B on tiles (C, A, B): fp32 sums of bf16 pairs, or exact s32 sums of u8 x s8 quads. A macro:
// GCC's tile intrinsics write the tile numbers into the instruction's text, so they must be literals.
#define FUSION_TILE_DOT(E, C, A, B)                      \
  do {                                                   \
    if constexpr ((E) == ElementType::bf16)              \
      _tile_dpbf16ps(C, A, B);                           \
    else                                                 \
      _tile_dpbusd(C, A, B);                             \
  } while (0)

template <ElementType E, bool kTwoRuns>
void accumulate(const AmxConvArgs& a) {
  constexpr std::size_t elem = E == ElementType::bf16 ? 2 : 1;
  constexpr std::size_t step = 64 / elem;  // elements of K per tile step
  const auto* b = static_cast<const unsigned char*>(a.panel) + 32 * sizeof(float);  // past the bias / offsets
  const std::size_t steps = a.row_run / step;
  for (std::size_t r = 0; r < a.kernel_rows; ++r) {
    const auto* a0 = static_cast<const unsigned char*>(a.a[0]) + r * a.input_row_stride * elem;
    const auto* a1 = kTwoRuns ? static_cast<const unsigned char*>(a.a[1]) + r * a.input_row_stride * elem : nullptr;
    for (std::size_t s = 0; s < steps; ++s) {
      _tile_loadd(6, b, kPanelRowBytes);
      _tile_loadd(7, b + 64, kPanelRowBytes);
      _tile_loadd(4, a0 + 64 * s, a.a_pixel_stride);
      FUSION_TILE_DOT(E, 0, 4, 6);
      FUSION_TILE_DOT(E, 1, 4, 7);
      if (kTwoRuns) {
        _tile_loadd(5, a1 + 64 * s, a.a_pixel_stride);
        FUSION_TILE_DOT(E, 2, 5, 6);
        FUSION_TILE_DOT(E, 3, 5, 7);
      }
      b += 16 * kPanelRowBytes;
    }
  }
}

// One run's [rows][16] halves (fp32 or s32 bits) -> the epilogue, stored from pixel `first` on.
template <ElementType E>
void store_run(const AmxConvArgs& a, const std::uint32_t (*half0)[16], const std::uint32_t (*half1)[16], void* c,
               std::size_t first) {
  const float* bias = static_cast<const float*>(a.panel);  // int8: the offsets
  const __m512 bias0 = _mm512_load_ps(bias), bias1 = _mm512_load_ps(bias + 16);
  const RowStore out(a.n_valid, a.output, a.output_inv_scale, a.output_zero_point);
  const std::size_t out_elem = a.output == ElementType::f32 ? 4 : a.output == ElementType::bf16 ? 2 : 1;
  for (std::size_t i = first; i < a.rows; ++i) {
    __m512 y0, y1;
    if constexpr (E == ElementType::bf16) {
      y0 = _mm512_add_ps(_mm512_load_ps(half0[i]), bias0);
      y1 = _mm512_add_ps(_mm512_load_ps(half1[i]), bias1);
    } else {
      const __m512 mult0 = _mm512_loadu_ps(a.multiplier), mult1 = _mm512_loadu_ps(a.multiplier + 16);
      y0 = _mm512_fmadd_ps(_mm512_cvtepi32_ps(_mm512_load_si512(half0[i])), mult0, bias0);
      y1 = _mm512_fmadd_ps(_mm512_cvtepi32_ps(_mm512_load_si512(half1[i])), mult1, bias1);
    }
    out.store(static_cast<unsigned char*>(c) + i * a.c_pixel_stride * out_elem, activate(y0, a.activation, a.slope),
              activate(y1, a.activation, a.slope));
  }
}

template <ElementType E>
void amx_conv(const AmxConvArgs& a) {
  configure_conv_tiles(a.rows);
  _tile_zero(0);
  _tile_zero(1);
  const bool two = a.a[1] != nullptr;
  if (two) {
    _tile_zero(2);
    _tile_zero(3);
    accumulate<E, true>(a);
  } else {
    accumulate<E, false>(a);
  }
  alignas(64) std::uint32_t c[4][16][16];
  _tile_stored(0, c[0], 64);
  _tile_stored(1, c[1], 64);
  if (two) {
    _tile_stored(2, c[2], 64);
    _tile_stored(3, c[3], 64);
  }
  _tile_release();
  store_run<E>(a, c[0], c[1], a.c[0], a.first_store[0]);
  if (two) store_run<E>(a, c[2], c[3], a.c[1], a.first_store[1]);
}

constexpr KernelEntry entries[] = {  // constant-initialised: no start-up code compiled with this file's flags
    {KernelOp::amx_conv, ElementType::bf16, Isa::avx512, "amx-bf16", 0, 32, "bf16_conv_amx_2x16x32__amxbf16",
     &amx_conv<ElementType::bf16>},
    {KernelOp::amx_conv, ElementType::int8, Isa::avx512, "amx-int8", 0, 32, "int8_conv_amx_2x16x32__amxint8",
     &amx_conv<ElementType::int8>},
};

}  // namespace

KernelList kernels_amx() { return {entries, sizeof(entries) / sizeof(entries[0])}; }

}  // namespace fusion
