// The bf16 convolutions against the naive double reference on the bf16-rounded operands (where the
// CPU has AVX512_BF16; elsewhere a message says they were skipped):
//   Conv2d's direct bf16 plan (the implicit GEMM, on AVX512_BF16 or AMX tiles): fp32 accumulation of
//     exact bf16 products, so within fp32 rounding of the reference (fp32 output) or one bf16
//     rounding (bf16 output);
//   Conv2d's bf16 Winograd plan, F(2x2, 3x3): its two transforms alone against B^T d B and A^T M A written out,
//     then the whole operator, 3x3 stride 1 and 5x5 stride 2 (polyphase), on sizes that cut tiles at
//     every edge, channel counts with vector tails, Cout over several NR panels, every m <= MR of its
//     GEMM, bf16 and fp32 outputs, within its measured accuracy, with thread-count independence and
//     nothing written outside the output;
//   Linear in bf16: within fp32 rounding of the reference on the rounded operands (end of the file).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "fusion/kernels/conv2d.hpp"
#include "fusion/kernels/linear.hpp"
#include "kernels/kernel_registry.hpp"
#include "kernels/kernel_table.hpp"
#include "support/naive_reference.hpp"
#include "support/test_support.hpp"
#include "support/winograd_transforms.hpp"

using namespace fusion;
using namespace fusion::test;

