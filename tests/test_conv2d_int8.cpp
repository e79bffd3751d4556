// The int8 direct convolution (direct_conv.hpp) against the naive double reference run on the
// dequantised operands: the kernel's
// integer arithmetic must be exact, so its fp32 output equals the reference to rounding and its u8
// output to one step (a rounding tie). Shapes of every camera layer (kernels 3, 5, 7, strides 1
// and 2, padding), tails in M for each MR and in N past each NR panel, 1 and 2 threads, every
// activation, nothing written outside the output; then the approximation the scheme buys against
// the unquantised convolution, the quantisation helpers and the refusals. On every int8 instruction
// set this CPU can run (AVX512-VNNI, AVX-VNNI, AVX2; the qemu Haswell run has only the last), whose
// kernels must also agree with each other bit for bit.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "kernels/direct_conv.hpp"
#include "kernels/kernel_registry.hpp"
#include "kernels/kernel_table.hpp"
#include "support/naive_reference.hpp"
#include "support/test_support.hpp"

using namespace fusion;
using namespace fusion::test;

namespace {

struct Int8Case {
  std::size_t cin, cout, h, w, kh, kw, sh, sw, ph, pw;
  Activation act;
};

// A u8 image with a border of `border` holding the zero point, as the network keeps it.
struct PaddedU8 {
  std::vector<std::uint8_t> storage;
  U8ImageView view;
  PaddedU8(std::size_t h, std::size_t w, std::size_t c, std::size_t ph, std::size_t pw, std::uint8_t border)
      : storage((h + 2 * ph) * (w + 2 * pw) * c + 4, border) {  // + 4: a whole quad past the last pixel is readable
    const std::size_t stride = (w + 2 * pw) * c;
    view = U8ImageView{storage.data() + ph * stride + pw * c, h, w, c, stride};
  }
};

// The test's own quantisation, written from the definitions in direct_conv.hpp.
std::uint8_t quantize_u8(double x, double scale, int zero_point) {
  return static_cast<std::uint8_t>(std::clamp(std::nearbyint(x / scale) + zero_point, 0.0, 255.0));
}

std::vector<float> dequantized_weights(const std::vector<float>& w, std::size_t cout, std::size_t k) {
  std::vector<float> out(w.size());
  for (std::size_t n = 0; n < cout; ++n) {
    double max_abs = 0;
    for (std::size_t i = 0; i < k; ++i) max_abs = std::max(max_abs, std::fabs(double(w[n * k + i])));
    const float s = max_abs > 0 ? float(max_abs / 127.0) : 1.0f;
    for (std::size_t i = 0; i < k; ++i) out[n * k + i] = s * std::nearbyint(w[n * k + i] / s);
  }
  return out;
}

// The int8 DirectConv of one instruction set's kernels, run on the u8 views the tests hold.
struct Int8Conv {
  DirectConv conv;
  QuantParams input;
  Int8Conv(const ElementKernels& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
           Activation act, float slope, QuantParams in, bool amx = false)
      : conv(kernels, shape, weight, bias, act, slope, in, amx), input(in) {}
  void run(const U8ImageView& in, const U8ImageView& out, QuantParams out_q, int threads) const {
    conv.run(TensorView(in, input), TensorView(out, out_q), threads);
  }
  void run(const U8ImageView& in, const ImageView& out, int threads) const {
    conv.run(TensorView(in, input), TensorView(out), threads);
  }
  bool uses_amx() const { return conv.uses_amx(); }
};

// amx: run on the AMX kernel (shapes with Cin % 64 == 0); else on `kt`'s conv tiles.
void check_int8_conv(const ElementKernels& kt, const Int8Case& c, int threads, std::uint32_t seed, bool amx = false) {
  // Inputs like a LeakyReLU output: mostly positive, a tenth as far below 0.
  const auto input = random_floats(c.h * c.w * c.cin, seed, -0.12f, 1.2f);
  const auto weight = random_floats(c.cout * c.cin * c.kh * c.kw, seed + 1, -0.3f, 0.3f);
  const auto bias = random_floats(c.cout, seed + 2);
  const QuantParams in_q = QuantParams::from_range(-0.12f, 1.2f);
  PaddedU8 in(c.h, c.w, c.cin, c.ph, c.pw, static_cast<std::uint8_t>(in_q.zero_point));
  std::vector<float> input_deq(input.size());
  for (std::size_t y = 0; y < c.h; ++y)
    for (std::size_t x = 0; x < c.w; ++x)
      for (std::size_t ch = 0; ch < c.cin; ++ch) {
        const std::size_t i = (y * c.w + x) * c.cin + ch;
        const std::uint8_t q = quantize_u8(input[i], in_q.scale, in_q.zero_point);
        in.view.pixel(y, x)[ch] = q;
        input_deq[i] = in_q.scale * (float(q) - float(in_q.zero_point));
      }
  const std::size_t k = c.cin * c.kh * c.kw;
  const auto weight_deq = dequantized_weights(weight, c.cout, k);
  std::size_t ho = 0, wo = 0;
  std::vector<double> magnitude;
  const auto ref = conv2d_reference(input_deq, c.h, c.w, c.cin, weight_deq, bias, c.cout, c.kh, c.kw, c.sh, c.sw, c.ph,
                                    c.pw, c.act, 0.1, ho, wo, &magnitude);
  const auto exact = conv2d_reference(input, c.h, c.w, c.cin, weight, bias, c.cout, c.kh, c.kw, c.sh, c.sw, c.ph, c.pw,
                                      c.act, 0.1, ho, wo);
  const Int8Conv conv(kt, {c.cin, c.cout, c.kh, c.kw, c.sh, c.sw, c.ph, c.pw}, weight.data(), bias.data(), c.act, 0.1f,
                      in_q, amx);
  REQUIRE(conv.uses_amx() == amx);

  // fp32 output, with a sentinel border.
  PaddedImage out(ho, wo, c.cout, 1, 1);
  std::fill(out.storage.data(), out.storage.data() + out.storage.size(), 12345.0f);
  conv.run(in.view, out.view, threads);
  // The epilogue adds multiplier * acc and an offset holding -multiplier * z * sum(qw): a bound a
  // few fp32 roundings of those terms wide.
  const double zero_term = in_q.scale * in_q.zero_point;
  std::size_t bad = 0;
  double worst_vs_exact = 0, largest = 0;
  for (std::size_t y = 0; y < ho; ++y)
    for (std::size_t x = 0; x < wo; ++x)
      for (std::size_t n = 0; n < c.cout; ++n) {
        const std::size_t o = (y * wo + x) * c.cout + n;
        double wsum = 0;
        for (std::size_t i = 0; i < k; ++i) wsum += std::fabs(weight_deq[n * k + i]);
        const double tol = 2e-6 * (magnitude[o] + zero_term * wsum) + 1e-6;
        const double got = out.view.pixel(y, x)[n];
        if (std::fabs(got - ref[o]) > tol && bad++ < 5)
          MESSAGE("fp32 out (", y, ",", x, ",", n, "): ", got, " vs ", ref[o]);
        worst_vs_exact = std::max(worst_vs_exact, std::fabs(got - exact[o]));
        largest = std::max(largest, std::fabs(exact[o]));
      }
  CHECK(bad == 0);
  // Nothing outside the interior written.
  std::size_t touched = 0;
  const std::size_t stride = out.view.row_stride;
  for (std::size_t i = 0; i < out.storage.size(); ++i) {
    const std::size_t row = i / stride, col = i % stride;
    const bool interior = row >= 1 && row <= ho && col >= c.cout && col < (wo + 1) * c.cout;
    if (!interior && out.storage.data()[i] != 12345.0f) ++touched;
  }
  CHECK(touched == 0);
  // What the quantisation costs against the unquantised convolution: a few steps of the grids.
  CHECK(worst_vs_exact <= 0.03 * largest + 1e-6);

  // u8 output, requantised to the grid of the reference's range.
  double lo = 0, hi = 0;
  for (double v : ref) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  const QuantParams out_q = QuantParams::from_range(float(lo), float(hi));
  PaddedU8 out8(ho, wo, c.cout, 1, 1, 77);
  conv.run(in.view, out8.view, out_q, threads);
  std::size_t off_by_one = 0, worse = 0;
  for (std::size_t y = 0; y < ho; ++y)
    for (std::size_t x = 0; x < wo; ++x)
      for (std::size_t n = 0; n < c.cout; ++n) {
        const int want = quantize_u8(ref[(y * wo + x) * c.cout + n], out_q.scale, out_q.zero_point);
        const int got = out8.view.pixel(y, x)[n];
        if (got != want) (std::abs(got - want) == 1 ? off_by_one : worse)++;
      }
  CHECK(worse == 0);
  CHECK(off_by_one <= 1 + ho * wo * c.cout / 200);  // ties and last-bit rounding only
  std::size_t border_touched = 0;
  const std::size_t stride8 = out8.view.row_stride;
  for (std::size_t i = 0; i + 4 < out8.storage.size(); ++i) {
    const std::size_t row = i / stride8, col = i % stride8;
    const bool interior = row >= 1 && row <= ho && col >= c.cout && col < (wo + 1) * c.cout;
    if (!interior && out8.storage[i] != 77) ++border_touched;
  }
  CHECK(border_touched == 0);
}

// The int8 kernels of every instruction set of the registry this CPU can run, whichever the kernel
// paths would pick.
const std::vector<ElementKernels>& int8_tables() {
  static const std::vector<ElementKernels> sets = [] {
    std::vector<ElementKernels> out;
    for (const KernelEntry& e : kernel_registry()) {
      if (e.op != KernelOp::conv_tile || e.element != ElementType::int8 || !e.runnable) continue;
      if (std::any_of(out.begin(), out.end(), [&](const ElementKernels& k) { return e.isa == k.isa; })) continue;
      ElementKernels k = element_kernels_of(e.path, ElementType::int8, e.isa);
      if (k.runs) out.push_back(k);
    }
    return out;
  }();
  return sets;
}

}  // namespace

