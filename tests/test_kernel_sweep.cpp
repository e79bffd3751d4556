// One sweep for every registered micro-kernel (kernel_registry.hpp), whatever its element type or
// instruction set: a kernel added to the registry is covered here without a test of its own.
//   conv_tile    f32, bf16 and int8: every m in 1..MR, every n in 1..NR, kernel rows 1 and 3, K
//                tails around the vector widths, each activation, fp32 and (bf16, int8) narrow
//                stores, against the naive double reference on the kernel's own operands; nothing
//                written outside the m_valid x n_valid block (sentinels past NR and in the rows
//                m >= m_valid)
//   linear_rows  f32 and bf16: every row-group remainder, K tails, relu and none, against the naive
//                reference; rows outside [row_begin, row_end) untouched
//   amx_conv     bf16 and int8 (where the CPU and Linux grant AMX): one and two runs, 1..16 pixels,
//                first_store, 1..32 channels, fp32 and narrow stores, against a scalar form of the
//                block; two wrong forms of it show that the sweep catches a kernel that stores too
//                much or sums too little on every CPU
// The registry's own consistency (every entry listed once, each path's selection taken from its
// runnable entries) is checked at the end. The registry's Winograd transforms (test_winograd_conv: f32,
// test_conv2d_bf16: bf16) and sigmoids (test_linear_pool_sigmoid) are swept from it in their own
// files; pooling is held to its reference through its operator on every path
// (test_linear_pool_sigmoid), and the AMX blocks through theirs too (test_conv2d_bf16, test_conv2d_int8).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/cpu_features.hpp"
#include "kernels/kernel_registry.hpp"
#include "kernels/kernel_table.hpp"
#include "support/test_support.hpp"

using namespace fusion;
using namespace fusion::test;

