// The Winograd convolution's pieces that are not the run (winograd_conv.hpp: F(4x4, 3x3) in fp32,
// F(2x2, 3x3) in bf16): the separable 2D tile transform the kernels apply, the geometry of the
// (polyphase) virtual input and its tiles, and the transformed and remapped weights. Portable code,
// no ISA; the transforms' 1D steps stay with each element type's kernels.
#pragma once

#include <cstddef>
#include <vector>

#include "fusion/kernels/conv2d.hpp"

namespace fusion::winograd {

// A separable 2D transform of one In x In tile, for one T (a vector of channels, or one float):
// `one_d` (In values -> Out) on each column, then on each row of the result: Out x Out values,
// stored row-major. Input transforms have Out = In, output transforms Out = In - 2.
template <std::size_t In, std::size_t Out, class T, class Load, class Store, class OneD>
inline void transform_2d(Load load, Store store, OneD one_d) {
  T t[Out][In];
  for (std::size_t j = 0; j < In; ++j) {
    T col[In], out[Out];
    for (std::size_t i = 0; i < In; ++i) col[i] = load(i * In + j);
    one_d(col, out);
    for (std::size_t i = 0; i < Out; ++i) t[i][j] = out[i];
  }
  for (std::size_t i = 0; i < Out; ++i) {
    T out[Out];
    one_d(t[i], out);
    for (std::size_t j = 0; j < Out; ++j) store(i * Out + j, out[j]);
  }
}

// The virtual input of a Winograd convolution: a 3x3 stride-1 convolution's input (phases 1), or a
// 5x5 stride-2 one's polyphase view (phases 2: channel (dy, dx, ci) of virtual pixel (y, x) is
// input pixel (2y + dy, 2x + dx)), cut into square tiles of output pixels.
struct Geometry {
  std::size_t phases = 1;
  std::size_t out_h = 0, out_w = 0;  // = the virtual input's size
  std::size_t channels = 0;          // phases^2 Cin
  std::size_t tiles_w = 0, tiles = 0;
};

// The geometry of an input of height x width in tiles of tile x tile outputs.
inline Geometry geometry(const Conv2dShape& shape, std::size_t height, std::size_t width, std::size_t tile) {
  Geometry g;
  g.phases = shape.stride_h;
  g.out_h = height / g.phases;
  g.out_w = width / g.phases;
  g.channels = g.phases * g.phases * shape.in_channels;
  g.tiles_w = (g.out_w + tile - 1) / tile;
  g.tiles = ((g.out_h + tile - 1) / tile) * g.tiles_w;
  return g;
}

// U[xi] = (G g' G^T)[xi] for every output channel and virtual channel, in double, rounded to float
// once: [N * N][Cout][C], N = the transformed tile's side. Virtual channel (dy, dx, ci) holds tap
// w[2a + dy][2b + dx] (zero past the 5x5 kernel) for phases 2, w[a][b] for phases 1.
template <std::size_t N>
std::vector<float> transformed_weights(const Conv2dShape& shape, const float* weight, const Geometry& g,
                                       const double (&gm)[N][3]) {
  const std::size_t cin = shape.in_channels, cout = shape.out_channels, k = shape.kernel_h, p = g.phases;
  std::vector<float> u_all(N * N * cout * g.channels);
  for (std::size_t n = 0; n < cout; ++n)
    for (std::size_t dy = 0; dy < p; ++dy)
      for (std::size_t dx = 0; dx < p; ++dx)
        for (std::size_t ci = 0; ci < cin; ++ci) {
          double w[3][3];
          for (std::size_t a = 0; a < 3; ++a)
            for (std::size_t b = 0; b < 3; ++b) {
              const std::size_t r = p * a + dy, c = p * b + dx;
              w[a][b] = (r < k && c < k) ? double(weight[((n * cin + ci) * k + r) * k + c]) : 0.0;
            }
          const std::size_t cv = (dy * p + dx) * cin + ci;
          for (std::size_t a = 0; a < N; ++a)
            for (std::size_t b = 0; b < N; ++b) {
              double s = 0.0;
              for (std::size_t r = 0; r < 3; ++r)
                for (std::size_t c = 0; c < 3; ++c) s += gm[a][r] * w[r][c] * gm[b][c];
              u_all[((a * N + b) * cout + n) * g.channels + cv] = static_cast<float>(s);
            }
        }
  return u_all;
}

// The n x n patch (n = tile + 2) of tile t for polyphase row dy: pointers to the virtual pixels
// from (ty * tile - 1, tx * tile - 1), each the `phases * Cin` contiguous elements of input pixel
// (phases y + dy, phases x); those outside the image point at `zeros`. Strides in bytes.
inline void tile_patch(const Geometry& g, std::size_t tile, std::size_t t, std::size_t dy, const unsigned char* input,
                       std::size_t row_bytes, std::size_t pixel_bytes, const void* zeros, const void** patch) {
  const std::size_t n = tile + 2;
  const std::size_t y0 = (t / g.tiles_w) * tile, x0 = (t % g.tiles_w) * tile;
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c) {
      const std::size_t y = y0 + r - 1, x = x0 + c - 1;  // unsigned: -1 wraps and fails the test
      patch[r * n + c] = (y < g.out_h && x < g.out_w)
                             ? input + (g.phases * y + dy) * row_bytes + g.phases * x * pixel_bytes
                             : zeros;
    }
}

}  // namespace fusion::winograd
