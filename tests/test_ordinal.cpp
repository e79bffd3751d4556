// Ordinal classes and decoding (docs/spec.md §6): bin centres, soft expectation, clamping, zero on an edge.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "fusion/model/ordinal.hpp"
#include "fusion/model/weight_writer.hpp"

using namespace fusion;

TEST_CASE("classes and decoding follow the spec") {
  const ModelConfig c = paper_config(ModelKind::fusion);
  const OrdinalBins& t = c.translation;
  const OrdinalBins& r = c.rotation;
  CHECK(ordinal_class(t, 0.0) == 0);
  CHECK(ordinal_class(t, 0.015) == 1);
  CHECK(ordinal_class(t, 2.739) == 269);  // clamped (KITTI 01's largest step)
  CHECK(ordinal_class(t, -1.0) == 0);
  CHECK(ordinal_class(r, 0.0) == 56);     // zero rotation sits on the edge of bin 56
  CHECK(ordinal_class(r, -1e-9) == 55);

  // Logits of a frame whose class is 42: outputs k < 42 positive.
  std::vector<float> logits(t.classes - 1, -5.0f);
  for (std::size_t k = 0; k < 42; ++k) logits[k] = 5.0f;
  CHECK(hard_rank(logits) == 42);
  CHECK(decode_hard(t, logits) == doctest::Approx(0.425));
  std::vector<float> p(logits.size());
  for (std::size_t k = 0; k < p.size(); ++k) p[k] = logits[k] > 0 ? 1.0f : 0.0f;
  CHECK(decode_soft(t, p) == doctest::Approx(0.425));
  p[42] = 0.5f;  // half-way into the next bin
  CHECK(decode_soft(t, p) == doctest::Approx(0.430));
}

// The naive reference of flat-prior decoding: the class distribution from the ordinal outputs,
// weighted by 1 / prior, its mean.
double naive_flat_prior(const OrdinalBins& b, const std::vector<float>& p, const std::vector<double>& prior) {
  const std::size_t k = p.size() + 1;
  std::vector<double> w(k);
  for (std::size_t c = 0; c < k; ++c) {
    const double above = c == 0 ? 1.0 : p[c - 1], beyond = c + 1 < k ? p[c] : 0.0;
    w[c] = std::max(0.0, above - beyond) / prior[c];
  }
  double sum = 0.0, mean = 0.0;
  for (std::size_t c = 0; c < k; ++c) sum += w[c];
  for (std::size_t c = 0; c < k; ++c) mean += double(c) * w[c] / sum;
  return b.lo + (mean + 0.5) * b.width;
}

TEST_CASE("classes and decoding: flat-prior decoding is soft under a uniform prior, the prior divided out otherwise") {
  const OrdinalBins b{6, 0.0, 0.5};  // classes 0..5, centres 0.25 .. 2.75
  const std::vector<double> uniform(6, 1.0 / 6.0), inverse_uniform(6, 6.0);
  // Decreasing outputs: the class distribution's mean is the expected rank, so uniform = soft.
  const std::vector<float> p = {0.95f, 0.8f, 0.5f, 0.2f, 0.05f};
  CHECK(decode_flat_prior(b, p, inverse_uniform) == doctest::Approx(decode_soft(b, p)).epsilon(1e-12));
  // A prior that favours class 1 (what most training pairs had): dividing it out moves the value up.
  const std::vector<double> prior = {0.1, 0.5, 0.2, 0.1, 0.05, 0.05};
  std::vector<double> inverse(6);
  for (std::size_t c = 0; c < 6; ++c) inverse[c] = 1.0 / prior[c];
  const double flat = decode_flat_prior(b, p, inverse);
  CHECK(flat == doctest::Approx(naive_flat_prior(b, p, prior)).epsilon(1e-12));
  CHECK(flat > decode_soft(b, p));
  // Outputs out of ordinal order: the negative class masses are clipped, as in the reference.
  const std::vector<float> q = {0.9f, 0.3f, 0.6f, 0.1f, 0.2f};
  CHECK(decode_flat_prior(b, q, inverse) == doctest::Approx(naive_flat_prior(b, q, prior)).epsilon(1e-12));
  // A certain head gives its class centre whatever the prior.
  const std::vector<float> certain = {1.0f, 1.0f, 0.0f, 0.0f, 0.0f};
  CHECK(decode_flat_prior(b, certain, inverse) == doctest::Approx(1.25));
  // The wrong prior length, or NaN outputs: NaN (the Odometer flags non_finite_output).
  CHECK(std::isnan(decode_flat_prior(b, p, std::vector<double>(5, 1.0))));
  const std::vector<float> broken = {0.9f, std::nanf(""), 0.5f, 0.2f, 0.1f};
  CHECK(std::isnan(decode_flat_prior(b, broken, inverse)));
}