namespace {

constexpr float kSlope = 0.1f;
constexpr float kSentinelF32 = -777.0f;
constexpr unsigned kSentinelNarrow = 0xa5;  // a bf16 or u8 store's sentinel (bf16 0x00a5: a denormal)

double activate(double x, Activation a) {
  if (a == Activation::relu) return std::max(x, 0.0);
  if (a == Activation::leaky_relu) return x < 0 ? kSlope * x : x;
  return x;
}

// The operands of one tile in element-neutral form: A as doubles [MR][kernel_rows][row_run] (rows
// past m_valid repeat the last valid one, as the callers alias them), B as doubles [K][NR], bias or
// offset [NR]. Each element type stores them in its own layout and checks its own rounding.
struct TileCase {
  std::size_t mr, nr, kernel_rows, row_run, stride;  // stride: elements between kernel rows of A
  Activation act;
};

// Panel value (k, j) of group G: ((k / G) * NR + j) * G + k % G after the NR f32 bias row.
template <class Elem>
AlignedFloats make_panel(const std::vector<Elem>& b, const std::vector<float>& bias, std::size_t nr, std::size_t k_total) {
  constexpr std::size_t group = sizeof(float) / sizeof(Elem);
  const std::size_t bytes = nr * sizeof(float) + k_total * nr * sizeof(Elem);
  AlignedFloats panel((bytes + 3) / 4);
  std::memcpy(panel.data(), bias.data(), nr * sizeof(float));
  auto* values = reinterpret_cast<Elem*>(panel.data() + nr);
  for (std::size_t k = 0; k < k_total; ++k)
    for (std::size_t j = 0; j < nr; ++j) values[((k / group) * nr + j) * group + k % group] = b[k * nr + j];
  return panel;
}

// One element type's side of the tile sweep: its operands (A and the panel's B, as stored, and as
// the doubles the reference multiplies), its call, its epilogue and the tolerance of each store.
//   f32   fp32 products in some order: within fp32 rounding of the double sum
//   bf16  exact products of bf16 operands summed in fp32: the same, or one bf16 rounding when stored
//         as bf16
//   int8  exact integer sums, then y = multiplier * acc + offset in fp32 and the activation: within
//         fp32 rounding as fp32, within one step of clamp(round(y / scale) + zero point) as u8
struct F32Tile {
  using A = float;
  using B = float;
  using Narrow = float;  // no narrow store
  std::vector<std::size_t> row_runs{1, 2, 7, 15, 16, 17, 33};
  std::vector<bool> narrow_stores{false};
  std::vector<Activation> activations{Activation::none, Activation::relu, Activation::leaky_relu};
  static A a_of(float v) { return v; }
  static B b_of(float v) { return v; }
  static double value(float v) { return v; }
  double pre_activation(double sum, std::size_t, double bias) const { return sum + bias; }
  bool close(double got, double want, double mag, bool) const { return std::fabs(got - want) <= 2e-6 * mag + 1e-7; }
  static double narrow_value(Narrow v) { return v; }
  void call(ConvTileFn tile, const void* const* a, std::size_t kernel_rows, std::size_t row_run, std::size_t stride,
            const AlignedFloats& panel, void* const* c, bool, std::size_t m, std::size_t n, Activation act) const {
    tile({a, kernel_rows, row_run, stride, panel.data(), nullptr, c, ElementType::f32, 1.0f, 0.0f, m, n, act, kSlope});
  }
};

struct Bf16Tile {
  using A = std::uint16_t;
  using B = std::uint16_t;
  using Narrow = std::uint16_t;
  std::vector<std::size_t> row_runs{2, 14, 30, 32, 34, 66};  // K in pairs
  std::vector<bool> narrow_stores{false, true};
  std::vector<Activation> activations{Activation::none, Activation::leaky_relu};
  static A a_of(float v) { return float_to_bf16(v); }
  static B b_of(float v) { return float_to_bf16(v); }
  static double value(std::uint16_t v) { return bf16_to_float(v); }
  double pre_activation(double sum, std::size_t, double bias) const { return sum + bias; }
  bool close(double got, double want, double mag, bool narrow) const {
    return std::fabs(got - want) <= (narrow ? std::fabs(want) / 128.0 : 0.0) + 2e-6 * mag + 1e-7;
  }
  static double narrow_value(Narrow v) { return bf16_to_float(v); }
  void call(ConvTileFn tile, const void* const* a, std::size_t kernel_rows, std::size_t row_run, std::size_t stride,
            const AlignedFloats& panel, void* const* c, bool narrow, std::size_t m, std::size_t n, Activation act) const {
    tile({a, kernel_rows, row_run, stride, panel.data(), nullptr, c, narrow ? ElementType::bf16 : ElementType::f32, 1.0f,
          0.0f, m, n, act, kSlope});
  }
};

struct Int8Tile {
  using A = std::uint8_t;
  using B = std::int8_t;
  using Narrow = std::uint8_t;
  std::vector<std::size_t> row_runs{4, 28, 32, 36, 64, 68};  // K in quads
  std::vector<bool> narrow_stores{false, true};
  std::vector<Activation> activations{Activation::none, Activation::leaky_relu};
  std::vector<float> multiplier = random_floats(64, 31, 1e-4f, 2e-3f);  // [NR <= 64]
  float inv_scale = 0.5f, zero_point = 128.0f;  // most u8 stores inside 0..255, a few clamped
  static A a_of(float v) { return static_cast<std::uint8_t>(128.0f * (v + 1.0f) - 0.01f); }  // 0..255
  static B b_of(float v) { return static_cast<std::int8_t>(127.0f * v); }                     // -127..127
  static double value(double v) { return v; }
  double pre_activation(double acc, std::size_t j, double offset) const { return multiplier[j] * acc + offset; }
  bool close(double got, double want, double, bool narrow) const {
    if (narrow) return std::fabs(got - std::clamp(std::nearbyint(want * inv_scale) + zero_point, 0.0, 255.0)) <= 1.0;
    return std::fabs(got - want) <= 1e-5 * std::fabs(want) + 1e-4;
  }
  static double narrow_value(Narrow v) { return v; }
  void call(ConvTileFn tile, const void* const* a, std::size_t kernel_rows, std::size_t row_run, std::size_t stride,
            const AlignedFloats& panel, void* const* c, bool narrow, std::size_t m, std::size_t n, Activation act) const {
    tile({a, kernel_rows, row_run, stride, panel.data(), multiplier.data(), c, narrow ? ElementType::int8 : ElementType::f32,
          inv_scale, zero_point, m, n, act, kSlope});
  }
};

// The sweep, once for every element type: every m in 1..MR and n in 1..NR, kernel rows 1 and 3
// (kernel rows not contiguous with each other), each K, store and activation; the panel's f32 row is
// the bias (the offset in int8, added after the multiplier: y = multiplier * acc + offset).
template <class Traits>
void sweep_tile(const KernelEntry& e, ConvTileFn tile, const Traits& t, std::uint32_t seed) {
  using A = typename Traits::A;
  using B = typename Traits::B;
  using Narrow = typename Traits::Narrow;
  const std::size_t mr = e.mr, nr = e.nr;
  REQUIRE(nr <= 64);
  for (std::size_t kernel_rows : {1, 3})
    for (std::size_t row_run : t.row_runs) {
      const std::size_t k_total = kernel_rows * row_run, stride = row_run + 8;
      const std::size_t a_elems = (kernel_rows - 1) * stride + row_run;
      const auto af = random_floats(mr * a_elems, seed++), bf = random_floats(k_total * nr, seed++);
      const auto bias = random_floats(nr, seed++);
      std::vector<A> a(af.size());
      std::vector<B> b(bf.size());
      std::transform(af.begin(), af.end(), a.begin(), Traits::a_of);
      std::transform(bf.begin(), bf.end(), b.begin(), Traits::b_of);
      const AlignedFloats panel = make_panel<B>(b, bias, nr, k_total);
      for (bool narrow : t.narrow_stores)
        for (Activation act : t.activations)
          for (std::size_t m_valid = 1; m_valid <= mr; ++m_valid)
            for (std::size_t n_valid = 1; n_valid <= nr; ++n_valid) {
              const std::size_t row = nr + 2;  // two sentinel columns past NR
              std::vector<float> c32(mr * row, kSentinelF32);
              std::vector<Narrow> cn(mr * row, Narrow(kSentinelNarrow));
              const void* a_rows[kMaxMr];
              void* c_rows[kMaxMr];
              for (std::size_t i = 0; i < mr; ++i) {
                a_rows[i] = a.data() + std::min(i, m_valid - 1) * a_elems;  // rows past m alias the last
                c_rows[i] = narrow ? static_cast<void*>(cn.data() + i * row) : c32.data() + i * row;
              }
              t.call(tile, a_rows, kernel_rows, row_run, stride, panel, c_rows, narrow, m_valid, n_valid, act);
              std::size_t bad = 0;
              for (std::size_t i = 0; i < mr; ++i)
                for (std::size_t j = 0; j < row; ++j) {
                  const std::size_t o = i * row + j;
                  if (i >= m_valid || j >= n_valid) {
                    bad += narrow ? cn[o] != Narrow(kSentinelNarrow) : c32[o] != kSentinelF32;
                    continue;
                  }
                  double sum = 0.0, mag = std::fabs(bias[j]);
                  for (std::size_t r = 0; r < kernel_rows; ++r)
                    for (std::size_t q = 0; q < row_run; ++q) {
                      const double p = Traits::value(a[i * a_elems + r * stride + q]) *
                                       Traits::value(b[(r * row_run + q) * nr + j]);
                      sum += p;
                      mag += std::fabs(p);
                    }
                  const double want = activate(t.pre_activation(sum, j, bias[j]), act);
                  const double got = narrow ? Traits::narrow_value(cn[o]) : c32[o];
                  bad += !t.close(got, want, mag, narrow);
                }
              INFO(std::string(e.name), " m=", m_valid, " n=", n_valid, " kernel_rows=", kernel_rows, " row_run=", row_run,
                   " narrow store=", narrow, " act=", int(act));
              REQUIRE(bad == 0);
            }
    }
}

// Linear rows [row_begin, row_end) of an [out][row_stride] weight: every row-group remainder and K tail.
template <class Fn>
void sweep_linear(const KernelEntry& e, Fn&& call_rows) {
  std::uint32_t seed = 40;
  for (std::size_t out : {1, 3, 4, 5, 9})
    for (std::size_t in : {1, 2, 15, 16, 17, 31, 32, 33, 100}) {
      const auto w = random_floats(out * in, seed++);
      const auto x = random_floats(in, seed++);
      const auto bias = random_floats(out, seed++);
      for (Activation act : {Activation::none, Activation::relu})
        for (std::size_t begin = 0; begin < out; begin += 4) {
          const std::size_t end = std::min(out, begin + 4);
          std::vector<float> y(out + 1, kSentinelF32);
          std::vector<double> want(out), mag(out);
          const bool bf16 = call_rows(w, x, bias, out, in, begin, end, act, y, want, mag);
          std::size_t bad = 0;
          for (std::size_t r = 0; r <= out; ++r) {
            if (r < begin || r >= end) {
              bad += y[r] != kSentinelF32;
              continue;
            }
            bad += std::fabs(y[r] - activate(want[r], act)) > (bf16 ? 1e-6 : 2e-6) * mag[r] + 1e-7;
          }
          INFO(std::string(e.name), " out=", out, " in=", in, " rows ", begin, "..", end, " act=", int(act));
          REQUIRE(bad == 0);
        }
    }
}

void sweep_f32_linear(const KernelEntry& e, LinearFn fn) {
  sweep_linear(e, [&](const std::vector<float>& w, const std::vector<float>& x, const std::vector<float>& bias,
                      std::size_t out, std::size_t in, std::size_t begin, std::size_t end, Activation act,
                      std::vector<float>& y, std::vector<double>& want, std::vector<double>& mag) {
    AlignedFloats wa(out * in), xa(in), ba(out);
    std::copy(w.begin(), w.end(), wa.data());
    std::copy(x.begin(), x.end(), xa.data());
    std::copy(bias.begin(), bias.end(), ba.data());
    fn({wa.data(), in, xa.data(), in, ba.data(), y.data(), begin, end, act, 0.0f});
    for (std::size_t r = 0; r < out; ++r) {
      want[r] = bias[r];
      mag[r] = std::fabs(bias[r]);
      for (std::size_t k = 0; k < in; ++k) {
        want[r] += double(w[r * in + k]) * x[k];
        mag[r] += std::fabs(double(w[r * in + k]) * x[k]);
      }
    }
    return false;
  });
}

void sweep_bf16_linear(const KernelEntry& e, LinearFn fn) {
  sweep_linear(e, [&](const std::vector<float>& w, const std::vector<float>& x, const std::vector<float>& bias,
                      std::size_t out, std::size_t in, std::size_t begin, std::size_t end, Activation act,
                      std::vector<float>& y, std::vector<double>& want, std::vector<double>& mag) {
    const std::size_t stride = (in + 31) / 32 * 32;  // the layout Linear keeps: rows of whole vectors, zero past in
    AlignedFloats wa((out * stride + 1) / 2), xa((stride + 1) / 2), ba(out);
    auto* wb = reinterpret_cast<std::uint16_t*>(wa.data());
    auto* xb = reinterpret_cast<std::uint16_t*>(xa.data());
    std::fill(wb, wb + out * stride, std::uint16_t(0));
    std::fill(xb, xb + stride, std::uint16_t(0));
    for (std::size_t r = 0; r < out; ++r)
      for (std::size_t k = 0; k < in; ++k) wb[r * stride + k] = float_to_bf16(w[r * in + k]);
    for (std::size_t k = 0; k < in; ++k) xb[k] = float_to_bf16(x[k]);
    std::copy(bias.begin(), bias.end(), ba.data());
    fn({wb, stride, xb, in, ba.data(), y.data(), begin, end, act, 0.0f});
    for (std::size_t r = 0; r < out; ++r) {
      want[r] = bias[r];
      mag[r] = std::fabs(bias[r]);
      for (std::size_t k = 0; k < in; ++k) {
        const double p = double(bf16_to_float(wb[r * stride + k])) * bf16_to_float(xb[k]);
        want[r] += p;
        mag[r] += std::fabs(p);
      }
    }
    return true;
  });
}


// The AMX block (AmxConvArgs, kernel_args.hpp) of element type E, written out in scalar code: what
// the sweep below holds the registered AMX kernels to, and run through the same sweep on every CPU
// so that the sweep itself is exercised where no AMX kernel runs.
template <ElementType E>
void scalar_amx_conv(const AmxConvArgs& a) {
  using Elem = std::conditional_t<E == ElementType::bf16, std::uint16_t, std::uint8_t>;
  constexpr std::size_t group = E == ElementType::bf16 ? 2 : 4;
  const float* bias = static_cast<const float*>(a.panel);
  const auto* b = reinterpret_cast<const unsigned char*>(bias + 32);
  const std::size_t k_total = a.kernel_rows * a.row_run, out_elem = element_size(a.output);
  for (std::size_t r = 0; r < 2 && a.a[r]; ++r)
    for (std::size_t i = a.first_store[r]; i < a.rows; ++i)
      for (std::size_t n = 0; n < a.n_valid; ++n) {
        double acc = 0.0;
        for (std::size_t k = 0; k < k_total; ++k) {
          const auto* px = static_cast<const unsigned char*>(a.a[r]) + i * a.a_pixel_stride +
                           ((k / a.row_run) * a.input_row_stride + k % a.row_run) * sizeof(Elem);
          const std::size_t at = ((k / group) * 32 + n) * group + k % group;
          Elem x;
          std::memcpy(&x, px, sizeof x);
          if constexpr (E == ElementType::bf16) {
            std::uint16_t w;
            std::memcpy(&w, b + at * 2, 2);
            acc += double(bf16_to_float(x)) * bf16_to_float(w);
          } else {
            acc += double(x) * double(static_cast<std::int8_t>(b[at]));
          }
        }
        const double y = activate(E == ElementType::bf16 ? acc + bias[n] : a.multiplier[n] * acc + bias[n], a.activation);
        void* c = static_cast<unsigned char*>(a.c[r]) + (i * a.c_pixel_stride + n) * out_elem;
        if (a.output == ElementType::f32) {
          *static_cast<float*>(c) = float(y);
        } else if (a.output == ElementType::bf16) {
          *static_cast<std::uint16_t*>(c) = float_to_bf16(float(y));
        } else {
          const double q = std::nearbyint(y * a.output_inv_scale) + a.output_zero_point;
          *static_cast<std::uint8_t*>(c) = static_cast<std::uint8_t>(std::clamp(q, 0.0, 255.0));
        }
      }
}

// Two wrong forms of it, which the sweep must catch: one stores a channel past n_valid, one drops the
// last kernel row from its sums.
template <ElementType E>
void amx_storing_one_channel_more(const AmxConvArgs& a) {
  scalar_amx_conv<E>(a);
  const std::size_t out_elem = element_size(a.output);
  for (std::size_t r = 0; r < 2 && a.a[r]; ++r)  // channel n_valid of every stored pixel (32: past the panel)
    for (std::size_t i = a.first_store[r]; i < a.rows; ++i)
      std::memset(static_cast<unsigned char*>(a.c[r]) + (i * a.c_pixel_stride + a.n_valid) * out_elem, 0, out_elem);
}
template <ElementType E>
void amx_dropping_a_kernel_row(const AmxConvArgs& a) {
  AmxConvArgs shorter = a;
  shorter.kernel_rows = a.kernel_rows > 1 ? a.kernel_rows - 1 : 1;
  scalar_amx_conv<E>(shorter);
}

// One AMX block kernel: one and two runs of 1..16 pixels, the first pixels of a run left to the
// previous one (first_store), 1..32 channels stored, kernel rows 1 and 3 of one and two 64-byte K
// steps, fp32 and narrow stores, against the double reference on the kernel's own operands (bf16:
// fp32 sums in another order; int8: exact sums, the tile kernels' epilogue); nothing written
// outside the stored pixels and channels. Returns the number of cases that fail (the first one's
// parameters as a message).
template <ElementType E>
std::size_t sweep_amx(const std::string& name, AmxConvFn fn, std::uint32_t seed) {
  std::size_t failed = 0;
  using Elem = std::conditional_t<E == ElementType::bf16, std::uint16_t, std::uint8_t>;
  constexpr std::size_t group = E == ElementType::bf16 ? 2 : 4, step = 64 / sizeof(Elem);
  const float inv_scale = 0.5f, zero_point = 128.0f;
  const std::vector<float> multiplier = random_floats(32, 77, 1e-4f, 2e-3f);
  for (std::size_t kernel_rows : {1, 3})
    for (std::size_t row_run : {step, 2 * step}) {
      const std::size_t k_total = kernel_rows * row_run, row_stride = row_run + step;  // elements
      const std::size_t pixel_bytes = (kernel_rows * row_stride) * sizeof(Elem) + 64;  // runs of pixels apart
      std::vector<Elem> input(2 * 16 * pixel_bytes / sizeof(Elem));
      const auto af = random_floats(input.size(), seed++);
      for (std::size_t i = 0; i < input.size(); ++i)
        input[i] = E == ElementType::bf16 ? Elem(float_to_bf16(af[i])) : Elem(128.0f * (af[i] + 1.0f) - 0.01f);
      // Panel [32 f32 bias][K / G][32][G], 64-byte aligned.
      AlignedFloats panel(32 + (k_total * 32 * sizeof(Elem) + 3) / 4);
      const auto bias = random_floats(32, seed++), bf = random_floats(k_total * 32, seed++);
      std::copy(bias.begin(), bias.end(), panel.data());
      auto* values = reinterpret_cast<unsigned char*>(panel.data() + 32);
      for (std::size_t k = 0; k < k_total; ++k)
        for (std::size_t n = 0; n < 32; ++n) {
          const std::size_t at = ((k / group) * 32 + n) * group + k % group;
          if constexpr (E == ElementType::bf16) {
            const std::uint16_t w = float_to_bf16(bf[k * 32 + n]);
            std::memcpy(values + at * 2, &w, 2);
          } else {
            values[at] = static_cast<unsigned char>(static_cast<std::int8_t>(127.0f * bf[k * 32 + n]));
          }
        }
      for (ElementType out : {ElementType::f32, E})
        for (bool two : {false, true})
          for (std::size_t rows : {1, 5, 16})
            for (std::size_t first : {std::size_t{0}, std::size_t{3}}) {
              if (first >= rows) continue;
              for (std::size_t n_valid : {1, 16, 17, 32})
                for (Activation act : {Activation::none, Activation::leaky_relu}) {
                  const std::size_t out_elem = element_size(out), c_stride = 35;  // 3 sentinel channels a pixel
                  const std::size_t run_elems = 16 * c_stride;
                  std::vector<unsigned char> c(2 * run_elems * out_elem, 0xa5), want_c = c;
                  const std::size_t second_first = first == 0 ? std::min<std::size_t>(2, rows - 1) : 0;
                  const void* a1 = reinterpret_cast<const unsigned char*>(input.data()) + 16 * pixel_bytes;
                  AmxConvArgs args{{input.data(), two ? a1 : nullptr}, pixel_bytes, kernel_rows, row_run, row_stride,
                                   panel.data(), E == ElementType::int8 ? multiplier.data() : nullptr,
                                   {c.data(), c.data() + run_elems * out_elem}, c_stride, rows, {first, second_first},
                                   out, inv_scale, zero_point, n_valid, act, kSlope};
                  fn(args);
                  AmxConvArgs ref = args;
                  ref.c[0] = want_c.data();
                  ref.c[1] = want_c.data() + run_elems * out_elem;
                  scalar_amx_conv<E>(ref);
                  std::size_t bad = 0;
                  for (std::size_t o = 0; o < 2 * run_elems; ++o) {
                    const std::size_t run = o / run_elems, pixel = (o % run_elems) / c_stride, ch = o % c_stride;
                    const bool stored = (run == 0 || two) && pixel < rows && pixel >= args.first_store[run] && ch < n_valid;
                    const unsigned char* g = c.data() + o * out_elem;
                    const unsigned char* w = want_c.data() + o * out_elem;
                    if (!stored) {
                      bad += std::any_of(g, g + out_elem, [](unsigned char v) { return v != 0xa5; });
                    } else if (out == ElementType::f32) {
                      float gf, wf;
                      std::memcpy(&gf, g, 4);
                      std::memcpy(&wf, w, 4);
                      bad += !(std::fabs(double(gf) - wf) <= 1e-5 * std::fabs(wf) + 1e-4);
                    } else if (out == ElementType::bf16) {
                      std::uint16_t gb, wb;
                      std::memcpy(&gb, g, 2);
                      std::memcpy(&wb, w, 2);
                      const double wv = bf16_to_float(wb);
                      bad += !(std::fabs(bf16_to_float(gb) - wv) <= std::fabs(wv) / 64.0 + 1e-4);
                    } else {
                      bad += std::abs(int(*g) - int(*w)) > 1;
                    }
                  }
                  if (bad != 0 && failed++ == 0)
                    MESSAGE(name, " fails: kernel_rows=", kernel_rows, " row_run=", row_run,
                            " out=", std::string(element_type_name(out)), " two=", two, " rows=", rows, " first=", first,
                            " n_valid=", n_valid, " act=", int(act), ": ", bad, " values");
                }
            }
    }
  return failed;
}

}  // namespace

