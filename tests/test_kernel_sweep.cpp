// One sweep for every registered micro-kernel (kernel_registry.hpp), whatever its element type or
// instruction set: a kernel added to a table is covered here without a test of its own.
//   conv_tile    f32, bf16 and int8: every m in 1..MR, every n in 1..NR, kernel rows 1 and 3, K
//                tails around the vector widths, each activation, fp32 and (bf16, int8) narrow
//                stores, against the naive double reference on the kernel's own operands; nothing
//                written outside the m_valid x n_valid block (sentinels past NR and in the rows
//                m >= m_valid)
//   linear_rows  f32 and bf16: every row-group remainder, K tails, relu and none, against the naive
//                reference; rows outside [row_begin, row_end) untouched
// The registry's own consistency (every table entry listed once, `runnable` as the operators
// select) is checked at the end. Winograd transforms, AMX blocks, pooling and the sigmoid are held
// to their references by the operator tests (test_winograd_conv, test_conv2d_bf16,
// test_conv2d_int8, test_linear_pool_sigmoid).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "fusion/kernels/aligned_buffer.hpp"
#include "kernels/conv2d_bf16.hpp"  // float_to_bf16, bf16_to_float
#include "fusion/kernels/cpu_features.hpp"
#include "kernels/kernel_registry.hpp"
#include "support/test_support.hpp"

using namespace fusion;
using namespace fusion::test;

