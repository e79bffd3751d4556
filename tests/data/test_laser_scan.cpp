// Laser pre-processing (docs/spec.md §3): ring recovery on synthetic laser-by-laser scans (both sweep
// directions, points missing, a partial first ring as in KITTI), the layer choice, the binning
// against a naive reference, the dropped points and degenerate scans. With FUSION_KITTI_SAMPLES set
// to a folder holding KITTI's 0000000000.bin, also the figures on that real scan.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <random>
#include <vector>

#include "data/data_test_support.hpp"
#include "fusion/data/kitti_files.hpp"
#include "fusion/odometer/laser_scan.hpp"

using namespace fusion;
using fusion::test::ScanSpec;
using fusion::test::synthetic_scan;

namespace {

// The naive reference: the points of one ring (known by construction), each bin's mean range by a
// full search of the bins, in long double.
std::vector<float> naive_bins(const std::vector<float>& pts, const std::vector<int>& ring_of, int ring) {
  std::vector<long double> sum(kLaserBins, 0.0L);
  std::vector<int> count(kLaserBins, 0);
  const long double pi = 3.14159265358979323846264338327950288L;
  for (std::size_t i = 0; i < ring_of.size(); ++i) {
    if (ring_of[i] != ring) continue;
    const long double x = pts[4 * i], y = pts[4 * i + 1];
    long double az = std::atan2(y, x) * 180.0L / pi;
    if (az < 0) az += 360.0L;
    for (std::size_t b = 0; b < kLaserBins; ++b)
      if (std::fabs(az * 10.0L - (long double)b) <= 0.5L) {
        sum[b] += std::sqrt(x * x + y * y);
        ++count[b];
        break;
      }
  }
  std::vector<float> out(kLaserBins, 0.0f);
  for (std::size_t b = 0; b < kLaserBins; ++b)
    if (count[b]) out[b] = static_cast<float>(sum[b] / count[b]);
  return out;
}

void check_bins_equal(const std::vector<float>& got, const std::vector<float>& want) {
  REQUIRE(got.size() == want.size());
  std::size_t mismatches = 0;
  for (std::size_t b = 0; b < got.size(); ++b)
    if (std::fabs(got[b] - want[b]) > 1e-5f * std::max(1.0f, want[b])) ++mismatches;
  CHECK(mismatches == 0);
}

}  // namespace

TEST_CASE("data/laser: rings from wrap-arounds, layer nearest 0 deg, bins against the naive reference") {
  for (int direction : {1, -1}) {
    for (double missing : {0.0, 0.3}) {
      CAPTURE(direction);
      CAPTURE(missing);
      ScanSpec s;
      s.direction = direction;
      s.start_deg = direction > 0 ? -180.0 : 180.0;
      s.missing = missing;
      s.seed = 7;
      std::vector<int> ring_of;
      const std::vector<float> pts = synthetic_scan(s, &ring_of);
      const LaserVector v = preprocess_scan(pts);
      CHECK(v.stats.points_read == ring_of.size());
      CHECK(v.stats.points_dropped == 0);
      CHECK(v.stats.sweep_direction == direction);
      REQUIRE(v.stats.rings.size() == s.elevations_deg.size());
      for (std::size_t r = 0; r < s.elevations_deg.size(); ++r)
        CHECK(v.stats.rings[r].median_elevation_deg == doctest::Approx(s.elevations_deg[r]).epsilon(1e-6));
      CHECK(v.stats.layer == 4);  // -0.5 deg
      CHECK(v.stats.layer_auto);
      check_bins_equal(v.ranges, naive_bins(pts, ring_of, 4));
      std::size_t filled = 0;
      for (float r : v.ranges) filled += r > 0;
      CHECK(v.stats.bins_filled == filled);

      const LaserVector v2 = preprocess_scan(pts, LaserOptions{1});
      CHECK(v2.stats.layer == 1);
      CHECK_FALSE(v2.stats.layer_auto);
      CHECK(v2.stats.layer_median_elevation_deg == doctest::Approx(-6.0).epsilon(1e-6));
      check_bins_equal(v2.ranges, naive_bins(pts, ring_of, 1));
    }
  }
}