namespace {

constexpr double kBT[4][4] = {{1, 0, -1, 0}, {0, 1, 1, 0}, {0, -1, 1, 0}, {0, 1, 0, -1}};
constexpr double kAT[2][4] = {{1, 1, 1, 0}, {0, 1, -1, -1}};
constexpr std::uint16_t kCanary = 0x7fc1;  // a bf16 NaN no kernel writes
// The bf16 Winograd plan's error bound, as a fraction of sum |w x| per output: rounding V and U to bf16
// (2^-9 each) grows through the transforms; measured worst over this file's cases 6.9e-3.
constexpr double kWinogradTolerance = 2e-2;

std::vector<float> rounded_to_bf16(std::vector<float> v) {
  for (float& x : v) x = bf16_to_float(float_to_bf16(x));
  return v;
}

// An owned [H][W][C] bf16 activation with a zero border, filled from dense floats (rounded).
struct Bf16Image {
  std::vector<std::uint16_t> storage;
  Bf16ImageView view;
  Bf16Image(std::size_t h, std::size_t w, std::size_t c, std::size_t pad, const std::vector<float>* dense = nullptr,
            std::uint16_t fill = 0)
      : storage((h + 2 * pad) * (w + 2 * pad) * c + 2, fill) {  // +2: room to keep data 4-byte aligned
    const std::size_t stride = (w + 2 * pad) * c;
    std::uint16_t* base = storage.data() + (reinterpret_cast<std::uintptr_t>(storage.data()) % 4 ? 1 : 0);
    view = Bf16ImageView{base + pad * stride + pad * c, h, w, c, stride};
    if (dense)
      for (std::size_t y = 0; y < h; ++y)
        for (std::size_t x = 0; x < w; ++x)
          for (std::size_t ch = 0; ch < c; ++ch)
            view.data[y * stride + x * c + ch] = float_to_bf16((*dense)[(y * w + x) * c + ch]);
  }
  float at(std::size_t y, std::size_t x, std::size_t ch) const {
    return bf16_to_float(view.data[y * view.row_stride + x * view.channels + ch]);
  }
};

struct Case {
  std::size_t cin, cout, h, w;
  Activation act;
  std::size_t kernel = 3, stride = 1;  // or 5, 2 (polyphase)
};

// Runs one case through `run(input, bf16 output, threads)` and `run(input, fp32 output, threads)`,
// checks both against the reference on the rounded operands within `relative` of sum |w x| (the
// bf16 output also within one bf16 rounding), thread independence, and the untouched border.
template <class Op>
void check_case(const Op& op, const Case& c, const std::vector<float>& input, const std::vector<float>& weight,
                const std::vector<float>& bias, std::size_t pad, double relative) {
  const std::size_t k = c.kernel, s = c.stride, p = k / 2;
  std::size_t ho = 0, wo = 0;
  std::vector<double> magnitude;
  const auto ref = conv2d_reference(input, c.h, c.w, c.cin, weight, bias, c.cout, k, k, s, s, p, p, c.act, 0.1, ho, wo,
                                    &magnitude);
  Bf16Image in(c.h, c.w, c.cin, pad, &input);
  Bf16Image one(ho, wo, c.cout, 1, nullptr, kCanary), two(ho, wo, c.cout, 1, nullptr, kCanary);
  PaddedImage f32(ho, wo, c.cout, 1, 1);
  for (std::size_t i = 0; i < f32.storage.size(); ++i) f32.storage[i] = 12345.0f;
  op.run(in.view, one.view, 1);
  op.run(in.view, two.view, 2);
  op.run(in.view, f32.view, 2);
  std::size_t bad = 0, bad_bf16 = 0;
  double worst = 0.0;
  for (std::size_t y = 0; y < ho; ++y)
    for (std::size_t x = 0; x < wo; ++x)
      for (std::size_t n = 0; n < c.cout; ++n) {
        const std::size_t o = (y * wo + x) * c.cout + n;
        const double got = f32.view.pixel(y, x)[n], limit = relative * magnitude[o] + 1e-6;
        worst = std::max(worst, std::fabs(got - ref[o]) / (magnitude[o] + 1e-30));
        if (std::fabs(got - ref[o]) > limit) ++bad;
        // The bf16 store is the fp32 value rounded once.
        if (one.at(y, x, n) != bf16_to_float(float_to_bf16(float(got)))) ++bad_bf16;
      }
  std::size_t touched = 0, touched_f32 = 0;
  for (std::uint16_t v : one.storage) touched += v != kCanary;
  for (std::size_t i = 0; i < f32.storage.size(); ++i) touched_f32 += f32.storage[i] != 12345.0f;
  INFO("k=", k, " s=", s, " cin=", c.cin, " cout=", c.cout, " h=", c.h, " w=", c.w, " worst error / magnitude=", worst);
  CHECK(bad == 0);
  CHECK(bad_bf16 == 0);
  CHECK(touched == ho * wo * c.cout);
  CHECK(touched_f32 == ho * wo * c.cout);
  CHECK(one.storage == two.storage);
}

const KernelTable& avx512() { return kernel_table(Isa::avx512); }
bool has_bf16() { return kernel_path_runs(avx512(), ElementType::bf16); }
bool has_amx_bf16() { return has_bf16() && avx512().of(ElementType::bf16).amx; }
std::size_t bf16_nr() { return avx512().of(ElementType::bf16).nr; }

// amx: the plan asks for AMX tiles (where the CPU has them: shapes with Cin % 32 == 0 take them).
void check_direct(const Case& c, std::uint32_t seed, bool amx = false) {
  const auto input = rounded_to_bf16(random_floats(c.h * c.w * c.cin, seed));
  const std::size_t k = c.kernel;
  const auto weight = rounded_to_bf16(random_floats(c.cout * c.cin * k * k, seed + 1));
  const auto bias = random_floats(c.cout, seed + 2);
  ConvPlan plan;
  plan.element = ElementType::bf16;
  plan.amx = amx;
  const Conv2d conv(avx512(), {c.cin, c.cout, k, k, c.stride, c.stride, k / 2, k / 2}, weight.data(), bias.data(), c.act,
                    0.1f, plan);
  REQUIRE(conv.uses_amx() == amx);
  check_case(conv, c, input, weight, bias, k / 2, 1e-5);
}

void check_winograd(const Case& c, std::uint32_t seed) {
  const auto input = rounded_to_bf16(random_floats(c.h * c.w * c.cin, seed));
  const std::size_t k = c.kernel, s = c.stride;
  const auto weight = random_floats(c.cout * c.cin * k * k, seed + 1);  // rounded after the transform
  const auto bias = random_floats(c.cout, seed + 2);
  const ConvPlan plan{ConvAlgorithm::winograd, c.h, c.w, ElementType::bf16};
  const Conv2d conv(avx512(), {c.cin, c.cout, k, k, s, s, k / 2, k / 2}, weight.data(), bias.data(), c.act, 0.1f, plan);
  REQUIRE(std::string(conv.algorithm_name()) == "winograd_f2x2_bf16");
  check_case(conv, c, input, weight, bias, 0, kWinogradTolerance);  // no border: Winograd reads none
}

}  // namespace