namespace {

constexpr float kSlope = 0.1f;
constexpr float kSentinelF32 = -777.0f;
constexpr std::uint16_t kSentinelBf16 = 0x7f7f;
constexpr std::uint8_t kSentinelU8 = 0xa5;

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

// The f32 tile: fp32 products in some order, so within fp32 rounding of the double sum.
void sweep_f32_tile(const KernelEntry& e, ConvTileFn tile) {
  std::uint32_t seed = 10;
  for (std::size_t kernel_rows : {1, 3})
    for (std::size_t row_run : {1, 2, 7, 15, 16, 17, 33}) {
      const std::size_t mr = e.mr, nr = e.nr, k_total = kernel_rows * row_run, stride = row_run + 3;
      const std::size_t a_floats = (kernel_rows - 1) * stride + row_run;
      const auto a = random_floats(mr * a_floats, seed++);
      const auto b = random_floats(k_total * nr, seed++);
      const auto bias = random_floats(nr, seed++);
      const AlignedFloats panel = make_panel<float>(b, bias, nr, k_total);
      for (Activation act : {Activation::none, Activation::relu, Activation::leaky_relu})
        for (std::size_t m_valid = 1; m_valid <= mr; ++m_valid)
          for (std::size_t n_valid = 1; n_valid <= nr; ++n_valid) {
            std::vector<float> c(mr * (nr + 2), kSentinelF32);
            const float* a_rows[kMaxMr];
            float* c_rows[kMaxMr];
            for (std::size_t i = 0; i < mr; ++i) {
              a_rows[i] = a.data() + std::min(i, m_valid - 1) * a_floats;
              c_rows[i] = c.data() + i * (nr + 2);
            }
            tile({a_rows, kernel_rows, row_run, stride, panel.data(), c_rows, m_valid, n_valid, act, kSlope});
            std::size_t bad = 0;
            for (std::size_t i = 0; i < mr; ++i)
              for (std::size_t j = 0; j < nr + 2; ++j) {
                const float got = c[i * (nr + 2) + j];
                if (i >= m_valid || j >= n_valid) {
                  bad += got != kSentinelF32;
                  continue;
                }
                double sum = bias[j], mag = std::fabs(bias[j]);
                for (std::size_t r = 0; r < kernel_rows; ++r)
                  for (std::size_t q = 0; q < row_run; ++q) {
                    const double p = double(a[i * a_floats + r * stride + q]) * b[(r * row_run + q) * nr + j];
                    sum += p;
                    mag += std::fabs(p);
                  }
                bad += std::fabs(got - activate(sum, act)) > 2e-6 * mag + 1e-7;
              }
            INFO(std::string(e.name), " m=", m_valid, " n=", n_valid, " kernel_rows=", kernel_rows, " row_run=", row_run,
                 " act=", int(act));
            REQUIRE(bad == 0);
          }
    }
}

// The bf16 tile: exact products of bf16 operands summed in fp32; an fp32 store within fp32 rounding
// of the double sum, a bf16 store within one bf16 rounding of it.
void sweep_bf16_tile(const KernelEntry& e, Bf16ConvTileFn tile) {
  std::uint32_t seed = 20;
  for (std::size_t kernel_rows : {1, 3})
    for (std::size_t row_run : {2, 14, 30, 32, 34, 66}) {
      const std::size_t mr = e.mr, nr = e.nr, k_total = kernel_rows * row_run, stride = row_run + 4;
      const std::size_t a_elems = (kernel_rows - 1) * stride + row_run;
      const auto af = random_floats(mr * a_elems, seed++);
      const auto bf = random_floats(k_total * nr, seed++);
      const auto bias = random_floats(nr, seed++);
      std::vector<std::uint16_t> a(af.size()), b(bf.size());
      std::transform(af.begin(), af.end(), a.begin(), float_to_bf16);
      std::transform(bf.begin(), bf.end(), b.begin(), float_to_bf16);
      const AlignedFloats panel = make_panel<std::uint16_t>(b, bias, nr, k_total);
      for (bool narrow : {false, true})
        for (Activation act : {Activation::none, Activation::leaky_relu})
          for (std::size_t m_valid = 1; m_valid <= mr; ++m_valid)
            for (std::size_t n_valid = 1; n_valid <= nr; ++n_valid) {
              std::vector<float> c32(mr * (nr + 2), kSentinelF32);
              std::vector<std::uint16_t> c16(mr * (nr + 2), kSentinelBf16);
              const std::uint16_t* a_rows[kMaxMr];
              void* c_rows[kMaxMr];
              for (std::size_t i = 0; i < mr; ++i) {
                a_rows[i] = a.data() + std::min(i, m_valid - 1) * a_elems;
                c_rows[i] = narrow ? static_cast<void*>(c16.data() + i * (nr + 2)) : c32.data() + i * (nr + 2);
              }
              tile({a_rows, kernel_rows, row_run, stride, panel.data(), c_rows, narrow, m_valid, n_valid, act, kSlope});
              std::size_t bad = 0;
              for (std::size_t i = 0; i < mr; ++i)
                for (std::size_t j = 0; j < nr + 2; ++j) {
                  const std::size_t o = i * (nr + 2) + j;
                  if (i >= m_valid || j >= n_valid) {
                    bad += narrow ? c16[o] != kSentinelBf16 : c32[o] != kSentinelF32;
                    continue;
                  }
                  double sum = bias[j], mag = std::fabs(bias[j]);
                  for (std::size_t r = 0; r < kernel_rows; ++r)
                    for (std::size_t q = 0; q < row_run; ++q) {
                      const double p = double(bf16_to_float(a[i * a_elems + r * stride + q])) *
                                       bf16_to_float(b[(r * row_run + q) * nr + j]);
                      sum += p;
                      mag += std::fabs(p);
                    }
                  const double want = activate(sum, act);
                  const double got = narrow ? bf16_to_float(c16[o]) : c32[o];
                  const double tol = narrow ? std::fabs(want) / 128.0 + 2e-6 * mag + 1e-7 : 2e-6 * mag + 1e-7;
                  bad += std::fabs(got - want) > tol;
                }
              INFO(std::string(e.name), " m=", m_valid, " n=", n_valid, " kernel_rows=", kernel_rows, " row_run=", row_run,
                   " bf16 store=", narrow, " act=", int(act));
              REQUIRE(bad == 0);
            }
    }
}

// The int8 tile: exact integer sums, then y = multiplier * acc + offset in fp32 and the activation;
// an fp32 store within fp32 rounding of the double y, a u8 store within one step of
// clamp(round(y / scale) + zero point).
void sweep_int8_tile(const KernelEntry& e, Int8ConvTileFn tile) {
  std::uint32_t seed = 30;
  for (std::size_t kernel_rows : {1, 3})
    for (std::size_t row_run : {4, 28, 32, 36, 64, 68}) {
      const std::size_t mr = e.mr, nr = e.nr, k_total = kernel_rows * row_run, stride = row_run + 8;
      const std::size_t a_bytes = (kernel_rows - 1) * stride + row_run;
      const auto ar = random_floats(mr * a_bytes, seed++, 0.0f, 255.99f);
      const auto br = random_floats(k_total * nr, seed++, -127.99f, 127.99f);
      const auto offset = random_floats(nr, seed++, -50.0f, 50.0f);
      const auto multiplier = random_floats(nr, seed++, 1e-4f, 2e-3f);
      std::vector<std::uint8_t> a(ar.size());
      std::vector<std::int8_t> b(br.size());
      std::transform(ar.begin(), ar.end(), a.begin(), [](float v) { return static_cast<std::uint8_t>(v); });
      std::transform(br.begin(), br.end(), b.begin(), [](float v) { return static_cast<std::int8_t>(v); });
      const AlignedFloats panel = make_panel<std::int8_t>(b, offset, nr, k_total);
      const float inv_scale = 0.5f, zero_point = 128.0f;  // most stores inside 0..255, a few clamped
      for (bool narrow : {false, true})
        for (Activation act : {Activation::none, Activation::leaky_relu})
          for (std::size_t m_valid = 1; m_valid <= mr; ++m_valid)
            for (std::size_t n_valid = 1; n_valid <= nr; ++n_valid) {
              std::vector<float> c32(mr * (nr + 2), kSentinelF32);
              std::vector<std::uint8_t> c8(mr * (nr + 2), kSentinelU8);
              const std::uint8_t* a_rows[kMaxMr];
              void* c_rows[kMaxMr];
              for (std::size_t i = 0; i < mr; ++i) {
                a_rows[i] = a.data() + std::min(i, m_valid - 1) * a_bytes;
                c_rows[i] = narrow ? static_cast<void*>(c8.data() + i * (nr + 2)) : c32.data() + i * (nr + 2);
              }
              tile({a_rows, kernel_rows, row_run, stride, panel.data(), multiplier.data(), c_rows, narrow, inv_scale,
                    zero_point, m_valid, n_valid, act, kSlope});
              std::size_t bad = 0;
              for (std::size_t i = 0; i < mr; ++i)
                for (std::size_t j = 0; j < nr + 2; ++j) {
                  const std::size_t o = i * (nr + 2) + j;
                  if (i >= m_valid || j >= n_valid) {
                    bad += narrow ? c8[o] != kSentinelU8 : c32[o] != kSentinelF32;
                    continue;
                  }
                  std::int64_t acc = 0;
                  for (std::size_t r = 0; r < kernel_rows; ++r)
                    for (std::size_t q = 0; q < row_run; ++q)
                      acc += std::int64_t(a[i * a_bytes + r * stride + q]) * b[(r * row_run + q) * nr + j];
                  const double y = activate(double(multiplier[j]) * double(acc) + offset[j], act);
                  if (narrow) {
                    const double q = std::clamp(std::nearbyint(y * inv_scale) + zero_point, 0.0, 255.0);
                    bad += std::fabs(double(c8[o]) - q) > 1.0;
                  } else {
                    bad += std::fabs(c32[o] - y) > 1e-5 * (std::fabs(y) + std::fabs(offset[j])) + 1e-5;
                  }
                }
              INFO(std::string(e.name), " m=", m_valid, " n=", n_valid, " kernel_rows=", kernel_rows, " row_run=", row_run,
                   " u8 store=", narrow, " act=", int(act));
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

void sweep_bf16_linear(const KernelEntry& e, Bf16LinearFn fn) {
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

}  // namespace

TEST_CASE("kernel registry sweep: every conv micro-kernel and Linear kernel against the naive reference") {
  std::size_t conv = 0, linear = 0, skipped = 0;
  for (const KernelEntry& e : kernel_registry()) {
    if (!e.runnable) {
      ++skipped;
      continue;
    }
    const std::size_t before = conv + linear;
    if (const auto* f = std::get_if<ConvTileFn>(&e.fn)) sweep_f32_tile(e, *f), ++conv;
    if (const auto* f = std::get_if<Bf16ConvTileFn>(&e.fn)) sweep_bf16_tile(e, *f), ++conv;
    if (const auto* f = std::get_if<Int8ConvTileFn>(&e.fn)) sweep_int8_tile(e, *f), ++conv;
    if (const auto* f = std::get_if<LinearFn>(&e.fn)) sweep_f32_linear(e, *f), ++linear;
    if (const auto* f = std::get_if<Bf16LinearFn>(&e.fn)) sweep_bf16_linear(e, *f), ++linear;
    if (conv + linear != before) MESSAGE("swept ", std::string(e.name));
  }
  MESSAGE(conv, " conv tiles and ", linear, " Linear kernels swept, ", skipped, " kernels not runnable on this CPU");
  CHECK(conv >= 1);  // at least the selected path's conv variants and its Linear
  CHECK(linear >= 1);
}

TEST_CASE("kernel registry: every table entry listed once, runnable as the operators select") {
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
  for (Isa isa : runnable_isas()) {
    const KernelTable& t = kernel_table(isa);
    INFO(isa_name(isa));
    for (std::size_t i = 0; i < t.conv_count; ++i) CHECK(listed_runnable(t.conv[i].name) == 1);
    CHECK(listed_runnable(t.linear_name) == 1);
    CHECK(listed_runnable(t.avg_pool_name) == 1);
    CHECK(listed_runnable(t.sigmoid_name) == 1);
    if (t.winograd.input) CHECK(listed_runnable(t.winograd.input_name) == 1);
    if (const Int8KernelTable* q = int8_kernels(isa))
      for (std::size_t i = 0; i < q->conv_count; ++i) CHECK(listed_runnable(q->conv[i].name) == 1);
  }
  if (const Bf16KernelTable* b = bf16_kernels()) {
    for (std::size_t i = 0; i < b->conv_count; ++i) CHECK(listed_runnable(b->conv[i].name) == 1);
    CHECK(listed_runnable(b->linear_name) == 1);
  } else {
    for (const KernelEntry& e : reg) CHECK_FALSE((e.element == ElementType::bf16 && e.runnable));
  }
  if (const Bf16AmxKernels* amx = bf16_amx_kernels()) CHECK(listed_runnable(amx->conv_name) == 1);
  if (const Int8AmxKernels* amx = int8_amx_kernels()) CHECK(listed_runnable(amx->conv_name) == 1);
}