TEST_CASE("data/laser: a scan that starts mid-sweep, and rings with large gaps") {
  // KITTI's first ring starts near the front (about +9 deg) and the last ends early: every ring of
  // this scan starts at -180 except that the first point of the scan is at +10.
  ScanSpec s;
  s.per_ring = 1800;
  std::vector<int> ring_of;
  std::vector<float> pts = synthetic_scan(s, &ring_of);
  const std::size_t skip = 950;  // drop ring 0's points below +10 deg
  pts.erase(pts.begin(), pts.begin() + 4 * skip);
  ring_of.erase(ring_of.begin(), ring_of.begin() + skip);
  // Ring 3 loses [-180, -60) and [60, 180): the wrap into ring 4 spans 240 deg less than a full turn.
  std::vector<float> kept;
  std::vector<int> kept_ring;
  for (std::size_t i = 0; i < ring_of.size(); ++i) {
    const double az = std::atan2(pts[4 * i + 1], pts[4 * i]) * 180.0 / 3.14159265358979323846;
    if (ring_of[i] == 3 && std::fabs(az) > 60.0) continue;
    kept.insert(kept.end(), pts.begin() + 4 * i, pts.begin() + 4 * i + 4);
    kept_ring.push_back(ring_of[i]);
  }
  const LaserVector v = preprocess_scan(kept);
  REQUIRE(v.stats.rings.size() == s.elevations_deg.size());
  CHECK(v.stats.rings[0].points == s.per_ring - skip);
  CHECK(v.stats.rings[3].min_azimuth_deg > -60.5);
  CHECK(v.stats.rings[3].max_azimuth_deg < 60.5);
  CHECK(v.stats.layer == 4);
  check_bins_equal(preprocess_scan(kept, LaserOptions{3}).ranges, naive_bins(kept, kept_ring, 3));
}

TEST_CASE("data/laser: sweeps that overshoot the seam do not make extra rings") {
  // Each ring starts just before the seam (+179.97) and ends just past it (-179.91), so consecutive
  // points cross the seam back and forth at every ring boundary (as `fusion sim` writes them).
  for (int direction : {1, -1}) {
    CAPTURE(direction);
    ScanSpec s;
    s.direction = direction;
    s.start_deg = direction * -180.12;
    s.sweep_deg = 360.3;
    s.per_ring = 2000;
    const LaserVector v = preprocess_scan(synthetic_scan(s));
    REQUIRE(v.stats.rings.size() == s.elevations_deg.size());
    for (const RingInfo& r : v.stats.rings) CHECK(std::abs(int(r.points) - int(s.per_ring)) <= 1);
    CHECK(v.stats.layer == 4);
  }
}

TEST_CASE("data/laser: cropped scans (no ring turns a full circle) give their rings, flagged") {
  // A camera-field-of-view crop (KITTI's object benchmark keeps about +-40 deg ahead): each laser
  // sweeps the crop and the next starts again at its first azimuth. Ahead (+-45), behind across the
  // seam (135 .. 225), narrow (+-10), both sweep directions, with points missing.
  struct Crop { double start, sweep; };
  for (const Crop c : {Crop{-45.0, 90.0}, Crop{135.0, 90.0}, Crop{-10.0, 20.0}, Crop{-100.0, 250.0}})
    for (int direction : {1, -1})
      for (double missing : {0.0, 0.3}) {
        CAPTURE(c.start);
        CAPTURE(direction);
        CAPTURE(missing);
        ScanSpec s;
        s.direction = direction;
        s.start_deg = direction > 0 ? c.start : c.start + c.sweep;
        s.sweep_deg = c.sweep;
        s.per_ring = std::size_t(c.sweep * 10);
        s.missing = missing;
        std::vector<int> ring_of;
        const std::vector<float> pts = synthetic_scan(s, &ring_of);
        const LaserVector v = preprocess_scan(pts);
        CHECK(v.stats.cropped);
        CHECK_FALSE(v.stats.mixed_lasers);
        CHECK(v.stats.coverage_deg == doctest::Approx(c.sweep).epsilon(0.02));
        REQUIRE(v.stats.rings.size() == s.elevations_deg.size());
        for (std::size_t r = 0; r < s.elevations_deg.size(); ++r)
          CHECK(v.stats.rings[r].median_elevation_deg == doctest::Approx(s.elevations_deg[r]).epsilon(1e-6));
        CHECK(v.stats.layer == 4);
        CHECK(v.stats.layer_elevation_spread_deg < 1e-6);
        check_bins_equal(v.ranges, naive_bins(pts, ring_of, 4));
        // bins filled ~ a full scan's share of the covered azimuth (same point density)
        ScanSpec full_turn = s;
        full_turn.start_deg = direction > 0 ? -180.0 : 180.0;
        full_turn.sweep_deg = 360.0;
        full_turn.per_ring = 3600;
        const double full_bins = double(preprocess_scan(synthetic_scan(full_turn)).stats.bins_filled);
        CHECK(double(v.stats.bins_filled) == doctest::Approx(full_bins * c.sweep / 360.0).epsilon(missing > 0 ? 0.1 : 0.03));
      }
  // A full scan is not cropped, and reports a full turn.
  const LaserVector full = preprocess_scan(synthetic_scan(ScanSpec{}));
  CHECK_FALSE(full.stats.cropped);
  CHECK(full.stats.coverage_deg > 355.0);
}

