// The direct convolution's weight packing and threaded loops over tiles (direct_conv.cpp, and the
// GEMMs of winograd_conv.cpp), the same for every element type.
//
// Packing. A panel of NR output channels is [NR f32 bias][K / G][NR][G] values of the element
// type, G = 4 bytes / sizeof(element) (f32: 1, bf16: 2 — the pairs `vdpbf16ps` multiplies, int8: 4),
// K = KH * KW * Cin ordered (kh, kw, ci). Value (k, j) sits at ((k / G) * NR + j) * G + k % G. Past
// Cout the panel is zero.
//
// Tiles. M = Ho * Wo output pixels in tiles of MR, N = Cout in tiles of NR, N-major, claimed in
// chunks by the worker pool (parallel_blocks.hpp). For each tile the loop gives the MR input row
// pointers (the receptive field's top-left, rows past M repeat the last valid pixel) and the output
// pixels, and the caller's micro-kernel call does the rest.
//
// AMX blocks (for_each_amx_block, bf16 and int8 on Intel AMX): runs of R = min(16, Wo) consecutive
// pixels of one output row (an A tile's rows), the last run of a row shifted left to end at the
// row's end (its pixels already covered are not stored again), taken two at a time, by panels;
// blocks ordered as the tiles above (PartedBlocks of (run pair, panel)).
#pragma once

#include <cstddef>
#include <cstdint>

#include "fusion/kernels/conv2d.hpp"
#include "kernels/kernel_args.hpp"
#include "fusion/kernels/parallel_blocks.hpp"

