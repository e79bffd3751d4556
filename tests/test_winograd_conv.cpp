// Winograd F(4x4, 3x3) against the naive double reference on every kernel path this machine can
// run: the two tile transforms alone against B^T d B and A^T M A written out as matrix products,
// and the whole operator, 3x3 stride 1 and 5x5 stride 2 (polyphase), on sizes that cut tiles at
// every edge (outputs 1 .. 9 high and wide, not multiples of 4),
// channel counts that leave vector tails, Cout over several NR panels and tile counts that leave
// every m <= MR, with thread-count independence and nothing written outside the output.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

#include "fusion/kernels/conv2d.hpp"
#include "kernels/kernel_registry.hpp"
#include "kernels/kernel_table.hpp"
#include "kernels/winograd_conv.hpp"
#include "support/naive_reference.hpp"
#include "support/test_support.hpp"
#include "support/winograd_transforms.hpp"

using namespace fusion;
using namespace fusion::test;

namespace {

constexpr double kBT[6][6] = {{4, 0, -5, 0, 1, 0},  {0, -4, -4, 1, 1, 0}, {0, 4, -4, -1, 1, 0},
                              {0, -2, -1, 2, 1, 0}, {0, 2, -1, -2, 1, 0}, {0, 4, 0, -5, 0, 1}};
constexpr double kAT[4][6] = {{1, 1, 1, 1, 1, 0}, {0, 1, -1, 2, -2, 0}, {0, 1, 1, 4, 4, 0}, {0, 1, -1, 8, -8, 1}};

struct WinoCase {
  std::size_t cin, cout, h, w;
  Activation act;
  std::size_t kernel = 3, stride = 1;  // or 5, 2 (polyphase)
};

void check_winograd(const KernelTable& kt, const WinoCase& c, std::uint32_t seed) {
  const auto input = random_floats(c.h * c.w * c.cin, seed);
  const std::size_t k = c.kernel, s = c.stride, p = k / 2;
  const auto weight = random_floats(c.cout * c.cin * k * k, seed + 1);
  const auto bias = random_floats(c.cout, seed + 2);
  std::size_t ho = 0, wo = 0;
  std::vector<double> magnitude;
  const auto ref = conv2d_reference(input, c.h, c.w, c.cin, weight, bias, c.cout, k, k, s, s, p, p, c.act, 0.1, ho, wo,
                                    &magnitude);
  REQUIRE(ho == c.h / s);
  REQUIRE(wo == c.w / s);
  // Winograd reads no border, so the input gets none: a read outside the image would be caught
  // by the sanitizers' build of this test.
  PaddedImage in(c.h, c.w, c.cin, 0, 0, &input);
  const Conv2d conv(kt, {c.cin, c.cout, k, k, s, s, p, p}, weight.data(), bias.data(), c.act, 0.1f,
                    ConvPlan{.algorithm = ConvAlgorithm::winograd, .height = c.h, .width = c.w});
  REQUIRE(conv.algorithm() == ConvAlgorithm::winograd);
  PaddedImage one(ho, wo, c.cout, 1, 1), two(ho, wo, c.cout, 1, 1);
  for (std::size_t i = 0; i < one.storage.size(); ++i) one.storage[i] = two.storage[i] = 12345.0f;
  conv.run(in.view, one.view, 1);
  conv.run(in.view, two.view, 2);
  std::size_t bad = 0;
  double worst = 0.0;
  for (std::size_t y = 0; y < ho; ++y)
    for (std::size_t x = 0; x < wo; ++x)
      for (std::size_t n = 0; n < c.cout; ++n) {
        const std::size_t o = (y * wo + x) * c.cout + n;
        const double err = std::fabs(double(one.view.pixel(y, x)[n]) - ref[o]);
        worst = std::max(worst, err / (magnitude[o] + 1e-30));
        if (err > 1e-5 * magnitude[o] + 1e-6) ++bad;
      }
  std::size_t touched = 0;
  for (std::size_t i = 0; i < one.storage.size(); ++i) touched += one.storage[i] != 12345.0f;
  INFO(isa_name(kt.isa), " k=", k, " s=", s, " cin=", c.cin, " cout=", c.cout, " h=", c.h, " w=", c.w, " tiles=",
       WinogradConv::tile_count(ElementType::f32, ho, wo), " worst error / magnitude=", worst);
  CHECK(bad == 0);
  CHECK(touched == ho * wo * c.cout);
  CHECK(std::memcmp(one.storage.data(), two.storage.data(), one.storage.size() * sizeof(float)) == 0);
}

}  // namespace