TEST_CASE("data/laser: a one-laser scan is one ring, never judged cropped; two lasers are") {
  // The horizontal laser alone on an open highway: nothing within range behind the car, so the
  // ring runs from -142.5 to +142.5 deg (285 deg, as the simulator's 1-ring scans at 2 m/frame).
  for (int direction : {1, -1}) {
    CAPTURE(direction);
    ScanSpec s;
    s.elevations_deg = {0.0};
    s.direction = direction;
    s.sweep_deg = 285.0;
    s.start_deg = direction > 0 ? -142.5 : 142.5;
    s.per_ring = 2850;
    std::vector<int> ring_of;
    const std::vector<float> open_road = synthetic_scan(s, &ring_of);
    const LaserVector v = preprocess_scan(open_road);
    CHECK_FALSE(v.stats.cropped);
    CHECK(v.stats.coverage_deg == doctest::Approx(285.0).epsilon(0.01));
    REQUIRE(v.stats.rings.size() == 1);
    check_bins_equal(v.ranges, naive_bins(open_road, ring_of, 0));
    // The same laser's points within +-45 deg: one laser cannot tell a crop from open space, so it
    // is not flagged, and the coverage says 90 deg.
    s.sweep_deg = 90.0;
    s.start_deg = direction > 0 ? -45.0 : 45.0;
    s.per_ring = 900;
    const LaserVector crop = preprocess_scan(synthetic_scan(s));
    CHECK_FALSE(crop.stats.cropped);
    CHECK(crop.stats.coverage_deg == doctest::Approx(90.0).epsilon(0.02));
    CHECK(crop.stats.rings.size() == 1);
    // A few returns with gaps wider than 180 deg between them (one car ahead-left, a sign behind-right):
    // still one laser's ring, judged by the cells it hit, not split at the gaps.
    std::vector<float> sparse;
    for (double az : {30.0, 31.0, 32.0, 250.0, 251.0})
      for (int j = 0; j < 5; ++j) {
        const double a = (az + 0.1 * j) * 3.14159265358979323846 / 180.0;
        sparse.insert(sparse.end(), {float(20 * std::cos(a)), float(20 * std::sin(a)), 0.0f, 0.0f});
      }
    const LaserVector few = preprocess_scan(sparse);
    REQUIRE(few.stats.rings.size() == 1);
    CHECK(few.stats.rings[0].points == 25);
    CHECK_FALSE(few.stats.cropped);
    CHECK(few.stats.coverage_deg == doctest::Approx(142.4).epsilon(0.01));  // 217.6 deg empty: 32.4 .. 250
    CHECK(few.stats.bins_filled == 25);
    // With a second laser (the ground all round), a ring of 285 deg at most is a crop.
    s.elevations_deg = {-12.0, 0.0};
    s.sweep_deg = 285.0;
    s.start_deg = direction > 0 ? -142.5 : 142.5;
    s.per_ring = 2850;
    CHECK(preprocess_scan(synthetic_scan(s)).stats.cropped);
  }
}