TEST_CASE("conv bf16 direct: matches the naive reference on the rounded operands") {
  if (!has_bf16()) {
    MESSAGE("this CPU has no AVX512_BF16: the bf16 convolutions are not run (and the engine refuses bf16)");
    return;
  }
  std::uint32_t seed = 500;
  for (std::size_t h : {1, 3, 8})
    for (std::size_t w : {1, 5, 13}) check_direct({6, 7, h, w, Activation::leaky_relu}, seed++);
  for (std::size_t cout : {std::size_t{1}, std::size_t{31}, std::size_t{33}, 2 * bf16_nr() + 3})
    check_direct({16, cout, 5, 9, Activation::relu}, seed++);
  for (std::size_t pixels = 1; pixels <= 2 * kMaxMr + 1; ++pixels)  // every m_valid of every variant
    check_direct({4, 8, 1, pixels, Activation::none}, seed++);
  check_direct({6, 16, 12, 20, Activation::leaky_relu, 7, 2}, seed++);  // conv1's shape
  check_direct({8, 16, 10, 14, Activation::leaky_relu, 5, 2}, seed++);
}

TEST_CASE("conv bf16 on AMX tiles: matches the naive reference on the rounded operands") {
  if (!has_amx_bf16()) {
    MESSAGE("this CPU (or OS) has no AMX-BF16: the AMX convolution is not run (the engine uses AVX512_BF16)");
    return;
  }
  std::uint32_t seed = 900;
  // Output widths below, at and past one run of 16 (the last run shifted left), one and several rows
  // (an odd run count leaves a block of one run), channel counts that end mid-panel.
  for (std::size_t h : {1, 2, 3})
    for (std::size_t w : {1, 7, 15, 16, 17, 31, 33, 40}) check_direct({32, 40, h, w, Activation::leaky_relu}, seed++, true);
  for (std::size_t cout : {std::size_t{1}, std::size_t{16}, std::size_t{17}, std::size_t{31}, 2 * bf16_nr() + 3})
    check_direct({64, cout, 3, 18, Activation::relu}, seed++, true);
  check_direct({32, 64, 12, 36, Activation::leaky_relu, 5, 2}, seed++, true);  // conv2's kind: 5x5 stride 2
  check_direct({64, 32, 9, 27, Activation::none, 3, 2}, seed++, true);         // 3x3 stride 2
  check_direct({96, 48, 4, 13, Activation::leaky_relu, 1, 1}, seed++, true);   // 1x1
  // A shape AMX does not take runs on AVX512_BF16 whatever is asked for.
  const std::vector<float> w(16 * 6 * 9, 0.5f), b(16, 0.0f);
  ConvPlan plan;
  plan.element = ElementType::bf16;
  plan.amx = true;
  CHECK_FALSE(Conv2d(avx512(), {6, 16, 3, 3, 1, 1, 1, 1}, w.data(), b.data(), Activation::none, 0.1f, plan).uses_amx());
}