TEST_CASE("int8 conv: every camera-layer shape and tail against the dequantised double reference") {
  REQUIRE_FALSE(int8_tables().empty());
  for (const ElementKernels& kt : int8_tables()) {
  CAPTURE(std::string(kt.isa));
  const Int8Case cases[] = {
      {8, 16, 9, 11, 7, 7, 2, 2, 3, 3, Activation::leaky_relu},   // conv1-like (Cin padded to 8)
      {16, 32, 10, 13, 5, 5, 2, 2, 2, 2, Activation::leaky_relu},  // conv2, conv3
      {32, 33, 7, 9, 3, 3, 1, 1, 1, 1, Activation::leaky_relu},    // conv3_1: one channel past a panel
      {64, 70, 6, 5, 3, 3, 2, 2, 1, 1, Activation::leaky_relu},    // conv4..6: three panels, the last short
      {4, 1, 5, 5, 3, 3, 1, 1, 1, 1, Activation::none},            // the smallest Cin, one output channel
      {12, 17, 4, 7, 1, 1, 1, 1, 0, 0, Activation::relu},          // 1x1, relu
  };
  std::uint32_t seed = 100;
  for (const Int8Case& c : cases)
    for (int threads : {1, 2}) {
      INFO("cin ", c.cin, " cout ", c.cout, " ", c.h, "x", c.w, " k", c.kh, " s", c.sh, " threads ", threads);
      check_int8_conv(kt, c, threads, seed += 3);
    }
  // M = 1..2*13+1 output pixels: every m_valid of every variant.
  for (std::size_t wdt = 1; wdt <= 27; ++wdt) {
    INFO("M tail ", wdt);
    check_int8_conv(kt, {8, 40, 1, wdt, 3, 3, 1, 1, 1, 1, Activation::leaky_relu}, 2, seed += 3);
  }
  }
}