TEST_CASE("data/laser: a scan whose rings cannot be recovered is refused, not binned as one layer") {
  // Lasers over 26 deg of elevation like an HDL-64E's. Points not stored laser by laser (shuffled):
  // "rings" holding every laser.
  ScanSpec wide;
  wide.elevations_deg = {-24, -18, -12, -6, 0, 2};
  wide.per_ring = 3000;
  std::vector<float> pts = synthetic_scan(wide);
  std::vector<std::size_t> order(pts.size() / 4);
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::mt19937 rng(3);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<float> shuffled;
  for (std::size_t i : order) shuffled.insert(shuffled.end(), pts.begin() + 4 * i, pts.begin() + 4 * i + 4);
  // Lasers interleaved point by point (every laser's k-th point, then the k+1-th: a wrong reader).
  const std::vector<float>& by_laser = pts;
  std::vector<float> interleaved;
  for (std::size_t k = 0; k < wide.per_ring; ++k)
    for (std::size_t r = 0; r < wide.elevations_deg.size(); ++r) {
      const std::size_t i = r * wide.per_ring + k;
      interleaved.insert(interleaved.end(), by_laser.begin() + 4 * i, by_laser.begin() + 4 * i + 4);
    }
  for (const auto* scan : {&shuffled, &interleaved}) {
    const LaserVector v = preprocess_scan(*scan);
    CHECK(v.stats.mixed_lasers);
    CHECK(v.stats.layer_elevation_spread_deg > kMaxLayerElevationSpreadDeg);
    CHECK(v.stats.bins_filled == 0);
    for (float r : v.ranges) REQUIRE(r == 0.0f);
    LaserPreprocessor pre(scan->size() / 4 + 1, scan->size() / 4 + 1);
    std::vector<float> out(kLaserBins, 1.0f);
    CHECK(pre.run(*scan, out) == LaserPreprocessor::Result::mixed_lasers);
  }
}

TEST_CASE("data/laser: bin edges and the 3600 / 0 seam") {
  CHECK(laser_bin(0.0) == 0);
  CHECK(laser_bin(0.04) == 0);
  CHECK(laser_bin(0.06) == 1);
  CHECK(laser_bin(359.94) == 3599);
  CHECK(laser_bin(359.96) == 3600);
  CHECK(laser_bin(-0.01) == 3600);  // -0.01 deg = 359.99 deg
  CHECK(laser_bin(-180.0) == 1800);
  CHECK(laser_bin(180.0) == 1800);
  CHECK(laser_bin(-1e-300) == 0);   // rounds to 360.0, brought back to 0
  CHECK(laser_bin(720.07) == 1);
  // Two points in one bin average; points behind (azimuth 180) land in bin 1800.
  const std::vector<float> pts = {10, 0, 0, 1, 12, 0.0001f, 0, 1, -5, 0, 0, 1};
  const LaserVector v = preprocess_scan(pts);
  CHECK(v.ranges[0] == doctest::Approx(11.0));
  CHECK(v.ranges[1800] == doctest::Approx(5.0));
  CHECK(v.stats.bins_filled == 2);
}