TEST_CASE("conv bf16 winograd F(2x2, 3x3): the transforms match B^T d B and A^T M A, every registered kernel") {
  std::size_t swept = 0;
  for (const WinogradTransforms& t : registered_winograd_transforms(ElementType::bf16)) {
  REQUIRE(t.output_entry != nullptr);
  const WinogradInputFn input = t.input;
  const WinogradOutputFn output = t.output;
  ++swept;
  INFO(std::string(t.input_entry->name), " ", std::string(t.output_entry->name));
  for (std::size_t channels : {1, 2, 16, 35}) {
    const auto d = rounded_to_bf16(random_floats(16 * channels, 11 + std::uint32_t(channels)));
    std::vector<std::uint16_t> d16(d.size());
    for (std::size_t i = 0; i < d.size(); ++i) d16[i] = float_to_bf16(d[i]);
    const void* patch[16];
    for (std::size_t p = 0; p < 16; ++p) patch[p] = d16.data() + p * channels;
    std::vector<std::uint16_t> v(16 * (channels + 5), kCanary);  // v_stride = channels + 5: gaps untouched
    input(WinogradInputArgs{patch, channels, v.data(), channels + 5});
    const auto m = random_floats(16 * channels, 31 + std::uint32_t(channels));
    const auto bias = random_floats(channels, 41);
    std::vector<std::uint16_t> y16(4 * channels, 0);
    std::vector<float> y32(4 * channels, 0.0f);
    void* out16[4];
    void* out32[4];
    for (std::size_t p = 0; p < 4; ++p) {
      out16[p] = p == 1 ? nullptr : y16.data() + p * channels;  // pixel 1: skipped
      out32[p] = p == 1 ? nullptr : y32.data() + p * channels;
    }
    output(WinogradOutputArgs{m.data(), channels, bias.data(), out16, ElementType::bf16, channels, Activation::leaky_relu,
                              0.1f});
    output(WinogradOutputArgs{m.data(), channels, bias.data(), out32, ElementType::f32, channels, Activation::leaky_relu,
                              0.1f});
    for (std::size_t c = 0; c < channels; ++c) {
      for (std::size_t a = 0; a < 4; ++a)
        for (std::size_t b = 0; b < 4; ++b) {
          double s = 0.0;
          for (std::size_t i = 0; i < 4; ++i)
            for (std::size_t j = 0; j < 4; ++j) s += kBT[a][i] * double(d[(i * 4 + j) * channels + c]) * kBT[b][j];
          // Sums of at most 4 bf16 values are exact in fp32: V is s rounded to bf16 once.
          CHECK(v[(a * 4 + b) * (channels + 5) + c] == float_to_bf16(float(s)));
        }
      for (std::size_t g = channels; g < channels + 5; ++g) CHECK(v[g] == kCanary);
      for (std::size_t a = 0; a < 2; ++a)
        for (std::size_t b = 0; b < 2; ++b) {
          double s = bias[c], mag = std::fabs(bias[c]);
          for (std::size_t i = 0; i < 4; ++i)
            for (std::size_t j = 0; j < 4; ++j) {
              s += kAT[a][i] * double(m[(i * 4 + j) * channels + c]) * kAT[b][j];
              mag += std::fabs(kAT[a][i] * double(m[(i * 4 + j) * channels + c]) * kAT[b][j]);
            }
          s = s < 0.0 ? 0.1 * s : s;
          const std::size_t p = a * 2 + b;
          if (p == 1) {
            CHECK(y16[p * channels + c] == 0);
            CHECK(y32[p * channels + c] == 0.0f);
          } else {
            CHECK(std::fabs(y32[p * channels + c] - s) <= 1e-6 * mag + 1e-7);
            CHECK(y16[p * channels + c] == float_to_bf16(y32[p * channels + c]));
          }
        }
    }
  }
  }
  if (swept == 0) MESSAGE("this CPU has no AVX512_BF16: no bf16 Winograd transform runs here");
}

TEST_CASE("conv bf16 winograd F(2x2, 3x3): matches the naive reference at every tile edge") {
  if (!has_bf16()) {
    MESSAGE("this CPU has no AVX512_BF16: skipped");
    return;
  }
  const std::size_t nr = bf16_nr();
  std::uint32_t seed = 900;
  for (std::size_t h : {1, 2, 3, 4, 5, 8, 9})
    for (std::size_t w : {1, 3, 4, 6, 7, 13}) check_winograd({6, 7, h, w, Activation::leaky_relu}, seed++);
  for (std::size_t cin : {2, 16, 18, 34})
    for (std::size_t cout : {std::size_t{1}, std::size_t{5}, std::size_t{17}, nr, 2 * nr + 3})
      check_winograd({cin, cout, 7, 10, Activation::leaky_relu}, seed++);
  // Tile counts 1 .. 2 MR + 1: every m_valid of the GEMM's M tiles.
  for (std::size_t tiles = 1; tiles <= 2 * kMaxMr + 1; ++tiles)
    check_winograd({8, 12, 2, 2 * tiles - 1, Activation::relu}, seed++);
  check_winograd({64, 64, 16, 52, Activation::none}, seed++);  // conv3_1's spatial size
  // 5x5 stride 2 through the polyphase view: even sizes 2 .. 18 (output 1 .. 9), channel tails.
  for (std::size_t h : {2, 4, 6, 10, 18})
    for (std::size_t w : {2, 8, 14, 26}) check_winograd({6, 7, h, w, Activation::leaky_relu, 5, 2}, seed++);
  for (std::size_t cin : {2, 16, 18})
    for (std::size_t cout : {std::size_t{1}, std::size_t{17}, 2 * nr + 3})
      check_winograd({cin, cout, 14, 20, Activation::leaky_relu, 5, 2}, seed++);
  check_winograd({32, 64, 32, 104, Activation::none, 5, 2}, seed++);  // conv3's input size
}