TEST_CASE("int8 conv: every table gives the same bytes (integer sums, the same fp32 epilogue)") {
  const auto tables = int8_tables();
  const auto input = random_floats(9 * 11 * 16, 21, 0.0f, 1.0f);
  const auto weight = random_floats(37 * 16 * 25, 22);
  const auto bias = random_floats(37, 23);
  const QuantParams q = QuantParams::from_range(-0.1f, 1.0f);
  PaddedU8 in(9, 11, 16, 2, 2, static_cast<std::uint8_t>(q.zero_point));
  for (std::size_t i = 0; i < 9 * 11; ++i)
    for (std::size_t ch = 0; ch < 16; ++ch) in.view.pixel(i / 11, i % 11)[ch] = q.quantize(input[i * 16 + ch]);
  const QuantParams out_q = QuantParams::from_range(-3.0f, 12.0f);
  std::vector<std::vector<std::uint8_t>> u8;
  std::vector<std::vector<float>> f32;
  for (const ElementKernels& kt : tables) {
    const Int8Conv conv(kt, {16, 37, 5, 5, 2, 2, 2, 2}, weight.data(), bias.data(), Activation::leaky_relu, 0.1f, q);
    PaddedU8 o(5, 6, 37, 0, 0, 0);
    conv.run(in.view, o.view, out_q, 2);
    u8.push_back(o.storage);
    PaddedImage of(5, 6, 37, 0, 0);
    conv.run(in.view, of.view, 2);
    f32.emplace_back(of.storage.data(), of.storage.data() + of.storage.size());
  }
  for (std::size_t t = 1; t < tables.size(); ++t) {
    CAPTURE(std::string(tables[t].isa));
    CHECK(u8[t] == u8[0]);
    CHECK(f32[t] == f32[0]);
  }
}