TEST_CASE("data/laser: dropped points, empty scans, absent layers, odd input") {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  SUBCASE("empty") {
    const LaserVector v = preprocess_scan({});
    CHECK(v.ranges.size() == kLaserBins);
    CHECK(v.stats.points_read == 0);
    CHECK(v.stats.rings.empty());
    CHECK(v.stats.layer == -1);
    CHECK(v.stats.bins_filled == 0);
  }
  SUBCASE("only unusable points") {
    const std::vector<float> pts = {0, 0, 0, 0, nan, 1, 1, 1, 1, inf, 1, 1, 0, 0, 5, 1, 1, 1, 1, nan};
    const LaserVector v = preprocess_scan(pts);
    CHECK(v.stats.points_read == 5);
    CHECK(v.stats.dropped_non_finite == 3);
    CHECK(v.stats.dropped_at_origin == 2);  // (0, 0, 0) and (0, 0, 5): no azimuth
    CHECK(v.stats.points_dropped == 5);
    CHECK(v.stats.layer == -1);
    for (float r : v.ranges) CHECK(r == 0.0f);
  }
  SUBCASE("dropped points do not split rings and do not count") {
    ScanSpec s;
    std::vector<int> ring_of;
    std::vector<float> pts = synthetic_scan(s, &ring_of);
    const LaserVector clean = preprocess_scan(pts);
    for (std::size_t i = 5; i < ring_of.size(); i += 97) pts[4 * i + (i % 4)] = i % 2 ? nan : -inf;
    const LaserVector v = preprocess_scan(pts);
    CHECK(v.stats.dropped_non_finite == (ring_of.size() - 5 + 96) / 97);
    CHECK(v.stats.rings.size() == clean.stats.rings.size());
    CHECK(v.stats.layer == clean.stats.layer);
  }
  SUBCASE("a single ring, a single point, a partial point") {
    ScanSpec s;
    s.elevations_deg = {12.0};
    const LaserVector one = preprocess_scan(synthetic_scan(s));
    CHECK(one.stats.rings.size() == 1);
    CHECK(one.stats.layer == 0);
    CHECK(preprocess_scan(synthetic_scan(s), LaserOptions{1}).stats.layer == -1);  // ring 1 absent
    const std::vector<float> p = {3, 4, 1, 0, 9, 9};  // 1.5 points: the trailing half is ignored
    const LaserVector v = preprocess_scan(p);
    CHECK(v.stats.points_read == 1);
    CHECK(v.stats.rings.size() == 1);
    CHECK(v.stats.sweep_direction == 0);
    CHECK(v.ranges[laser_bin(std::atan2(4.0, 3.0) * 180.0 / 3.14159265358979323846)] == doctest::Approx(5.0));
  }
  SUBCASE("a shuffled scan still gives a result") {
    ScanSpec s;
    std::vector<float> pts = synthetic_scan(s);
    std::mt19937 rng(3);
    const std::size_t n = pts.size() / 4;
    for (std::size_t i = n - 1; i > 0; --i) {
      const std::size_t j = rng() % (i + 1);
      for (int c = 0; c < 4; ++c) std::swap(pts[4 * i + c], pts[4 * j + c]);
    }
    const LaserVector v = preprocess_scan(pts);
    CHECK(v.stats.rings.size() > 50);  // not laser by laser: many small "rings"
    CHECK(v.stats.layer >= 0);
  }
  SUBCASE("huge and tiny coordinates") {
    const std::vector<float> pts = {3e38f, 3e38f, 0, 0, 1e-30f, 1e-30f, 0, 0, -3e38f, 1, 3e38f, 0};
    const LaserVector v = preprocess_scan(pts);
    CHECK(v.stats.dropped_non_finite == 1);  // hypot(3e38, 3e38) is beyond float32
    CHECK(v.stats.dropped_out_of_range == 2);  // 1.4e-30 m inside the vehicle, 3e38 m beyond the sensor
    CHECK(v.stats.points_dropped == 3);
    for (float r : v.ranges) CHECK(std::isfinite(r));
  }
  SUBCASE("returns no Velodyne delivers: one glitched return, a scan in millimetres, the vehicle's own body") {
    ScanSpec s;
    std::vector<int> ring_of;
    std::vector<float> pts = synthetic_scan(s, &ring_of);
    const LaserVector clean = preprocess_scan(pts);
    REQUIRE(clean.stats.dropped_out_of_range == 0);
    // One return of the layer moved to 1e6 times its range: dropped, its bin empty, the rest unchanged.
    std::size_t glitch = 0;
    while (ring_of[glitch] != clean.stats.layer) ++glitch;
    glitch += 40;
    const std::size_t bin = laser_bin(std::atan2(pts[4 * glitch + 1], pts[4 * glitch]) * 180.0 / 3.14159265358979323846);
    std::vector<float> glitched = pts;
    for (int c = 0; c < 3; ++c) glitched[4 * glitch + c] *= 1e6f;
    const LaserVector g = preprocess_scan(glitched);
    CHECK(g.stats.dropped_out_of_range == 1);
    CHECK(g.stats.layer == clean.stats.layer);
    std::size_t differing = 0;
    for (std::size_t b = 0; b < kLaserBins; ++b)
      if (g.ranges[b] != clean.ranges[b]) {
        ++differing;
        CHECK(b == bin);
        CHECK(g.ranges[b] < 120.0f);
      }
    CHECK(differing <= 1);
    // Every coordinate in millimetres: every return beyond 120 m, nothing binned.
    std::vector<float> mm = pts;
    for (std::size_t i = 0; i < mm.size(); i += 4)
      for (int c = 0; c < 3; ++c) mm[i + c] *= 1000.0f;
    const LaserVector m = preprocess_scan(mm);
    CHECK(m.stats.dropped_out_of_range == pts.size() / 4);
    CHECK(m.stats.bins_filled == 0);
    // Returns within min_range_m (the car's own roof rack): dropped; a smaller min_range_m keeps them.
    std::vector<float> body = pts;
    for (std::size_t i = 0; i < body.size(); i += 4 * 50)
      for (int c = 0; c < 3; ++c) body[i + c] *= 0.5f / std::hypot(pts[i], pts[i + 1]);
    const std::size_t moved = (body.size() / 4 + 49) / 50;
    CHECK(preprocess_scan(body).stats.dropped_out_of_range == moved);
    LaserOptions close;
    close.min_range_m = 0.1;
    CHECK(preprocess_scan(body, close).stats.dropped_out_of_range == 0);
  }
}