TEST_CASE("kernel registry sweep: every conv micro-kernel and Linear kernel against the naive reference") {
  std::size_t conv = 0, linear = 0, skipped = 0;
  for (const KernelEntry& e : kernel_registry()) {
    if (!e.runnable) {
      ++skipped;
      continue;
    }
    const std::size_t before = conv + linear;
    if (e.op == KernelOp::conv_tile) {
      const ConvTileFn f = std::get<ConvTileFn>(e.fn);
      switch (e.element) {
        case ElementType::f32: sweep_tile(e, f, F32Tile{}, 10); break;
        case ElementType::bf16: sweep_tile(e, f, Bf16Tile{}, 20); break;
        case ElementType::int8: sweep_tile(e, f, Int8Tile{}, 30); break;
      }
      ++conv;
    }
    if (e.op == KernelOp::linear_rows) {
      const LinearFn f = std::get<LinearFn>(e.fn);
      if (e.element == ElementType::bf16) sweep_bf16_linear(e, f);
      else sweep_f32_linear(e, f);
      ++linear;
    }
    if (conv + linear != before) MESSAGE("swept ", std::string(e.name));
  }
  MESSAGE(conv, " conv tiles and ", linear, " Linear kernels swept, ", skipped, " kernels not runnable on this CPU");
  CHECK(conv >= 1);  // at least the selected path's conv variants and its Linear
  CHECK(linear >= 1);
}

