// Ordinal classes and decoding (spec §6): bin centres, soft expectation, clamping, zero on an edge.
#include <doctest/doctest.h>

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
