// Winograd F(4x4, 3x3) tile transforms, instantiated once per ISA file like kernels_impl.hpp (and
// under the same rules: anonymous namespace, every xsimd type names its arch, batch(x) broadcasts).
//
// The matrices (Lavin & Gray 2016, interpolation points 0, ±1, ±2, ∞):
//   B^T = [4  0 -5  0  1  0]      A^T = [1  1  1  1  1  0]
//         [0 -4 -4  1  1  0]            [0  1 -1  2 -2  0]
//         [0  4 -4 -1  1  0]            [0  1  1  4  4  0]
//         [0 -2 -1  2  1  0]            [0  1 -1  8 -8  1]
//         [0  2 -1 -2  1  0]
//         [0  4  0 -5  0  1]
// (G, for the weights, is applied once at packing: winograd_conv.cpp.) Each transform is applied
// to the columns of the tile, then to its rows. The arithmetic is written once for T = a batch
// (W channels at a time) and T = float (the channel tail), so both take the same order.
#pragma once

#include <cstddef>

#include "kernels/kernel_args.hpp"
#include "winograd_common.hpp"

namespace fusion {
namespace {

// r = B^T d for one column (or row) of six values.
template <class T>
inline void winograd_input_1d(const T (&d)[6], T (&r)[6]) {
  const T four(4.0f), five(5.0f), two(2.0f);
  r[0] = four * d[0] - five * d[2] + d[4];
  r[1] = d[3] + d[4] - four * (d[1] + d[2]);
  r[2] = four * (d[1] - d[2]) + d[4] - d[3];
  r[3] = two * (d[3] - d[1]) + d[4] - d[2];
  r[4] = two * (d[1] - d[3]) + d[4] - d[2];
  r[5] = four * d[1] - five * d[3] + d[5];
}

// y = A^T m for one column (or row) of six values.
template <class T>
inline void winograd_output_1d(const T (&m)[6], T (&y)[4]) {
  const T two(2.0f), four(4.0f), eight(8.0f);
  const T s12 = m[1] + m[2], d12 = m[1] - m[2];
  const T s34 = m[3] + m[4], d34 = m[3] - m[4];
  y[0] = m[0] + s12 + s34;
  y[1] = d12 + two * d34;
  y[2] = s12 + four * s34;
  y[3] = d12 + eight * d34 + m[5];
}

template <class T, class Load, class Store>
inline void winograd_input_block(Load load, Store store) {
  winograd::transform_2d<6, 6, T>(load, store, [](const T (&d)[6], T (&r)[6]) { winograd_input_1d(d, r); });
}

template <class T, class Load, class Store>
inline void winograd_output_block(Load load, Store store) {
  winograd::transform_2d<6, 4, T>(load, store, [](const T (&m)[6], T (&y)[4]) { winograd_output_1d(m, y); });
}

template <class Arch>
void winograd_input(const WinogradInputArgs& a) {
  using batch = xsimd::batch<float, Arch>;
  constexpr std::size_t W = batch::size;
  auto patch = [&](std::size_t p) { return static_cast<const float*>(a.patch[p]); };
  float* out = static_cast<float*>(a.v);
  std::size_t c = 0;
  for (; c + W <= a.channels; c += W)
    winograd_input_block<batch>([&](std::size_t p) { return batch::load_unaligned(patch(p) + c); },
                                [&](std::size_t xi, batch v) { v.store_unaligned(out + xi * a.v_stride + c); });
  for (; c < a.channels; ++c)
    winograd_input_block<float>([&](std::size_t p) { return patch(p)[c]; },
                                [&](std::size_t xi, float v) { out[xi * a.v_stride + c] = v; });
}

template <class Arch>
void winograd_output(const WinogradOutputArgs& a) {
  using batch = xsimd::batch<float, Arch>;
  constexpr std::size_t W = batch::size;
  const Activation act = a.activation;
  const float slope = a.slope;
  auto out = [&](std::size_t p) { return static_cast<float*>(a.out[p]); };  // f32 output only
  std::size_t c = 0;
  for (; c + W <= a.channels; c += W) {
    const batch bias = batch::load_unaligned(a.bias + c);
    winograd_output_block<batch>([&](std::size_t xi) { return batch::load_unaligned(a.m + xi * a.m_stride + c); },
                                 [&](std::size_t p, batch y) {
                                   if (out(p)) apply_activation<Arch>(y + bias, act, slope).store_unaligned(out(p) + c);
                                 });
  }
  for (; c < a.channels; ++c)
    winograd_output_block<float>([&](std::size_t xi) { return a.m[xi * a.m_stride + c]; },
                                 [&](std::size_t p, float y) {
                                   if (out(p)) out(p)[c] = apply_activation_scalar(y + a.bias[c], act, slope);
                                 });
}

}  // namespace
}  // namespace fusion
