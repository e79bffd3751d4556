// Micro-kernel templates, instantiated once per ISA file (kernels_sse2/avx2/avx512.cpp).
//
// This header is included by each per-ISA file after <xsimd/xsimd.hpp> and puts everything in an
// anonymous namespace, so the AVX-512 instantiation can never be picked by the linker for the AVX2
// path (engine notes, pitfall 6). Every xsimd type spells out its arch (pitfall 5); broadcasts use
// batch(x), not batch{x} (pitfall 4). No std:: templates are instantiated here.
//
// Conv tile, MR x NR with NR = NV vectors:            A (implicit im2col, row pointers)
//   acc[MR][NV] <- bias row of the panel               a_rows[i] + r * input_row_stride
//   for each kernel row r, for k in row_run:           -> row_run contiguous floats
//     b[v] = panel[(r * row_run + k) * NR + v * W]
//     acc[i][v] += broadcast(A[i][k]) * b[v]
//   activation in registers, one store per row
#pragma once

#include <cstddef>
#include <cstring>

#include "kernels/kernel_args.hpp"
#include "kernels/kernel_registry.hpp"
#include "kernels/tile_rows.hpp"

namespace fusion {
namespace {

template <class Arch>
inline xsimd::batch<float, Arch> apply_activation(xsimd::batch<float, Arch> x, Activation act,
                                                  float slope) {
  using batch = xsimd::batch<float, Arch>;
  if (act == Activation::relu) return xsimd::max(x, batch(0.0f));
  if (act == Activation::leaky_relu) return xsimd::select(x < batch(0.0f), x * batch(slope), x);
  return x;
}

inline float apply_activation_scalar(float x, Activation act, float slope) {
  if (act == Activation::relu) return x > 0.0f ? x : 0.0f;
  if (act == Activation::leaky_relu) return x < 0.0f ? x * slope : x;
  return x;
}

template <class Arch, std::size_t MR, std::size_t NV>
[[gnu::noinline]] void conv_tile(const ConvTileArgs& args) {
  using batch = xsimd::batch<float, Arch>;
  constexpr std::size_t W = batch::size;
  constexpr std::size_t NR = W * NV;

  batch acc[MR][NV];
  const float* bp = static_cast<const float*>(args.panel);
#pragma GCC unroll 4
  for (std::size_t v = 0; v < NV; ++v) {
    const batch bias = batch::load_aligned(bp + v * W);
#pragma GCC unroll 16
    for (std::size_t i = 0; i < MR; ++i) acc[i][v] = bias;
  }
  bp += NR;

  const std::size_t run = args.row_run;
  for (std::size_t r = 0; r < args.kernel_rows; ++r) {
    const float* ap[MR];
    tile_rows(args, r, ap);
    for (std::size_t k = 0; k < run; ++k) {
      batch b[NV];
#pragma GCC unroll 4
      for (std::size_t v = 0; v < NV; ++v) b[v] = batch::load_aligned(bp + v * W);
#pragma GCC unroll 16
      for (std::size_t i = 0; i < MR; ++i) {
        const batch a(ap[i][k]);
#pragma GCC unroll 4
        for (std::size_t v = 0; v < NV; ++v) acc[i][v] = xsimd::fma(a, b[v], acc[i][v]);
      }
      bp += NR;
    }
  }

  const Activation act = args.activation;
  const float slope = args.slope;
  const std::size_t n_valid = args.n_valid;
  for (std::size_t i = 0; i < MR; ++i) {
    if (i >= args.m_valid) break;
    float* c = static_cast<float*>(args.c_rows[i]);
#pragma GCC unroll 4
    for (std::size_t v = 0; v < NV; ++v) {
      const batch y = apply_activation<Arch>(acc[i][v], act, slope);
      if ((v + 1) * W <= n_valid) {
        y.store_unaligned(c + v * W);
      } else if (v * W < n_valid) {
        alignas(64) float tmp[W];
        y.store_aligned(tmp);
        std::memcpy(c + v * W, tmp, (n_valid - v * W) * sizeof(float));
      }
    }
  }
}

// One row's dot product; the same arithmetic order whichever caller, so results do not depend on
// how rows are grouped or split over threads.
template <class Arch>
inline float linear_dot(const float* w, const float* x, std::size_t in) {
  using batch = xsimd::batch<float, Arch>;
  constexpr std::size_t W = batch::size;
  batch s(0.0f);
  std::size_t k = 0;
  for (; k + W <= in; k += W) s = xsimd::fma(batch::load_unaligned(w + k), batch::load_unaligned(x + k), s);
  float total = xsimd::hadd(s);
  for (; k < in; ++k) total += w[k] * x[k];
  return total;
}

template <class Arch>
void linear_rows(const LinearArgs& a) {
  using batch = xsimd::batch<float, Arch>;
  constexpr std::size_t W = batch::size;
  const std::size_t in = a.in;
  const float* weight = static_cast<const float*>(a.weight);
  const float* input = static_cast<const float*>(a.input);
  std::size_t r = a.row_begin;
  for (; r + 4 <= a.row_end; r += 4) {
    const float* w0 = weight + r * a.row_stride;
    const float* w1 = w0 + a.row_stride;
    const float* w2 = w1 + a.row_stride;
    const float* w3 = w2 + a.row_stride;
    batch s0(0.0f), s1(0.0f), s2(0.0f), s3(0.0f);
    std::size_t k = 0;
    for (; k + W <= in; k += W) {
      const batch x = batch::load_unaligned(input + k);
      s0 = xsimd::fma(batch::load_unaligned(w0 + k), x, s0);
      s1 = xsimd::fma(batch::load_unaligned(w1 + k), x, s1);
      s2 = xsimd::fma(batch::load_unaligned(w2 + k), x, s2);
      s3 = xsimd::fma(batch::load_unaligned(w3 + k), x, s3);
    }
    float t[4] = {xsimd::hadd(s0), xsimd::hadd(s1), xsimd::hadd(s2), xsimd::hadd(s3)};
    for (; k < in; ++k) {
      t[0] += w0[k] * input[k];
      t[1] += w1[k] * input[k];
      t[2] += w2[k] * input[k];
      t[3] += w3[k] * input[k];
    }
    for (std::size_t j = 0; j < 4; ++j)
      a.output[r + j] = apply_activation_scalar(t[j] + a.bias[r + j], a.activation, a.slope);
  }
  for (; r < a.row_end; ++r) {
    const float t = linear_dot<Arch>(weight + r * a.row_stride, input, in);
    a.output[r] = apply_activation_scalar(t + a.bias[r], a.activation, a.slope);
  }
}

template <class Arch>
void avg_pool(const AvgPoolArgs& a) {
  using batch = xsimd::batch<float, Arch>;
  constexpr std::size_t W = batch::size;
  const float count = static_cast<float>(a.kernel_h * a.kernel_w);
  const std::size_t C = a.channels;
  for (std::size_t oh = 0; oh < a.out_height; ++oh) {
    for (std::size_t ow = 0; ow < a.out_width; ++ow) {
      const float* window = a.input + oh * a.stride_h * a.input_row_stride + ow * a.stride_w * C;
      float* out = a.output + oh * a.output_row_stride + ow * C;
      std::size_t c = 0;
      for (; c + W <= C; c += W) {
        batch s(0.0f);
        for (std::size_t kh = 0; kh < a.kernel_h; ++kh)
          for (std::size_t kw = 0; kw < a.kernel_w; ++kw)
            s += batch::load_unaligned(window + kh * a.input_row_stride + kw * C + c);
        (s / batch(count)).store_unaligned(out + c);
      }
      for (; c < C; ++c) {
        float s = 0.0f;
        for (std::size_t kh = 0; kh < a.kernel_h; ++kh)
          for (std::size_t kw = 0; kw < a.kernel_w; ++kw) s += window[kh * a.input_row_stride + kw * C + c];
        out[c] = s / count;
      }
    }
  }
}

template <class Arch>
void sigmoid(const float* x, float* y, std::size_t n) {
  using batch = xsimd::batch<float, Arch>;
  constexpr std::size_t W = batch::size;
  const batch one(1.0f);
  std::size_t i = 0;
  for (; i + W <= n; i += W) {
    const batch v = batch::load_unaligned(x + i);
    (one / (one + xsimd::exp(-v))).store_unaligned(y + i);
  }
  if (i < n) {  // tail through one padded vector, so every element takes the same path
    alignas(64) float tmp[W] = {};
    std::memcpy(tmp, x + i, (n - i) * sizeof(float));
    const batch v = batch::load_aligned(tmp);
    (one / (one + xsimd::exp(-v))).store_aligned(tmp);
    std::memcpy(y + i, tmp, (n - i) * sizeof(float));
  }
}

template <class Arch>
[[gnu::noinline]] float fma_peak(std::size_t iterations) {
  using batch = xsimd::batch<float, Arch>;
  constexpr std::size_t kAcc = 12;
  batch acc[kAcc];
  for (std::size_t i = 0; i < kAcc; ++i) acc[i] = batch(float(i) * 1e-3f);
  const batch a(0.999999f), b(1e-7f);
  for (std::size_t it = 0; it < iterations; ++it) {
#pragma GCC unroll 12
    for (std::size_t i = 0; i < kAcc; ++i) acc[i] = xsimd::fma(acc[i], a, b);
  }
  batch s = acc[0];
  for (std::size_t i = 1; i < kAcc; ++i) s += acc[i];
  return xsimd::hadd(s);
}

}  // namespace
}  // namespace fusion