TEST_CASE("data/laser: the real KITTI scan (FUSION_KITTI_SAMPLES)") {
  const char* dir = std::getenv("FUSION_KITTI_SAMPLES");
  if (!dir) {
    MESSAGE("FUSION_KITTI_SAMPLES not set: skipped");
    return;
  }
  const std::string path = std::string(dir) + "/0000000000.bin";
  if (!std::filesystem::exists(path)) {
    MESSAGE("no " << path << ": skipped");
    return;
  }
  const PointCloud cloud = read_velodyne_bin(path);
  const LaserVector v = preprocess_scan(cloud.xyzr);
  MESSAGE("points " << v.stats.points_read << ", rings " << v.stats.rings.size() << ", layer " << v.stats.layer
                    << " at " << v.stats.layer_median_elevation_deg << " deg, bins filled " << v.stats.bins_filled);
  // An HDL-64E scan: 64 lasers (65 pieces: the scan starts and ends mid-sweep), about 114k points.
  CHECK(v.stats.points_read > 100000);
  CHECK(v.stats.sweep_direction == 1);
  CHECK(v.stats.rings.size() >= 64);
  CHECK(v.stats.rings.size() <= 66);
  CHECK(std::fabs(v.stats.layer_median_elevation_deg) < 0.5);
  CHECK(v.stats.bins_filled > 1500);
}

TEST_CASE("data/laser: LaserPreprocessor reuses its buffers and matches preprocess_scan; refuses what it cannot hold") {
  fusion::LaserPreprocessor pre(200000, 128);
  std::vector<float> ranges(fusion::kLaserBins);
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    ScanSpec spec;
    spec.seed = seed;
    spec.missing = 0.1 * seed;
    const std::vector<float> pts = synthetic_scan(spec);
    const fusion::LaserVector want = fusion::preprocess_scan(pts);
    REQUIRE(pre.run(pts, ranges) == fusion::LaserPreprocessor::Result::ok);
    CHECK(ranges == want.ranges);
    CHECK(pre.stats().layer == want.stats.layer);
    CHECK(pre.stats().bins_filled == want.stats.bins_filled);
    CHECK(pre.stats().rings.size() == want.stats.rings.size());
  }
  ScanSpec spec;
  spec.seed = 9;
  const std::vector<float> pts = synthetic_scan(spec);
  fusion::LaserPreprocessor small(pts.size() / 4 - 1);
  CHECK(small.run(pts, ranges) == fusion::LaserPreprocessor::Result::too_many_points);
  for (float r : ranges) REQUIRE(r == 0.0f);
  CHECK(small.stats().layer == -1);
  fusion::LaserPreprocessor one_ring(pts.size(), 1);
  REQUIRE(fusion::preprocess_scan(pts).stats.rings.size() == spec.elevations_deg.size());
  CHECK(one_ring.run(pts, ranges) == fusion::LaserPreprocessor::Result::too_many_rings);
  std::vector<float> short_out(100);
  CHECK(pre.run(pts, short_out) == fusion::LaserPreprocessor::Result::wrong_output_size);
}