TEST_CASE("kernel registry sweep: every AMX block kernel against the naive reference; the sweep catches wrong ones") {
  // The sweep catches a kernel that stores too much or sums too little, in both element types.
  CHECK(sweep_amx<ElementType::bf16>("(wrong on purpose) one channel more", &amx_storing_one_channel_more<ElementType::bf16>, 50) > 0);
  CHECK(sweep_amx<ElementType::bf16>("(wrong on purpose) a kernel row less", &amx_dropping_a_kernel_row<ElementType::bf16>, 50) > 0);
  CHECK(sweep_amx<ElementType::int8>("(wrong on purpose) one channel more", &amx_storing_one_channel_more<ElementType::int8>, 60) > 0);
  CHECK(sweep_amx<ElementType::int8>("(wrong on purpose) a kernel row less", &amx_dropping_a_kernel_row<ElementType::int8>, 60) > 0);
  std::size_t swept = 0;
  for (const KernelEntry& e : kernel_registry()) {
    if (e.op != KernelOp::amx_conv || !e.runnable) continue;
    const AmxConvFn fn = std::get<AmxConvFn>(e.fn);
    const std::size_t failed = e.element == ElementType::bf16 ? sweep_amx<ElementType::bf16>(e.name, fn, 50)
                                                               : sweep_amx<ElementType::int8>(e.name, fn, 60);
    CHECK(failed == 0);
    ++swept;
  }
  if (swept == 0) MESSAGE("this CPU (or OS) has no AMX: only the wrong forms of the AMX block were swept");
}