// The registry entries of an f32 path (kernel_registry.hpp), in each per-ISA file after `using
// Arch = ...`: FUSION_F32_CONV_ENTRY per conv tile (MR and NR as literals, NR a multiple of the
// batch width), then FUSION_F32_PATH_ENTRIES for the rest. SUFFIX is the name's `__<isa>` part.
#define FUSION_F32_CONV_ENTRY(PATH, ISA, SUFFIX, MR, NR) \
  FUSION_CONV_TILE_ENTRY(f32, PATH, ISA, SUFFIX, MR, NR, (&conv_tile<Arch, MR, NR / xsimd::batch<float, Arch>::size>))
#define FUSION_F32_PATH_ENTRIES(PATH, ISA, SUFFIX)                                                                   \
  KernelEntry{KernelOp::winograd_input, ElementType::f32, PATH, ISA, 0, 0, "f32_winograd_f4x4_input__" SUFFIX,         \
              KernelFn{&winograd_input<Arch>}},                                                                      \
      KernelEntry{KernelOp::winograd_output, ElementType::f32, PATH, ISA, 0, 0,                                      \
                  "f32_winograd_f4x4_output_bias_act__" SUFFIX, KernelFn{&winograd_output<Arch>}},                   \
      KernelEntry{KernelOp::linear_rows, ElementType::f32, PATH, ISA, 0, 0, "f32_linear_bias_act_4rows__" SUFFIX,     \
                  KernelFn{&linear_rows<Arch>}},                                                                     \
      KernelEntry{KernelOp::avg_pool, ElementType::f32, PATH, ISA, 0, 0, "f32_avg_pool__" SUFFIX, KernelFn{&avg_pool<Arch>}}, \
      KernelEntry{KernelOp::sigmoid, ElementType::f32, PATH, ISA, 0, 0, "f32_sigmoid__" SUFFIX, KernelFn{&sigmoid<Arch>}},    \
      KernelEntry {                                                                                                  \
    KernelOp::fma_peak, ElementType::f32, PATH, ISA, 0, 0, "f32_fma_peak__" SUFFIX, KernelFn{&fma_peak<Arch>},         \
        12 * 2 * xsimd::batch<float, Arch>::size                                                                     \
  }
