// The bf16 conv micro-kernels (AVX-512 BF16 intrinsics; xsimd 8.1 does not wrap vdpbf16ps).
// Compiled with -mavx512bf16 on top of the AVX-512 flags; exports only kernels_avx512_bf16(), its
// registry entries.
//
//   the MR x 32 tile of conv_tile_avx512.hpp with vdpbf16ps on bf16 pairs, fp32 accumulators
//   starting at the bias
// and the Winograd F(2x2, 3x3) tile transforms of winograd_conv.hpp, 16 channels at a time
// (a scalar loop for the tail), with
//   B^T = [1  0 -1  0]      A^T = [1  1  1  0]
//         [0  1  1  0]            [0  1 -1 -1]
//         [0 -1  1  0]
//         [0  1  0 -1]
// each applied to the columns of the tile, then to its rows.
#include <immintrin.h>

#include <cstring>

#include "conv_tile_avx512.hpp"
#include "epilogue_avx512.hpp"
#include "kernels/kernel_registry.hpp"
#include "tile_rows.hpp"
#include "winograd_common.hpp"

namespace fusion {
namespace {

// The bf16 dot of the shared AVX-512 tile (conv_tile_avx512.hpp): fp32 accumulators that start at
// the bias, vdpbf16ps on bf16 pairs.
struct Bf16Dot {
  using Acc = __m512;
  using A = std::uint16_t;
  __m512 bias[2];
  Bf16Dot(const ConvTileArgs&, const float* b) : bias{_mm512_load_ps(b), _mm512_load_ps(b + 16)} {}
  __m512 start(std::size_t v) const { return bias[v]; }
  static __m512 dot(__m512 acc, __m512i x, __m512i w) { return _mm512_dpbf16_ps(acc, (__m512bh)x, (__m512bh)w); }
  __m512 finish(__m512 acc, std::size_t) const { return acc; }
};

template <std::size_t MR>
void bf16_conv_tile(const ConvTileArgs& a) {
  lowp_conv_tile_avx512<Bf16Dot, MR>(a);
}

// bf16 <-> fp32 for 16 channels; the store rounds to nearest even (vcvtneps2bf16).
// (The zero-masked forms: GCC 12 warns that the plain ones read an uninitialised pass-through.)
inline __m512 load16_bf16(const std::uint16_t* p) {
  const __m512i wide = _mm512_maskz_cvtepu16_epi32(0xFFFF, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)));
  return _mm512_castsi512_ps(_mm512_maskz_slli_epi32(0xFFFF, wide, 16));
}
inline void store16_bf16(std::uint16_t* p, __m512 v) {
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), (__m256i)_mm512_cvtneps_pbh(v));
}

// r = B^T d for one column (or row) of four values; T = __m512 (GCC's vector arithmetic) or float.
template <class T>
inline void input_1d(const T (&d)[4], T (&r)[4]) {
  r[0] = d[0] - d[2];
  r[1] = d[1] + d[2];
  r[2] = d[2] - d[1];
  r[3] = d[1] - d[3];
}
// y = A^T m for one column (or row) of four values.
template <class T>
inline void output_1d(const T (&m)[4], T (&y)[2]) {
  y[0] = m[0] + m[1] + m[2];
  y[1] = m[1] - m[2] - m[3];
}

void bf16_winograd_input(const WinogradInputArgs& a) {
  auto one_d = [](const auto (&d)[4], auto (&r)[4]) { input_1d(d, r); };
  auto patch = [&](std::size_t p) { return static_cast<const std::uint16_t*>(a.patch[p]); };
  auto* v_out = static_cast<std::uint16_t*>(a.v);
  std::size_t c = 0;
  for (; c + 16 <= a.channels; c += 16)
    winograd::transform_2d<4, 4, __m512>([&](std::size_t p) { return load16_bf16(patch(p) + c); },
                            [&](std::size_t xi, __m512 v) { store16_bf16(v_out + xi * a.v_stride + c, v); }, one_d);
  for (; c < a.channels; ++c)
    winograd::transform_2d<4, 4, float>([&](std::size_t p) { return bf16_to_float(patch(p)[c]); },
                           [&](std::size_t xi, float v) { v_out[xi * a.v_stride + c] = float_to_bf16(v); }, one_d);
}

inline float activate_scalar(float x, Activation act, float slope) {
  if (act == Activation::relu) return x > 0.0f ? x : 0.0f;
  if (act == Activation::leaky_relu) return x < 0.0f ? x * slope : x;
  return x;
}

void bf16_winograd_output(const WinogradOutputArgs& a) {
  const bool output_bf16 = a.output == ElementType::bf16;
  auto one_d = [](const auto (&m)[4], auto (&y)[2]) { output_1d(m, y); };
  std::size_t c = 0;
  for (; c + 16 <= a.channels; c += 16) {
    const __m512 bias = _mm512_loadu_ps(a.bias + c);
    winograd::transform_2d<4, 2, __m512>([&](std::size_t xi) { return _mm512_loadu_ps(a.m + xi * a.m_stride + c); },
                            [&](std::size_t p, __m512 y) {
                              if (!a.out[p]) return;
                              const __m512 v = activate(_mm512_add_ps(y, bias), a.activation, a.slope);
                              if (output_bf16) store16_bf16(static_cast<std::uint16_t*>(a.out[p]) + c, v);
                              else _mm512_storeu_ps(static_cast<float*>(a.out[p]) + c, v);
                            },
                            one_d);
  }
  for (; c < a.channels; ++c)
    winograd::transform_2d<4, 2, float>([&](std::size_t xi) { return a.m[xi * a.m_stride + c]; },
                           [&](std::size_t p, float y) {
                             if (!a.out[p]) return;
                             const float v = activate_scalar(y + a.bias[c], a.activation, a.slope);
                             if (output_bf16) static_cast<std::uint16_t*>(a.out[p])[c] = float_to_bf16(v);
                             else static_cast<float*>(a.out[p])[c] = v;
                           },
                           one_d);
}