namespace {

// Three lasers (-1.4°, +0.2°, +1.6°) 1.73 m above a road, over four sectors of azimuth:
//   [0°, 90°)     a wall 30 m away (every ring stops on it): kept
//   [90°, 180°]   a bank rising 2.5 % from 10 m, which the ring above passes over: terrain
//   [-180°, -90°) a bank rising 6 % from 10 m, which the ring above hits far beyond: terrain
//   [-90°, 0°)    a wall 90 m away behind a flat road that the ring below hits at 71 m: kept
// with 2° without returns at each boundary.
// Points are stored laser by laser, azimuth increasing. ring_of: 0 below, 1 layer, 2 above;
// sector_of: 0..3 as listed.
struct TerrainScene {
  std::vector<float> points;
  std::vector<int> ring_of, sector_of;
};

TerrainScene terrain_scene() {
  const double height = 1.73, pi = 3.14159265358979323846;
  const double elevations[3] = {-1.4, 0.2, 1.6};
  TerrainScene s;
  const int columns = 2000;
  for (int ring = 0; ring < 3; ++ring) {
    const double t = std::tan(elevations[ring] * pi / 180.0);
    for (int k = 0; k < columns; ++k) {
      const double az = -180.0 + (k + 0.5) * 360.0 / columns;
      // 2° without returns at each sector boundary: the terrain test searches 0.5° around.
      if (std::fabs(std::remainder(az, 90.0)) < 1.0) continue;
      int sector = az >= 0.0 ? (az < 90.0 ? 0 : 1) : (az < -90.0 ? 2 : 3);
      double r = 0.0;  // horizontal range of the hit; 0: no return
      if (sector == 0) {
        r = 30.0;
      } else if (sector == 1 || sector == 2) {
        const double grade = sector == 1 ? 0.025 : 0.06;  // ground z = -height + grade (r - 10)
        if (t < grade) r = (-height - 10.0 * grade) / (t - grade);
      } else {
        const double road = t < 0.0 ? -height / t : 1e9;
        r = std::min(road, 90.0);
      }
      if (r <= 0.0 || r > 120.0) continue;
      const double a = az * pi / 180.0;
      s.points.insert(s.points.end(), {float(r * std::cos(a)), float(r * std::sin(a)), float(r * t), 0.5f});
      s.ring_of.push_back(ring);
      s.sector_of.push_back(sector);
    }
  }
  return s;
}

}  // namespace

TEST_CASE("data/laser: the terrain-free layer drops the returns the rings beside it show to be terrain") {
  const TerrainScene scene = terrain_scene();
  const LaserVector v = preprocess_scan(scene.points);
  REQUIRE(v.stats.rings.size() == 3);
  REQUIRE(v.stats.layer == 1);
  // The layer itself is untouched: every sector's returns, as the naive reference bins them.
  check_bins_equal(v.ranges, naive_bins(scene.points, scene.ring_of, 1));
  // The terrain-free layer: the walls' returns only (the banks' layer points moved to ring -1).
  std::vector<int> walls_only = scene.ring_of;
  std::size_t bank_points = 0;
  for (std::size_t i = 0; i < walls_only.size(); ++i)
    if (walls_only[i] == 1 && (scene.sector_of[i] == 1 || scene.sector_of[i] == 2)) walls_only[i] = -1, ++bank_points;
  REQUIRE(bank_points > 500);
  check_bins_equal(v.terrain_free, naive_bins(scene.points, walls_only, 1));
  CHECK(v.stats.terrain_points == bank_points);
  std::size_t filled = 0;
  for (float r : v.terrain_free) filled += r > 0.0f ? 1 : 0;
  CHECK(v.stats.terrain_free_bins == filled);
  CHECK(filled > 0);

  // The same through a LaserPreprocessor reused, and nothing written when no output is asked for.
  LaserPreprocessor pre(scene.points.size() / 4, 8);
  std::vector<float> ranges(kLaserBins), terrain_free(kLaserBins, -1.0f);
  REQUIRE(pre.run(scene.points, ranges, LaserOptions{}, terrain_free) == LaserPreprocessor::Result::ok);
  CHECK(ranges == v.ranges);
  CHECK(terrain_free == v.terrain_free);
  REQUIRE(pre.run(scene.points, ranges) == LaserPreprocessor::Result::ok);
  CHECK(pre.stats().terrain_points == 0);

  // One laser (the layer alone): nothing tells terrain, so the terrain-free layer is the layer.
  std::vector<float> layer_only;
  for (std::size_t i = 0; i < scene.ring_of.size(); ++i)
    if (scene.ring_of[i] == 1) layer_only.insert(layer_only.end(), scene.points.begin() + 4 * i, scene.points.begin() + 4 * i + 4);
  const LaserVector one = preprocess_scan(layer_only);
  CHECK(one.terrain_free == one.ranges);
  CHECK(one.stats.terrain_points == 0);

  // Without the ring above nothing is terrain: the far wall's returns would look like a bank.
  std::vector<float> no_above;
  for (std::size_t i = 0; i < scene.ring_of.size(); ++i)
    if (scene.ring_of[i] != 2) no_above.insert(no_above.end(), scene.points.begin() + 4 * i, scene.points.begin() + 4 * i + 4);
  const LaserVector two = preprocess_scan(no_above);
  REQUIRE(two.stats.layer == 1);
  CHECK(two.stats.terrain_points == 0);
  CHECK(two.terrain_free == two.ranges);
}