TEST_CASE("winograd conv tile transforms match B^T d B and A^T M A, every registered kernel") {
  for (const WinogradTransforms& t : registered_winograd_transforms(ElementType::f32)) {
    REQUIRE(t.output_entry != nullptr);
    const WinogradInputFn input = t.input;
    const WinogradOutputFn output = t.output;
    INFO(std::string(t.input_entry->name), " ", std::string(t.output_entry->name));
    for (std::size_t channels : {1, 3, 16, 35}) {
      const auto d = random_floats(36 * channels, 11 + std::uint32_t(channels));
      const void* patch[36];
      for (std::size_t p = 0; p < 36; ++p) patch[p] = d.data() + p * channels;
      std::vector<float> v(36 * (channels + 5), -7.0f);  // v_stride = channels + 5: gaps untouched
      input(WinogradInputArgs{patch, channels, v.data(), channels + 5});
      const auto m = random_floats(36 * channels, 31 + std::uint32_t(channels));
      const auto bias = random_floats(channels, 41);
      std::vector<float> y(16 * channels, 0.0f);
      void* out[16];
      for (std::size_t p = 0; p < 16; ++p) out[p] = p == 5 ? nullptr : y.data() + p * channels;  // pixel 5: skipped
      output(WinogradOutputArgs{m.data(), channels, bias.data(), out, ElementType::f32, channels, Activation::none, 0.0f});
      for (std::size_t c = 0; c < channels; ++c) {
        for (std::size_t a = 0; a < 6; ++a)
          for (std::size_t b = 0; b < 6; ++b) {
            double s = 0.0, mag = 0.0;
            for (std::size_t i = 0; i < 6; ++i)
              for (std::size_t j = 0; j < 6; ++j) {
                s += kBT[a][i] * double(d[(i * 6 + j) * channels + c]) * kBT[b][j];
                mag += std::fabs(kBT[a][i] * double(d[(i * 6 + j) * channels + c]) * kBT[b][j]);
              }
            CHECK(std::fabs(v[(a * 6 + b) * (channels + 5) + c] - s) <= 1e-6 * mag + 1e-7);
          }
        for (std::size_t g = channels; g < channels + 5; ++g) CHECK(v[g] == -7.0f);
        for (std::size_t a = 0; a < 4; ++a)
          for (std::size_t b = 0; b < 4; ++b) {
            double s = bias[c], mag = std::fabs(bias[c]);
            for (std::size_t i = 0; i < 6; ++i)
              for (std::size_t j = 0; j < 6; ++j) {
                s += kAT[a][i] * double(m[(i * 6 + j) * channels + c]) * kAT[b][j];
                mag += std::fabs(kAT[a][i] * double(m[(i * 6 + j) * channels + c]) * kAT[b][j]);
              }
            const float got = y[(a * 4 + b) * channels + c];
            if (a * 4 + b == 5) CHECK(got == 0.0f);
            else CHECK(std::fabs(got - s) <= 1e-6 * mag + 1e-7);
          }
      }
    }
  }
}