TEST_CASE("kernel registry: every entry listed once, of its operation's type, and each path's selection taken from it") {
  const std::vector<KernelEntry>& reg = kernel_registry();
  std::set<std::string> names;
  for (const KernelEntry& e : reg) {
    INFO(std::string(e.name));
    CHECK(names.insert(e.name).second);
    CHECK(!std::string(e.name).empty());
    CHECK(e.fn.index() != std::variant_npos);
    if (e.op == KernelOp::conv_tile) {
      CHECK(e.mr >= 1);
      CHECK(e.mr <= kMaxMr);
      CHECK(e.nr >= 1);
    }
  }
  auto listed_runnable = [&](const char* name) {
    for (const KernelEntry& e : reg)
      if (std::string(e.name) == name) return e.runnable ? 1 : 0;
    return -1;  // not listed
  };
  // Each entry's function is of its operation's type, and its element type is one the operation has.
  for (const KernelEntry& e : reg) {
    INFO(std::string(e.name));
    CHECK(e.fn.index() == static_cast<std::size_t>(e.op));
    if (e.op == KernelOp::amx_conv) CHECK(e.element != ElementType::f32);
    if (e.op == KernelOp::avg_pool || e.op == KernelOp::sigmoid || e.op == KernelOp::fma_peak)
      CHECK(e.element == ElementType::f32);
  }
  // What the operators of each path select comes from the registry, runnable, of the path's
  // element type; f32 always runs, and an element type runs where the registry has runnable tiles.
  for (Isa isa : runnable_isas()) {
    const KernelTable& t = kernel_table(isa);
    INFO(isa_name(isa));
    for (ElementType el : {ElementType::f32, ElementType::bf16, ElementType::int8}) {
      const ElementKernels& k = t.of(el);
      INFO(std::string(element_type_name(el)));
      CHECK(k.element == el);
      bool registry_has = false;
      for (const KernelEntry& e : reg)
        registry_has |= e.op == KernelOp::conv_tile && e.element == el && e.runnable &&
                        (e.path == isa || (isa == Isa::avx512 && el == ElementType::int8 && e.path == Isa::avx2));
      CHECK(k.runs == registry_has);
      if (el == ElementType::f32) CHECK(k.runs);
      for (std::size_t i = 0; i < k.conv_count; ++i) {
        CHECK(listed_runnable(k.conv[i].name) == 1);
        CHECK(k.conv[i].mr <= kMaxMr);
        if (i > 0) CHECK(k.conv[i].mr < k.conv[i - 1].mr);
      }
      for (const char* name : {k.amx.name, k.winograd_input.name, k.winograd_output.name, k.linear.name})
        if (name) CHECK(listed_runnable(name) == 1);
      const KernelEntry* first = registry_kernel(isa, KernelOp::conv_tile, el);
      CHECK((first != nullptr) == k.runs);
      if (first) CHECK(std::string(first->name) == k.conv[0].name);
    }
    CHECK(listed_runnable(t.avg_pool.name) == 1);
    CHECK(listed_runnable(t.sigmoid.name) == 1);
    CHECK(listed_runnable(t.fma_peak.name) == 1);
    CHECK(t.of(ElementType::f32).linear);
    CHECK(t.of(ElementType::f32).winograd_input);
  }
  // The preferred instruction set first: on the avx512 path int8 takes AVX512-VNNI where it runs.
  if (cpu_has_avx512_vnni())
    CHECK(std::string(kernel_table(Isa::avx512).of(ElementType::int8).isa) == "avx512vnni");
  for (const KernelEntry& e : reg)
    if (e.element == ElementType::bf16 && e.runnable) CHECK(cpu_has_avx512_bf16());
}
