// Conv2d (implicit GEMM, packed weights) in fp32 against the naive double reference, on every kernel
// path this machine can run: odd shapes, every kernel size and stride of fusion-v1, tails in M and
// N; and the plan's refusals. (The micro-kernels alone: test_kernel_sweep.cpp.)
#include <doctest/doctest.h>

#include <cmath>

#include "fusion/kernels/conv2d.hpp"
#include "kernels/kernel_table.hpp"
#include "support/naive_reference.hpp"
#include "support/test_support.hpp"

using namespace fusion;
using namespace fusion::test;

namespace {

struct ConvCase {
  std::size_t cin, cout, h, w, kh, kw, sh, sw, ph, pw;
  Activation act;
};

void check_conv(const KernelTable& kt, const ConvCase& c, int threads, std::uint32_t seed) {
  const auto input = random_floats(c.h * c.w * c.cin, seed);
  const auto weight = random_floats(c.cout * c.cin * c.kh * c.kw, seed + 1);
  const auto bias = random_floats(c.cout, seed + 2);
  std::size_t ho = 0, wo = 0;
  std::vector<double> magnitude;
  const auto ref = conv2d_reference(input, c.h, c.w, c.cin, weight, bias, c.cout, c.kh, c.kw, c.sh, c.sw, c.ph, c.pw, c.act,
                                    0.1, ho, wo, &magnitude);
  PaddedImage in(c.h, c.w, c.cin, c.ph, c.pw, &input);
  // Output with a border too, to check that nothing is written outside the interior.
  PaddedImage out(ho, wo, c.cout, 1, 1);
  for (std::size_t i = 0; i < out.storage.size(); ++i) out.storage[i] = 12345.0f;
  const Conv2d conv(kt, {c.cin, c.cout, c.kh, c.kw, c.sh, c.sw, c.ph, c.pw}, weight.data(), bias.data(), c.act, 0.1f);
  conv.run(in.view, out.view, threads);
  std::size_t bad = 0;
  for (std::size_t y = 0; y < ho; ++y)
    for (std::size_t x = 0; x < wo; ++x)
      for (std::size_t n = 0; n < c.cout; ++n) {
        const std::size_t o = (y * wo + x) * c.cout + n;
        const double got = out.view.pixel(y, x)[n];
        if (std::fabs(got - ref[o]) > 2e-6 * magnitude[o] + 1e-6) ++bad;
      }
  std::size_t touched_border = 0, interior = 0;
  for (std::size_t i = 0; i < out.storage.size(); ++i) touched_border += out.storage[i] != 12345.0f;
  interior = ho * wo * c.cout;
  INFO(conv_variant_for(kt, ho * wo).name, " cin=", c.cin, " cout=", c.cout, " h=", c.h, " w=", c.w, " k=", c.kh, "x", c.kw, " s=", c.sh,
       " p=", c.ph, " threads=", threads);
  CHECK(bad == 0);
  CHECK(touched_border == interior);
}

}  // namespace

TEST_CASE("conv2d matches the naive reference on odd shapes, every path") {
  std::uint32_t seed = 1;
  for (Isa isa : runnable_isas()) {
    const KernelTable& kt = kernel_table(isa);
    SUBCASE(std::string(isa_name(isa)).c_str()) {
      for (std::size_t cin : {1, 3, 5, 17, 33})
        for (std::size_t cout : {1, 5, 17, 33})
          for (std::size_t k : {1, 3, 5, 7})
            for (std::size_t s : {1, 2}) {
              const std::size_t p = k / 2;
              check_conv(kt, {cin, cout, 9, 11, k, k, s, s, p, p, Activation::leaky_relu}, 2, seed++);
            }
      // No padding, ReLU and no activation; 1D (height 1) as CNN-Laser uses it.
      check_conv(kt, {6, 64, 13, 21, 7, 7, 2, 2, 0, 0, Activation::relu}, 2, seed++);
      check_conv(kt, {8, 48, 7, 7, 3, 3, 1, 1, 1, 1, Activation::none}, 1, seed++);
      for (std::size_t cin : {1, 2, 5, 32})
        for (std::size_t s : {1, 2})
          check_conv(kt, {cin, 37, 1, 101, 1, 3, 1, s, 0, 1, Activation::relu}, 2, seed++);
      // Wider than one N panel and many M tiles.
      check_conv(kt, {16, 2 * kt.nr() + 3, 17, 19, 3, 3, 1, 1, 1, 1, Activation::leaky_relu}, 2, seed++);
    }
  }
}