namespace fusion::conv_tiles {

// Bytes of one packed panel: the f32 bias row, then K values in groups of G.
template <class Elem>
constexpr std::size_t panel_bytes(std::size_t nr, std::size_t k_total) {
  return nr * sizeof(float) + k_total * nr * sizeof(Elem);
}

// weight: PyTorch [Cout][Cin][KH][KW]; bias [Cout] or nullptr; convert: float -> Elem.
template <class Elem, class Convert>
void pack_panels(const Conv2dShape& shape, std::size_t nr, const float* weight, const float* bias, unsigned char* base,
                 Convert convert) {
  constexpr std::size_t group = sizeof(float) / sizeof(Elem);
  const std::size_t cin = shape.in_channels, cout = shape.out_channels;
  const std::size_t kh = shape.kernel_h, kw = shape.kernel_w;
  const std::size_t k_total = kh * kw * cin;
  const std::size_t bytes = panel_bytes<Elem>(nr, k_total);
  const std::size_t panels = (cout + nr - 1) / nr;
  for (std::size_t p = 0; p < panels; ++p) {
    float* bias_row = reinterpret_cast<float*>(base + p * bytes);
    Elem* values = reinterpret_cast<Elem*>(bias_row + nr);
    for (std::size_t j = 0; j < nr; ++j) {
      const std::size_t n = p * nr + j;
      if (n >= cout) continue;
      bias_row[j] = bias ? bias[n] : 0.0f;
      for (std::size_t r = 0; r < kh; ++r)
        for (std::size_t s = 0; s < kw; ++s)
          for (std::size_t ci = 0; ci < cin; ++ci) {
            const std::size_t k = (r * kw + s) * cin + ci;
            values[((k / group) * nr + j) * group + k % group] = convert(weight[((n * cin + ci) * kh + r) * kw + s]);
          }
    }
  }
}

// One tile as the loop hands it over: a_rows[MR], and the output pixel (oh, ow) of each row.
struct Tile {
  const void* const* a_rows;
  const std::size_t* out_row;  // [MR] oh
  const std::size_t* out_col;  // [MR] ow
  std::size_t panel;           // N tile index
  std::size_t n0, m_valid, n_valid;
};

// input_origin: the input pixel (0, 0) of the padded view (pad rows and columns before the data);
// input_row_stride in elements of elem_bytes bytes.
template <class TileFn>
void for_each_tile(const Conv2dShape& shape, std::size_t out_h, std::size_t out_w, std::size_t mr, std::size_t nr,
                   const void* input_origin, std::size_t input_row_stride, std::size_t elem_bytes, int threads,
                   TileFn&& tile_fn) {
  const std::size_t m_total = out_h * out_w;
  const std::size_t m_tiles = (m_total + mr - 1) / mr;
  const std::size_t n_tiles = (shape.out_channels + nr - 1) / nr;
  const std::size_t row_bytes = input_row_stride * elem_bytes, pixel_bytes = shape.in_channels * elem_bytes;
  const std::size_t sh = shape.stride_h, sw = shape.stride_w;
  const auto* origin = static_cast<const unsigned char*>(input_origin);
  const std::size_t weight_bytes = shape.kernel_h * shape.kernel_w * shape.in_channels * shape.out_channels * elem_bytes;
  const PartedBlocks order{m_tiles, n_tiles, region_parts(threads, weight_bytes, kRegionFirstMaxWeightBytes)};
  auto run_tiles = [&](std::size_t begin, std::size_t end) {
    const void* a_rows[kMaxMr];
    std::size_t out_row[kMaxMr], out_col[kMaxMr];
    for (std::size_t t = begin; t < end; ++t) {
      std::size_t nt, mt;
      order.block(t, nt, mt);
      const std::size_t m0 = mt * mr;
      const std::size_t m_valid = m_total - m0 < mr ? m_total - m0 : mr;
      const std::size_t n0 = nt * nr;
      const std::size_t n_valid = shape.out_channels - n0 < nr ? shape.out_channels - n0 : nr;
      for (std::size_t i = 0; i < mr; ++i) {
        const std::size_t m = m0 + (i < m_valid ? i : m_valid - 1);
        out_row[i] = m / out_w;
        out_col[i] = m % out_w;
        a_rows[i] = origin + out_row[i] * sh * row_bytes + out_col[i] * sw * pixel_bytes;
      }
      tile_fn(Tile{a_rows, out_row, out_col, nt, n0, m_valid, n_valid});
    }
  };
  parallel_blocks(threads, m_tiles * n_tiles, run_tiles);
}

struct AmxRun {
  std::size_t out_row, out_col;  // its first pixel
  std::size_t first_store;       // pixels before it were stored by the previous run of the row
};

// fn(panel, runs, run_count): run_count 1 or 2 runs of `amx_run_pixels(out_w)` pixels each.
inline std::size_t amx_run_pixels(std::size_t out_w) { return out_w < 16 ? out_w : 16; }
template <class BlockFn>
void for_each_amx_block(std::size_t out_h, std::size_t out_w, std::size_t panels, std::size_t weight_bytes, int threads,
                        BlockFn&& block_fn) {
  const std::size_t pixels = amx_run_pixels(out_w);
  const std::size_t runs_per_row = (out_w + pixels - 1) / pixels;
  const std::size_t runs = out_h * runs_per_row, pairs = (runs + 1) / 2;
  const PartedBlocks order{pairs, panels, region_parts(threads, weight_bytes, kRegionFirstMaxWeightBytes)};
  auto run_blocks = [&](std::size_t begin, std::size_t end) {
    for (std::size_t b = begin; b < end; ++b) {
      std::size_t panel, pair;
      order.block(b, panel, pair);
      AmxRun block[2];
      std::size_t count = 0;
      for (; count < 2 && 2 * pair + count < runs; ++count) {
        const std::size_t run = 2 * pair + count, j = run % runs_per_row;
        const std::size_t col = (j + 1) * pixels <= out_w ? j * pixels : out_w - pixels;
        block[count] = AmxRun{run / runs_per_row, col, j * pixels - col};
      }
      block_fn(panel, block, count);
    }
  };
  parallel_blocks(threads, order.count(), run_blocks);
}

}  // namespace fusion::conv_tiles
