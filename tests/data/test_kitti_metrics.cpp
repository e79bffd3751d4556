// KITTI metrics (docs/spec.md §8) on trajectories whose answer is known: a perfect estimate, a uniform
// 1 % scale error on a straight line (t_rel = 1 %), a constant heading bias, segment selection, and
// the planar oracle recovering a planar ground truth exactly.
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "fusion/data/kitti_metrics.hpp"
#include "fusion/odometer/planar_motion.hpp"

using namespace fusion;

namespace {
std::vector<Pose> straight_line(std::size_t n, double step) {
  std::vector<Pose> p;
  for (std::size_t i = 0; i < n; ++i) p.push_back(planar_pose(0.0, 0.0, 0.0, double(i) * step));
  return p;
}
}  // namespace

TEST_CASE("data/kitti metrics: perfect, scaled and rotated estimates") {
  const auto gt = straight_line(1000, 1.0);  // 999 m
  const auto perfect = kitti_segment_errors(gt, gt);
  CHECK(mean_drift(perfect).t_rel == doctest::Approx(0.0));
  // Segments: first frames 0, 10, ...; each length L needs a frame with d > d[first] + L.
  std::size_t expected = 0;
  for (std::size_t f = 0; f < 1000; f += 10)
    for (double len = 100; len <= 800; len += 100) expected += (double(f) + len + 1.0 <= 999.0) ? 1 : 0;
  CHECK(perfect.size() == expected);

  auto scaled = straight_line(1000, 1.01);
  CHECK(mean_drift(kitti_segment_errors(gt, scaled)).t_rel == doctest::Approx(1.0).epsilon(0.02));

  // A constant heading change of 0.01 deg per frame where the truth goes straight.
  std::vector<PlanarMotion> motions(999, PlanarMotion{1.0, 0.01 * 3.14159265358979323846 / 180.0});
  const auto curved = integrate_motions(motions);
  const DriftScore d = mean_drift(kitti_segment_errors(gt, curved));
  CHECK(d.r_rel == doctest::Approx(1.0).epsilon(0.05));  // 0.01 deg per m = 1 deg / 100 m
  const FrameErrors fe = per_frame_errors(gt, curved);
  CHECK(fe.sigma_r == doctest::Approx(0.01).epsilon(1e-6));
  CHECK(fe.sigma_t == doctest::Approx(0.0).epsilon(1e-9));
  CHECK_THROWS_AS(kitti_segment_errors(gt, std::vector<Pose>(3)), std::invalid_argument);
}

TEST_CASE("data/kitti metrics: the planar oracle of a planar trajectory is exact") {
  std::vector<PlanarMotion> motions;
  for (int i = 0; i < 1500; ++i) motions.push_back({0.8 + 0.3 * std::sin(i * 0.01), 0.02 * std::sin(i * 0.003)});
  const auto gt = integrate_motions(motions);
  const auto oracle = planar_oracle(gt);
  REQUIRE(oracle.size() == gt.size());
  const DriftScore d = mean_drift(kitti_segment_errors(gt, oracle));
  CHECK(d.segments > 0);
  CHECK(d.t_rel < 1e-6);
  CHECK(d.r_rel < 1e-6);
  const DriftScore p = mean_drift(kitti_segment_errors(planar_projection(gt), oracle));
  CHECK(p.t_rel < 1e-6);
}