TEST_CASE("conv bf16 winograd: refuses shapes and sizes it was not planned for") {
  if (!has_bf16()) {
    MESSAGE("this CPU has no AVX512_BF16: skipped");
    return;
  }
  const auto weight = random_floats(4 * 4 * 49, 1);
  auto plan = [](std::size_t h, std::size_t w) { return ConvPlan{ConvAlgorithm::winograd, h, w, ElementType::bf16}; };
  CHECK_THROWS_AS(Conv2d(avx512(), {4, 4, 5, 5, 1, 1, 2, 2}, weight.data(), nullptr, Activation::none, 0.0f, plan(8, 8)),
                  std::invalid_argument);
  CHECK_THROWS_AS(Conv2d(avx512(), {4, 4, 5, 5, 2, 2, 2, 2}, weight.data(), nullptr, Activation::none, 0.0f, plan(8, 9)),
                  std::invalid_argument);  // odd width: no polyphase view
  CHECK_THROWS_WITH_AS(Conv2d(avx512(), {3, 4, 3, 3, 1, 1, 1, 1}, weight.data(), nullptr, Activation::none, 0.0f, plan(8, 8)),
                       doctest::Contains("an even number of input channels"), std::invalid_argument);
  const Conv2d conv(avx512(), {4, 4, 3, 3, 1, 1, 1, 1}, weight.data(), nullptr, Activation::none, 0.0f, plan(8, 8));
  Bf16Image in(8, 9, 4, 0), out(8, 9, 4, 0);
  CHECK_THROWS_AS(conv.run(in.view, out.view, 1), std::invalid_argument);
}

// Linear with ElementType::bf16 (linear.hpp): fp32 sums of exact bf16 products, so within fp32 rounding of the
// naive double reference on the rounded operands, for every row-group remainder (out mod 4), every
// vector tail of in (mod 32), thread-count independent.
TEST_CASE("linear bf16: matches the naive reference on the rounded operands; results independent of threads") {
  if (!has_bf16()) {
    MESSAGE("this CPU has no AVX512_BF16: the bf16 Linear is not run (and the engine refuses bf16)");
    return;
  }
  std::uint32_t seed = 900;
  for (std::size_t out : {1, 3, 4, 5, 7, 256})
    for (std::size_t in : {1, 2, 31, 32, 33, 63, 100, 7168}) {
      const auto w = random_floats(out * in, seed++);
      const auto x = random_floats(in, seed++);
      const auto b = random_floats(out, seed++);
      for (Activation act : {Activation::none, Activation::relu}) {
        const Linear lin(kernel_table(Isa::avx512), out, in, w.data(), b.data(), act, 0.0f, ElementType::bf16);
        CHECK(lin.element() == ElementType::bf16);
        CHECK(std::string(lin.kernel_name()) == avx512().of(ElementType::bf16).linear.name);
        const auto wr = rounded_to_bf16(w), xr = rounded_to_bf16(x);
        std::vector<float> y1(out), y2(out);
        lin.run(x.data(), y1.data(), 1);
        lin.run(x.data(), y2.data(), 2);
        std::size_t bad = 0;
        for (std::size_t r = 0; r < out; ++r) {
          double sum = b[r], mag = std::fabs(b[r]);
          for (std::size_t k = 0; k < in; ++k) {
            sum += double(wr[r * in + k]) * double(xr[k]);
            mag += std::fabs(double(wr[r * in + k]) * double(xr[k]));
          }
          const double ref = act == Activation::relu ? std::max(sum, 0.0) : sum;
          bad += std::fabs(y1[r] - ref) > 1e-6 * mag + 1e-7;
        }
        INFO(lin.kernel_name(), " out=", out, " in=", in);
        CHECK(bad == 0);
        CHECK(std::memcmp(y1.data(), y2.data(), out * 4) == 0);
      }
    }
}

TEST_CASE("linear: bf16 refused on a path without AVX512_BF16, int8 refused everywhere") {
  const std::vector<float> w(4 * 8, 0.5f);
  for (Isa isa : runnable_isas()) {
    const KernelTable& table = kernel_table(isa);
    INFO(isa_name(isa));
    if (!kernel_path_runs(table, ElementType::bf16))
      CHECK_THROWS_WITH_AS(Linear(table, 4, 8, w.data(), nullptr, Activation::none, 0.0f, ElementType::bf16),
                           doctest::Contains("expected a CPU with AVX512_BF16"), std::invalid_argument);
    CHECK_THROWS_WITH_AS(Linear(table, 4, 8, w.data(), nullptr, Activation::none, 0.0f, ElementType::int8),
                         doctest::Contains("expected f32 or bf16"), std::invalid_argument);
  }
}