TEST_CASE("int8 conv: 1 and 2 threads give the same bytes") {
  for (const ElementKernels& kt : int8_tables()) {
  const auto input = random_floats(12 * 14 * 32, 7, 0.0f, 1.0f);
  const auto weight = random_floats(48 * 32 * 9, 8);
  const QuantParams q = QuantParams::from_range(0.0f, 1.0f);
  PaddedU8 in(12, 14, 32, 1, 1, 0);
  for (std::size_t i = 0; i < 12 * 14; ++i)
    for (std::size_t ch = 0; ch < 32; ++ch) in.view.pixel(i / 14, i % 14)[ch] = q.quantize(input[i * 32 + ch]);
  const Int8Conv conv(kt, {32, 48, 3, 3, 1, 1, 1, 1}, weight.data(), nullptr, Activation::leaky_relu, 0.1f, q);
  const QuantParams out_q = QuantParams::from_range(-2.0f, 20.0f);
  PaddedU8 a(12, 14, 48, 1, 1, 0), b(12, 14, 48, 1, 1, 0);
  conv.run(in.view, a.view, out_q, 1);
  conv.run(in.view, b.view, out_q, 2);
  CHECK(a.storage == b.storage);
  }
}

TEST_CASE("int8 conv on AMX tiles: the dequantised reference, and the same bytes as AVX512-VNNI") {
  const ElementKernels vnni = element_kernels_of(Isa::avx512, ElementType::int8, "avx512vnni");
  if (!vnni.runs || !vnni.amx) {
    MESSAGE("this CPU (or OS) has no AMX-INT8: the AMX convolution is not run (the engine uses AVX512-VNNI)");
    return;
  }
  const bool amx = true;
  std::uint32_t seed = 700;
  // Output widths below, at and past one run of 16 (the last run shifted left), one and several
  // rows (an odd run count leaves a block of one run), channel counts that end mid-panel.
  for (std::size_t h : {1, 2, 3})
    for (std::size_t w : {1, 7, 15, 16, 17, 33}) {
      INFO("AMX 3x3 ", h, "x", w);
      check_int8_conv(vnni, {64, 40, h, w, 3, 3, 1, 1, 1, 1, Activation::leaky_relu}, 2, seed += 3, amx);
    }
  const Int8Case cases[] = {
      {64, 1, 4, 18, 3, 3, 1, 1, 1, 1, Activation::relu},
      {64, 17, 4, 18, 3, 3, 1, 1, 1, 1, Activation::none},
      {64, 70, 12, 36, 5, 5, 2, 2, 2, 2, Activation::leaky_relu},   // conv2's kind: 5x5 stride 2
      {128, 33, 9, 27, 3, 3, 2, 2, 1, 1, Activation::leaky_relu},   // 3x3 stride 2
      {192, 48, 4, 13, 1, 1, 1, 1, 0, 0, Activation::relu},         // 1x1
  };
  for (const Int8Case& c : cases)
    for (int threads : {1, 2}) {
      INFO("AMX cin ", c.cin, " cout ", c.cout, " ", c.h, "x", c.w, " k", c.kh, " s", c.sh, " threads ", threads);
      check_int8_conv(vnni, c, threads, seed += 3, amx);
    }
  // The same bytes as the AVX512-VNNI kernel (exact s32 sums, the same epilogue).
  const auto input = random_floats(10 * 21 * 64, 31, 0.0f, 1.0f);
  const auto weight = random_floats(45 * 64 * 9, 32);
  const auto bias = random_floats(45, 33);
  const QuantParams q = QuantParams::from_range(-0.1f, 1.0f);
  PaddedU8 in(10, 21, 64, 1, 1, static_cast<std::uint8_t>(q.zero_point));
  for (std::size_t i = 0; i < 10 * 21; ++i)
    for (std::size_t ch = 0; ch < 64; ++ch) in.view.pixel(i / 21, i % 21)[ch] = q.quantize(input[i * 64 + ch]);
  const QuantParams out_q = QuantParams::from_range(-3.0f, 12.0f);
  const Conv2dShape shape{64, 45, 3, 3, 1, 1, 1, 1};
  const Int8Conv on_amx(vnni, shape, weight.data(), bias.data(), Activation::leaky_relu, 0.1f, q, amx);
  const Int8Conv on_vnni(vnni, shape, weight.data(), bias.data(), Activation::leaky_relu, 0.1f, q);
  REQUIRE(on_amx.uses_amx());
  PaddedU8 a(10, 21, 45, 0, 0, 0), b(10, 21, 45, 0, 0, 0);
  on_amx.run(in.view, a.view, out_q, 2);
  on_vnni.run(in.view, b.view, out_q, 2);
  CHECK(a.storage == b.storage);
  PaddedImage af(10, 21, 45, 0, 0), bf(10, 21, 45, 0, 0);
  on_amx.run(in.view, af.view, 2);
  on_vnni.run(in.view, bf.view, 2);
  CHECK(std::equal(af.storage.data(), af.storage.data() + af.storage.size(), bf.storage.data()));
  // A shape AMX does not take runs on the table's kernels whatever is asked for.
  CHECK_FALSE(Int8Conv(vnni, {32, 16, 3, 3, 1, 1, 1, 1}, weight.data(), nullptr, Activation::none, 0.1f, q, amx).uses_amx());
}