// Linear rows, four at a time: 32 bf16 weights of each row against 32 bf16 inputs per vdpbf16ps,
// the tail of `in` through a masked load of the input (the weight rows are zero past `in`).
inline float finish_row(__m512 acc, const LinearArgs& a, std::size_t r) {
  return activate_scalar(_mm512_reduce_add_ps(acc) + a.bias[r], a.activation, a.slope);
}

void bf16_linear_rows(const LinearArgs& a) {
  const auto* weight = static_cast<const std::uint16_t*>(a.weight);
  const auto* input = static_cast<const std::uint16_t*>(a.input);
  const std::size_t full = a.in / 32 * 32, tail = a.in - full;
  const __mmask32 tail_mask = static_cast<__mmask32>(tail ? (1u << tail) - 1u : 0u);
  std::size_t r = a.row_begin;
  for (; r + 4 <= a.row_end; r += 4) {
    const std::uint16_t* w = weight + r * a.row_stride;
    __m512 acc0 = _mm512_setzero_ps(), acc1 = _mm512_setzero_ps(), acc2 = _mm512_setzero_ps(), acc3 = _mm512_setzero_ps();
    for (std::size_t k = 0; k < full; k += 32) {
      const __m512bh x = (__m512bh)_mm512_loadu_si512(input + k);
      acc0 = _mm512_dpbf16_ps(acc0, x, (__m512bh)_mm512_load_si512(w + k));
      acc1 = _mm512_dpbf16_ps(acc1, x, (__m512bh)_mm512_load_si512(w + a.row_stride + k));
      acc2 = _mm512_dpbf16_ps(acc2, x, (__m512bh)_mm512_load_si512(w + 2 * a.row_stride + k));
      acc3 = _mm512_dpbf16_ps(acc3, x, (__m512bh)_mm512_load_si512(w + 3 * a.row_stride + k));
    }
    if (tail) {
      const __m512bh x = (__m512bh)_mm512_maskz_loadu_epi16(tail_mask, input + full);
      acc0 = _mm512_dpbf16_ps(acc0, x, (__m512bh)_mm512_load_si512(w + full));
      acc1 = _mm512_dpbf16_ps(acc1, x, (__m512bh)_mm512_load_si512(w + a.row_stride + full));
      acc2 = _mm512_dpbf16_ps(acc2, x, (__m512bh)_mm512_load_si512(w + 2 * a.row_stride + full));
      acc3 = _mm512_dpbf16_ps(acc3, x, (__m512bh)_mm512_load_si512(w + 3 * a.row_stride + full));
    }
    a.output[r] = finish_row(acc0, a, r);
    a.output[r + 1] = finish_row(acc1, a, r + 1);
    a.output[r + 2] = finish_row(acc2, a, r + 2);
    a.output[r + 3] = finish_row(acc3, a, r + 3);
  }
  for (; r < a.row_end; ++r) {
    const std::uint16_t* w = weight + r * a.row_stride;
    __m512 acc = _mm512_setzero_ps();
    for (std::size_t k = 0; k < full; k += 32)
      acc = _mm512_dpbf16_ps(acc, (__m512bh)_mm512_loadu_si512(input + k), (__m512bh)_mm512_load_si512(w + k));
    if (tail)
      acc = _mm512_dpbf16_ps(acc, (__m512bh)_mm512_maskz_loadu_epi16(tail_mask, input + full),
                             (__m512bh)_mm512_load_si512(w + full));
    a.output[r] = finish_row(acc, a, r);
  }
}

constexpr KernelEntry entries[] = {  // constant-initialised: no start-up code compiled with this file's flags
    FUSION_CONV_TILE_ENTRY(bf16, Isa::avx512, "avx512bf16", "avx512bf16", 13, 32, &bf16_conv_tile<13>),
    FUSION_CONV_TILE_ENTRY(bf16, Isa::avx512, "avx512bf16", "avx512bf16", 12, 32, &bf16_conv_tile<12>),
    FUSION_CONV_TILE_ENTRY(bf16, Isa::avx512, "avx512bf16", "avx512bf16", 7, 32, &bf16_conv_tile<7>),
    {KernelOp::winograd_input, ElementType::bf16, Isa::avx512, "avx512bf16", 0, 0, "bf16_winograd_f2x2_input__avx512bf16",
     &bf16_winograd_input},
    {KernelOp::winograd_output, ElementType::bf16, Isa::avx512, "avx512bf16", 0, 0, "bf16_winograd_f2x2_output_bias_act__avx512bf16",
     &bf16_winograd_output},
    {KernelOp::linear_rows, ElementType::bf16, Isa::avx512, "avx512bf16", 0, 0, "bf16_linear_rows_4__avx512bf16", &bf16_linear_rows},
};

}  // namespace

KernelList kernels_avx512_bf16() { return {entries, sizeof(entries) / sizeof(entries[0])}; }

}  // namespace fusion
