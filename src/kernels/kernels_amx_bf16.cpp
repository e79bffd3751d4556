// The bf16 convolution block on Intel AMX tiles (see Bf16AmxConvArgs in kernel_table.hpp).
// Compiled with -mamx-tile -mamx-bf16 on top of the AVX-512 BF16 flags; exports only
// bf16_amx_kernels_avx512(). Only called where bf16_amx_kernels() found AMX and the OS's permission.
//
//   tiles:  C0 C1 = run 0 x channels 0-15, 16-31    [rows][16] fp32
//           C2 C3 = run 1 x channels 0-15, 16-31
//           A4 A5 = run 0, run 1: rows pixels x 32 bf16 of K, rows a_pixel_stride bytes apart
//           B6 B7 = 16 K pairs x 16 channels x 2 bf16 (panel rows are 128 bytes: both halves)
//   for each kernel row r, for each step of 32 along its run:
//     C0 += A4 B6, C1 += A4 B7, C2 += A5 B6, C3 += A5 B7          (tdpbf16ps: fp32 accumulation)
//   then y = act(C + bias) per pixel, in fp32, stored bf16 (vcvtneps2bf16) or fp32
#include <immintrin.h>

#include <cstdint>

#include "amx_tiles.hpp"
#include "epilogue_avx512.hpp"
#include "kernels/kernel_table.hpp"

namespace fusion {
namespace {

constexpr std::size_t kPanelRowBytes = 32 * 2 * sizeof(std::uint16_t);  // one K pair of 32 channels

template <bool kTwoRuns>
void accumulate(const Bf16AmxConvArgs& a) {
  const auto* b = static_cast<const unsigned char*>(a.panel) + 32 * sizeof(float);  // past the bias
  const std::size_t steps = a.row_run / 32;
  for (std::size_t r = 0; r < a.kernel_rows; ++r) {
    const std::uint16_t* a0 = a.a[0] + r * a.input_row_stride;
    const std::uint16_t* a1 = kTwoRuns ? a.a[1] + r * a.input_row_stride : nullptr;
    for (std::size_t s = 0; s < steps; ++s) {
      _tile_loadd(6, b, kPanelRowBytes);
      _tile_loadd(7, b + 64, kPanelRowBytes);
      _tile_loadd(4, a0 + 32 * s, a.a_pixel_stride);
      _tile_dpbf16ps(0, 4, 6);
      _tile_dpbf16ps(1, 4, 7);
      if (kTwoRuns) {
        _tile_loadd(5, a1 + 32 * s, a.a_pixel_stride);
        _tile_dpbf16ps(2, 5, 6);
        _tile_dpbf16ps(3, 5, 7);
      }
      b += 16 * kPanelRowBytes;
    }
  }
}

// One run's [rows][16] fp32 halves -> bias, activation, masked store of n_valid channels.
void store_run(const Bf16AmxConvArgs& a, const float (*half0)[16], const float (*half1)[16], void* c,
               std::size_t first) {
  const float* bias = static_cast<const float*>(a.panel);
  const __m512 bias0 = _mm512_load_ps(bias), bias1 = _mm512_load_ps(bias + 16);
  const std::size_t n0 = a.n_valid < 16 ? a.n_valid : 16;
  const std::size_t n1 = a.n_valid > 16 ? a.n_valid - 16 : 0;
  const __mmask16 mask0 = static_cast<__mmask16>((1u << n0) - 1u);
  const __mmask16 mask1 = static_cast<__mmask16>((1u << n1) - 1u);
  for (std::size_t i = first; i < a.rows; ++i) {
    const __m512 y0 = activate(_mm512_add_ps(_mm512_load_ps(half0[i]), bias0), a.activation, a.slope);
    const __m512 y1 = activate(_mm512_add_ps(_mm512_load_ps(half1[i]), bias1), a.activation, a.slope);
    if (a.output_bf16) {
      auto* out = static_cast<std::uint16_t*>(c) + i * a.c_pixel_stride;
      _mm256_mask_storeu_epi16(out, mask0, (__m256i)_mm512_cvtneps_pbh(y0));
      if (n1) _mm256_mask_storeu_epi16(out + 16, mask1, (__m256i)_mm512_cvtneps_pbh(y1));
    } else {
      auto* out = static_cast<float*>(c) + i * a.c_pixel_stride;
      _mm512_mask_storeu_ps(out, mask0, y0);
      if (n1) _mm512_mask_storeu_ps(out + 16, mask1, y1);
    }
  }
}

void bf16_amx_conv(const Bf16AmxConvArgs& a) {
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
  alignas(64) float c[4][16][16];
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

const Bf16AmxKernels kernels = {"bf16_conv_amx_2x16x32__amxbf16", &bf16_amx_conv};

}  // namespace

const Bf16AmxKernels& bf16_amx_kernels_avx512() { return kernels; }

}  // namespace fusion
