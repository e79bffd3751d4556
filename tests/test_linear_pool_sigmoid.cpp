// Linear (batch 1), average pooling (1D and 2D) and sigmoid against naive double references, on
// every kernel path this machine can run.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

#include "fusion/kernels/avg_pool.hpp"
#include "fusion/kernels/linear.hpp"
#include "kernels/kernel_registry.hpp"
#include "support/naive_reference.hpp"
#include "support/test_support.hpp"

using namespace fusion;
using namespace fusion::test;

TEST_CASE("linear matches the naive reference; results independent of threads") {
  std::uint32_t seed = 11;
  for (Isa isa : runnable_isas()) {
    const KernelTable& kt = kernel_table(isa);
    for (std::size_t out : {1, 3, 4, 5, 17, 111, 256})
      for (std::size_t in : {1, 3, 15, 16, 17, 33, 100, 513}) {
        const auto w = random_floats(out * in, seed++);
        const auto x = random_floats(in, seed++);
        const auto b = random_floats(out, seed++);
        for (Activation act : {Activation::none, Activation::relu}) {
          const Linear lin(kt, out, in, w.data(), b.data(), act);
          const auto ref = linear_reference(w, x, b, out, act);
          std::vector<float> y1(out), y2(out);
          lin.run(x.data(), y1.data(), 1);
          lin.run(x.data(), y2.data(), 2);
          std::size_t bad = 0;
          for (std::size_t r = 0; r < out; ++r) bad += std::fabs(y1[r] - ref[r]) > 1e-5 * std::sqrt(double(in)) + 1e-6;
          INFO(kt.of(ElementType::f32).linear.name, " out=", out, " in=", in);
          CHECK(bad == 0);
          CHECK(std::memcmp(y1.data(), y2.data(), out * 4) == 0);
        }
      }
  }
}

TEST_CASE("average pooling 1D and 2D matches the naive reference") {
  std::uint32_t seed = 300;
  for (Isa isa : runnable_isas()) {
    const KernelTable& kt = kernel_table(isa);
    struct Case { std::size_t h, w, c, kh, kw, sh, sw; };
    for (const Case& c : {Case{1, 1801, 32, 1, 2, 1, 2}, Case{1, 113, 128, 1, 2, 1, 2}, Case{1, 9, 5, 1, 3, 1, 2},
                          Case{7, 9, 17, 2, 2, 2, 2}, Case{8, 8, 33, 3, 3, 1, 1}, Case{5, 6, 1, 2, 3, 2, 3}}) {
      const auto input = random_floats(c.h * c.w * c.c, seed++);
      std::size_t ho = 0, wo = 0;
      const auto ref = avg_pool_reference(input, c.h, c.w, c.c, c.kh, c.kw, c.sh, c.sw, ho, wo);
      CHECK(ho == pool_output_size(c.h, c.kh, c.sh));
      CHECK(wo == pool_output_size(c.w, c.kw, c.sw));
      PaddedImage in(c.h, c.w, c.c, 0, 0, &input);
      PaddedImage out(ho, wo, c.c, 0, 1);
      avg_pool(kt, {c.kh, c.kw, c.sh, c.sw}, in.view, out.view);
      std::size_t bad = 0;
      for (std::size_t y = 0; y < ho; ++y)
        for (std::size_t x = 0; x < wo; ++x)
          for (std::size_t ch = 0; ch < c.c; ++ch) bad += std::fabs(out.view.pixel(y, x)[ch] - ref[(y * wo + x) * c.c + ch]) > 1e-6;
      INFO(kt.avg_pool.name, " ", c.h, "x", c.w, "x", c.c, " k=", c.kh, "x", c.kw);
      CHECK(bad == 0);
    }
  }
}

TEST_CASE("sigmoid matches the reference, tails and extremes included, every registered kernel") {
  for (const KernelEntry& e : kernel_registry()) {
    const auto* sigmoid_fn = std::get_if<SigmoidFn>(&e.fn);
    if (sigmoid_fn == nullptr || !e.runnable) continue;
    for (std::size_t n : {1, 3, 15, 16, 17, 111, 269}) {
      auto x = random_floats(n, std::uint32_t(n), -30.0f, 30.0f);
      x[0] = -100.0f;
      if (n > 1) x[1] = 100.0f;
      std::vector<float> y(n);
      (*sigmoid_fn)(x.data(), y.data(), n);
      std::size_t bad = 0;
      for (std::size_t i = 0; i < n; ++i) bad += !(std::fabs(y[i] - sigmoid_reference(x[i])) <= 2e-7);
      INFO(std::string(e.name), " n=", n);
      CHECK(bad == 0);
    }
  }
}
