// The int8 convolution block on Intel AMX tiles (see Int8AmxConvArgs in kernel_table.hpp).
// Compiled with -mamx-tile -mamx-int8 on top of the AVX-512 flags; exports only
// int8_amx_kernels_avx512(). Only called where int8_amx_kernels() found AMX and the OS's permission.
//
//   tiles:  C0 C1 = run 0 x channels 0-15, 16-31    [rows][16] s32
//           C2 C3 = run 1 x channels 0-15, 16-31
//           A4 A5 = run 0, run 1: rows pixels x 64 u8 of K, rows a_pixel_stride bytes apart
//           B6 B7 = 16 K quads x 16 channels x 4 s8 (panel rows are 128 bytes: both halves)
//   for each kernel row r, for each step of 64 along its run:
//     C0 += A4 B6, C1 += A4 B7, C2 += A5 B6, C3 += A5 B7          (tdpbusd: u8 x s8, exact s32)
//   then y = multiplier * float(acc) + offset, the activation, requantised u8 or fp32, exactly as
//   the AVX512-VNNI kernel's epilogue (kernels_avx512_vnni.cpp)
#include <immintrin.h>

#include <cstdint>

#include "amx_tiles.hpp"
#include "epilogue_avx512.hpp"
#include "kernels/kernel_table.hpp"

namespace fusion {
namespace {

constexpr std::size_t kPanelRowBytes = 32 * 4;  // one K quad of 32 channels

template <bool kTwoRuns>
void accumulate(const Int8AmxConvArgs& a) {
  const auto* b = static_cast<const unsigned char*>(a.panel) + 32 * sizeof(float);  // past the offsets
  const std::size_t steps = a.row_run / 64;
  for (std::size_t r = 0; r < a.kernel_rows; ++r) {
    const std::uint8_t* a0 = a.a[0] + r * a.input_row_stride;
    const std::uint8_t* a1 = kTwoRuns ? a.a[1] + r * a.input_row_stride : nullptr;
    for (std::size_t s = 0; s < steps; ++s) {
      _tile_loadd(6, b, kPanelRowBytes);
      _tile_loadd(7, b + 64, kPanelRowBytes);
      _tile_loadd(4, a0 + 64 * s, a.a_pixel_stride);
      _tile_dpbusd(0, 4, 6);
      _tile_dpbusd(1, 4, 7);
      if (kTwoRuns) {
        _tile_loadd(5, a1 + 64 * s, a.a_pixel_stride);
        _tile_dpbusd(2, 5, 6);
        _tile_dpbusd(3, 5, 7);
      }
      b += 16 * kPanelRowBytes;
    }
  }
}

void store_run(const Int8AmxConvArgs& a, const std::int32_t (*half0)[16], const std::int32_t (*half1)[16], void* c,
               std::size_t first) {
  const float* offset = static_cast<const float*>(a.panel);
  const __m512 mult0 = _mm512_loadu_ps(a.multiplier), mult1 = _mm512_loadu_ps(a.multiplier + 16);
  const __m512 off0 = _mm512_load_ps(offset), off1 = _mm512_load_ps(offset + 16);
  const __m512 inv_scale = _mm512_set1_ps(a.output_inv_scale), zero_point = _mm512_set1_ps(a.output_zero_point);
  const std::size_t n0 = a.n_valid < 16 ? a.n_valid : 16;
  const std::size_t n1 = a.n_valid > 16 ? a.n_valid - 16 : 0;
  const __mmask16 mask0 = static_cast<__mmask16>((1u << n0) - 1u);
  const __mmask16 mask1 = static_cast<__mmask16>((1u << n1) - 1u);
  for (std::size_t i = first; i < a.rows; ++i) {
    const __m512 acc0 = _mm512_cvtepi32_ps(_mm512_load_si512(half0[i]));
    const __m512 acc1 = _mm512_cvtepi32_ps(_mm512_load_si512(half1[i]));
    const __m512 y0 = activate(_mm512_fmadd_ps(acc0, mult0, off0), a.activation, a.slope);
    const __m512 y1 = activate(_mm512_fmadd_ps(acc1, mult1, off1), a.activation, a.slope);
    if (a.output_u8) {
      auto* out = static_cast<std::uint8_t*>(c) + i * a.c_pixel_stride;
      _mm_mask_storeu_epi8(out, mask0, requantize(y0, inv_scale, zero_point));
      if (n1) _mm_mask_storeu_epi8(out + 16, mask1, requantize(y1, inv_scale, zero_point));
    } else {
      auto* out = static_cast<float*>(c) + i * a.c_pixel_stride;
      _mm512_mask_storeu_ps(out, mask0, y0);
      if (n1) _mm512_mask_storeu_ps(out + 16, mask1, y1);
    }
  }
}

void int8_amx_conv(const Int8AmxConvArgs& a) {
  configure_conv_tiles(a.rows);
  _tile_zero(0);
  _tile_zero(1);
  const bool two = a.a[1] != nullptr;
  if (two) {
    _tile_zero(2);
    _tile_zero(3);
    accumulate<true>(a);
  } else {
    accumulate<false>(a);
  }
  alignas(64) std::int32_t c[4][16][16];
  _tile_stored(0, c[0], 64);
  _tile_stored(1, c[1], 64);
  if (two) {
    _tile_stored(2, c[2], 64);
    _tile_stored(3, c[3], 64);
  }
  _tile_release();
  store_run(a, c[0], c[1], a.c[0], a.first_store[0]);
  if (two) store_run(a, c[2], c[3], a.c[1], a.first_store[1]);
}

const Int8AmxKernels kernels = {"int8_conv_amx_2x16x32__amxint8", &int8_amx_conv};

}  // namespace

const Int8AmxKernels& int8_amx_kernels_avx512() { return kernels; }

}  // namespace fusion