TEST_CASE("winograd conv matches the naive reference at every tile edge, every path") {
  std::uint32_t seed = 100;
  for (Isa isa : runnable_isas()) {
    const KernelTable& kt = kernel_table(isa);
    SUBCASE(std::string(isa_name(isa)).c_str()) {
      for (std::size_t h : {1, 2, 3, 4, 5, 8, 9})
        for (std::size_t w : {1, 3, 4, 6, 7, 13})
          check_winograd(kt, {5, 7, h, w, Activation::leaky_relu}, seed++);
      for (std::size_t cin : {1, 3, 16, 17, 33})
        for (std::size_t cout : {std::size_t{1}, std::size_t{5}, std::size_t{17}, kt.nr(), 2 * kt.nr() + 3})
          check_winograd(kt, {cin, cout, 7, 10, Activation::leaky_relu}, seed++);
      // Tile counts 1 .. 2 MR + 1: every m_valid of the GEMM's M tiles.
      for (std::size_t tiles = 1; tiles <= 2 * kMaxMr + 1; ++tiles)
        check_winograd(kt, {8, 12, 4, 4 * tiles - 1, Activation::relu}, seed++);
      check_winograd(kt, {64, 64, 16, 52, Activation::none}, seed++);  // conv3_1's spatial size
      // 5x5 stride 2 through the polyphase view: even sizes 2 .. 18 (output 1 .. 9), channel tails.
      for (std::size_t h : {2, 4, 6, 10, 18})
        for (std::size_t w : {2, 8, 14, 26})
          check_winograd(kt, {5, 7, h, w, Activation::leaky_relu, 5, 2}, seed++);
      for (std::size_t cin : {1, 3, 16, 17})
        for (std::size_t cout : {std::size_t{1}, std::size_t{17}, 2 * kt.nr() + 3})
          check_winograd(kt, {cin, cout, 14, 20, Activation::leaky_relu, 5, 2}, seed++);
      check_winograd(kt, {32, 64, 32, 104, Activation::none, 5, 2}, seed++);  // conv3's input size
    }
  }
}

TEST_CASE("winograd conv refuses shapes and sizes it was not planned for") {
  const KernelTable& kt = kernel_table(Isa::sse2);
  const auto weight = random_floats(4 * 4 * 49, 1);
  CHECK_THROWS_AS(Conv2d(kt, {4, 4, 5, 5, 1, 1, 2, 2}, weight.data(), nullptr, Activation::none, 0.0f,
                         ConvPlan{.algorithm = ConvAlgorithm::winograd, .height = 8, .width = 8}),
                  std::invalid_argument);
  CHECK_THROWS_AS(Conv2d(kt, {4, 4, 5, 5, 2, 2, 2, 2}, weight.data(), nullptr, Activation::none, 0.0f,
                         ConvPlan{.algorithm = ConvAlgorithm::winograd, .height = 8, .width = 9}),  // odd width: no polyphase view
                  std::invalid_argument);
  CHECK_THROWS_AS(Conv2d(kt, {4, 4, 7, 7, 2, 2, 3, 3}, weight.data(), nullptr, Activation::none, 0.0f,
                         ConvPlan{.algorithm = ConvAlgorithm::winograd, .height = 8, .width = 8}),
                  std::invalid_argument);
  CHECK_THROWS_AS(Conv2d(kt, {4, 4, 3, 3, 2, 2, 1, 1}, weight.data(), nullptr, Activation::none, 0.0f,
                         ConvPlan{.algorithm = ConvAlgorithm::winograd, .height = 8, .width = 8}),
                  std::invalid_argument);
  const Conv2d conv(kt, {4, 4, 3, 3, 1, 1, 1, 1}, weight.data(), nullptr, Activation::none, 0.0f,
                    ConvPlan{.algorithm = ConvAlgorithm::winograd, .height = 8, .width = 8});
  PaddedImage in(8, 9, 4, 0, 0), out(8, 9, 4, 0, 0);
  CHECK_THROWS_AS(conv.run(in.view, out.view, 1), std::invalid_argument);
}