TEST_CASE("conv2d results do not depend on the thread count") {
  for (Isa isa : runnable_isas()) {
    const KernelTable& kt = kernel_table(isa);
    const std::size_t cin = 8, cout = 40, h = 15, w = 17;
    const auto input = random_floats(h * w * cin, 7);
    const auto weight = random_floats(cout * cin * 9, 8);
    const auto bias = random_floats(cout, 9);
    const Conv2d conv(kt, {cin, cout, 3, 3, 1, 1, 1, 1}, weight.data(), bias.data(), Activation::leaky_relu, 0.1f);
    PaddedImage in(h, w, cin, 1, 1, &input);
    PaddedImage one(h, w, cout, 0, 0), two(h, w, cout, 0, 0), three(h, w, cout, 0, 0);
    conv.run(in.view, one.view, 1);
    conv.run(in.view, two.view, 2);
    conv.run(in.view, three.view, 3);
    INFO(isa_name(isa));
    CHECK(std::memcmp(one.storage.data(), two.storage.data(), one.storage.size() * 4) == 0);
    CHECK(std::memcmp(one.storage.data(), three.storage.data(), one.storage.size() * 4) == 0);
  }
}

TEST_CASE("conv variant choice wastes the fewest rows") {
#if defined(__aarch64__)
  const KernelTable& kt = kernel_table(Isa::neon64);  // 6x16 and 4x16
  CHECK(conv_variant_for(kt, 12).mr == 6);
  CHECK(conv_variant_for(kt, 14).mr == 4);
  CHECK(conv_variant_for(kt, 18).mr == 6);
  CHECK(conv_variant_for(kt, 64 * 208).mr == 4);
#else
  const KernelTable& kt = kernel_table(Isa::avx512);  // choosing needs no AVX-512 instruction
  CHECK(conv_variant_for(kt, 64 * 208).mr == 13);
  CHECK(conv_variant_for(kt, 4 * 13).mr == 13);
  CHECK(conv_variant_for(kt, 2 * 7).mr == 7);
  CHECK(conv_variant_for(kt, 24).mr == 12);
  CHECK(conv_variant_for(kernel_table(Isa::sse2), 14).mr == 4);
#endif
}

TEST_CASE("conv_output_size follows PyTorch's floor arithmetic") {
  CHECK(conv_output_size(416, 7, 2, 3) == 208);
  CHECK(conv_output_size(13, 3, 2, 1) == 7);
  CHECK(conv_output_size(3601, 3, 2, 1) == 1801);
  CHECK(conv_output_size(2, 5, 1, 1) == 0);
}

TEST_CASE("conv2d plan: element types a path cannot run, and views of another element type, are refused") {
  const Conv2dShape shape{4, 8, 3, 3, 1, 1, 1, 1};
  const std::vector<float> weight(8 * 4 * 9, 0.25f);
  for (Isa isa : runnable_isas()) {
    const KernelTable& path = kernel_table(isa);
    INFO(isa_name(isa));
    ConvPlan bf16_plan;
    bf16_plan.element = ElementType::bf16;
    if (!kernel_path_runs(path, ElementType::bf16))
      CHECK_THROWS_WITH_AS(Conv2d(path, shape, weight.data(), nullptr, Activation::none, 0.0f, bf16_plan),
                           doctest::Contains("Conv2d bf16: expected a CPU with AVX512_BF16"), std::invalid_argument);
    ConvPlan int8_plan;
    int8_plan.element = ElementType::int8;
    int8_plan.input = QuantParams::from_range(-1.0f, 1.0f);
    if (!kernel_path_runs(path, ElementType::int8)) {
      CHECK_THROWS_WITH_AS(Conv2d(path, shape, weight.data(), nullptr, Activation::none, 0.0f, int8_plan),
                           doctest::Contains("Conv2d int8: expected the avx512 or avx2 kernel path"), std::invalid_argument);
    } else {
      ConvPlan int8_winograd = int8_plan;
      int8_winograd.algorithm = ConvAlgorithm::winograd;
      CHECK_THROWS_WITH_AS(Conv2d(path, shape, weight.data(), nullptr, Activation::none, 0.0f, int8_winograd),
                           doctest::Contains("expected the direct algorithm, found winograd"), std::invalid_argument);
    }
    // An fp32 convolution handed a bf16 input, and a bf16 output: refused, naming the element types.
    const Conv2d conv(path, shape, weight.data(), nullptr, Activation::none);
    CHECK(conv.element() == ElementType::f32);
    CHECK(std::string(conv.algorithm_name()) == "direct");
    PaddedImage in(5, 5, 4, 1, 1), out(5, 5, 8, 0, 0);
    std::vector<std::uint16_t> bf16_storage(7 * 7 * 8, 0);
    const Bf16ImageView bf16_in{bf16_storage.data() + 7 * 4 + 4, 5, 5, 4, 7 * 4};
    CHECK_THROWS_WITH_AS(conv.run(TensorView(bf16_in), TensorView(out.view), 1),
                         doctest::Contains("Conv2d run: input: expected f32, found bf16"), std::invalid_argument);
    CHECK_THROWS_WITH_AS(conv.run(TensorView(in.view), TensorView(Bf16ImageView{bf16_storage.data(), 5, 5, 8, 40}), 1),
                         doctest::Contains("Conv2d run: output: expected f32, found bf16"), std::invalid_argument);
    CHECK_NOTHROW(conv.run(TensorView(in.view), TensorView(out.view), 1));
  }
}