TEST_CASE("int8 conv quantisation: the grid holds 0 exactly, rounds to nearest and clamps") {
  const QuantParams q = QuantParams::from_range(-0.5f, 2.0f);
  CHECK(q.scale == doctest::Approx(2.5 / 255));
  CHECK(q.zero_point == 51);  // round(0.5 / (2.5 / 255)) = round(51.0)
  CHECK(q.dequantize(static_cast<std::uint8_t>(q.zero_point)) == 0.0f);
  CHECK(q.quantize(0.0f) == 51);
  CHECK(q.quantize(100.0f) == 255);
  CHECK(q.quantize(-100.0f) == 0);
  CHECK(q.quantize(q.scale * 10.4f) == 61);
  const QuantParams positive = QuantParams::from_range(0.25f, 4.0f);  // the range is widened to include 0
  CHECK(positive.zero_point == 0);
  CHECK(positive.scale == doctest::Approx(4.0 / 255));
  const QuantParams zero = QuantParams::from_range(0.0f, 0.0f);
  CHECK(zero.scale == 1.0f);
  CHECK_THROWS_WITH_AS(QuantParams::from_range(0.0f, INFINITY), doctest::Contains("expected a finite activation range"),
                       std::invalid_argument);
  // Per-channel weights: the largest |w| of each channel maps to +-127, an all-zero channel to scale 1.
  const float w[8] = {0.504f, -1.0f, 0.25f, 0.0f, 0, 0, 0, 0};
  std::int8_t qw[8];
  float s[2];
  quantize_weights_per_channel(w, 2, 4, qw, s);
  CHECK(s[0] == doctest::Approx(1.0 / 127));
  CHECK(qw[1] == -127);
  CHECK(qw[0] == 64);  // round(64.008)
  CHECK(qw[2] == 32);  // round(31.75)
  CHECK(s[1] == 1.0f);
  CHECK(qw[4] == 0);
}

TEST_CASE("int8 conv refusals name what was expected") {
  REQUIRE_FALSE(int8_tables().empty());
  const ElementKernels& kt = int8_tables().front();
  const std::vector<float> w(4 * 6 * 9, 0.1f);
  CHECK_THROWS_WITH_AS(Int8Conv(kt, {6, 4, 3, 3, 1, 1, 1, 1}, w.data(), nullptr, Activation::none, 0.0f, QuantParams{}),
                       doctest::Contains("expected a multiple of 4 input channels, found 6"), std::invalid_argument);
  CHECK_THROWS_WITH_AS(
      Int8Conv(kt, {4, 6, 3, 3, 1, 1, 1, 1}, w.data(), nullptr, Activation::none, 0.0f, QuantParams{0.0f, 0}),
      doctest::Contains("expected an input scale > 0"), std::invalid_argument);
}
