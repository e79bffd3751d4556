// The MR x 32 conv tile of the AVX-512 low-precision element types (kernels_avx512_bf16.cpp,
// kernels_avx512_vnni.cpp), written once over the element type's dot instruction:
//   acc[MR][2] (16 channels each) <- Dot::start (bf16: the bias; int8: 0)
//   for each kernel row r, for each 4-byte group g of its run (bf16 pairs, int8 quads):
//     w0, w1 = panel[(r * run / G + g)][32 channels][G]          (two zmm)
//     acc[i][v] = Dot::dot(acc[i][v], broadcast32(A_i[G g .. G g + G - 1]), w_v)
//   y = Dot::finish(acc, v) (bf16: acc; int8: multiplier * float(acc) + offset), the activation,
//   and RowStore's masked store as fp32, bf16 or requantised u8.
// Included by those AVX-512-compiled files only; internal linkage (engine notes, ODR).
#pragma once

#include <immintrin.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "epilogue_avx512.hpp"
#include "kernels/kernel_args.hpp"
#include "tile_rows.hpp"

namespace fusion {
namespace {

template <class Dot, std::size_t MR>
[[gnu::noinline]] void lowp_conv_tile_avx512(const ConvTileArgs& a) {
  using Acc = typename Dot::Acc;
  using A = typename Dot::A;
  constexpr std::size_t group = 4 / sizeof(A);
  const float* bias = static_cast<const float*>(a.panel);  // int8: the offsets
  const Dot dot(a, bias);
  Acc acc[MR][2];
#pragma GCC unroll 16
  for (std::size_t i = 0; i < MR; ++i) {
    acc[i][0] = dot.start(0);
    acc[i][1] = dot.start(1);
  }
  const auto* bp = reinterpret_cast<const unsigned char*>(bias + 32);
  const std::size_t groups = a.row_run / group;
  for (std::size_t r = 0; r < a.kernel_rows; ++r) {
    const A* ap[MR];
    tile_rows(a, r, ap);
    for (std::size_t g = 0; g < groups; ++g) {
      const __m512i w0 = _mm512_load_si512(bp), w1 = _mm512_load_si512(bp + 64);
#pragma GCC unroll 16
      for (std::size_t i = 0; i < MR; ++i) {
        std::int32_t bits;
        std::memcpy(&bits, ap[i] + group * g, 4);
        const __m512i x = _mm512_set1_epi32(bits);
        acc[i][0] = Dot::dot(acc[i][0], x, w0);
        acc[i][1] = Dot::dot(acc[i][1], x, w1);
      }
      bp += 128;
    }
  }
  const RowStore out(a.n_valid, a.output, a.output_inv_scale, a.output_zero_point);
  for (std::size_t i = 0; i < MR; ++i) {
    if (i >= a.m_valid) break;
    out.store(a.c_rows[i], activate(dot.finish(acc[i][0], 0), a.activation, a.slope),
              activate(dot.finish(acc[i][1], 1), a.activation, a.slope));
  }
}

}  // namespace
}  // namespace fusion
