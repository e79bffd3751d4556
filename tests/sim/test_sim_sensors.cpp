// Simulator sensors: the laser's ring subset, its point order (rings recoverable from azimuth
// wrap-arounds, as in KITTI), its ranges and heights against known geometry, and the camera's
// projection and depth against the written calibration (P2), on small hand-built worlds.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "fusion/odometer/laser_scan.hpp"
#include "fusion/sim/sensors.hpp"
#include "fusion/sim/trajectory.hpp"
#include "fusion/sim/world.hpp"

using namespace fusion::sim;

namespace {

// The vehicle standing still at the origin of W (camera 0 at height 0, ground at -1.65).
Trajectory standing_still(std::size_t frames = 2) {
  Trajectory t;
  t.poses.assign(frames, Eigen::Isometry3d::Identity());
  return t;
}

// Ring index of every point recovered as a reader would: a new ring at each wrap-around
// (azimuth dropping by more than 180°).
std::vector<int> rings_from_wraps(const std::vector<LaserPoint>& pts) {
  std::vector<int> ring(pts.size(), 0);
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const double a0 = std::atan2(pts[i - 1].y, pts[i - 1].x), a1 = std::atan2(pts[i].y, pts[i].x);
    ring[i] = ring[i - 1] + (a1 - a0 < -3.14159265358979 ? 1 : 0);
  }
  return ring;
}

}  // namespace

TEST_CASE("sim: --rings keeps evenly spaced lasers including the one nearest 0 degrees") {
  auto sub16 = LaserModel::ring_subset(16, 6);
  REQUIRE(sub16.size() == 16);
  for (std::size_t k = 0; k < 16; ++k) CHECK(sub16[k] == 2 + 4 * k);
  CHECK(LaserModel::ring_subset(1, 6) == std::vector<std::uint32_t>{6});
  CHECK(LaserModel::ring_subset(64, 6).size() == 64);
  for (std::size_t n : {2, 3, 10, 17, 33, 63}) {
    const auto sub = LaserModel::ring_subset(n, 6);
    CHECK(sub.size() == n);
    CHECK(std::find(sub.begin(), sub.end(), 6u) != sub.end());
    for (std::size_t k = 1; k < sub.size(); ++k) CHECK(sub[k] > sub[k - 1]);
    CHECK(sub.back() <= 63u);
  }
  CHECK_THROWS_AS(LaserModel::ring_subset(0, 6), std::invalid_argument);
  CHECK_THROWS_AS(LaserModel::ring_subset(65, 6), std::invalid_argument);

  const LaserModel full = LaserModel::hdl64e_like(64), few = LaserModel::hdl64e_like(16);
  REQUIRE(full.beams.size() == 64);
  CHECK(full.beams.front().elevation * 180 / 3.14159265358979 == doctest::Approx(2.0).epsilon(0.1));
  CHECK(full.beams.back().elevation * 180 / 3.14159265358979 == doctest::Approx(-24.8).epsilon(0.01));
  double nearest_full = 1e9, nearest_few = 1e9;
  for (const auto& b : full.beams) nearest_full = std::min(nearest_full, std::abs(b.elevation));
  for (const auto& b : few.beams) nearest_few = std::min(nearest_few, std::abs(b.elevation));
  CHECK(nearest_few == nearest_full);
  for (std::size_t k = 1; k < few.beams.size(); ++k) CHECK(few.beams[k].elevation < few.beams[k - 1].elevation);
}

TEST_CASE("sim: scans are stored laser by laser and the rings are recoverable from azimuth wrap-arounds") {
  // Ground plus a tall ring wall all around: every laser returns all the way round.
  World w = World::flat(60.0, -kCameraHeight);
  w.add_cylinder(0, 0, 30.0, -5.0, 60.0, w.add_style(Style{}));
  w.build_index();
  const Trajectory traj = standing_still();
  const Calibration calib = Calibration::kitti_like();
  const LaserModel laser = LaserModel::hdl64e_like(16, 720);
  std::vector<std::uint16_t> ring_of;
  const std::vector<LaserPoint> pts = simulate_scan(w, traj, 0, calib, laser, 3, &ring_of);
  REQUIRE(pts.size() > 16 * 600);
  const std::vector<int> rings = rings_from_wraps(pts);
  CHECK(rings.back() + 1 == 16);
  for (std::size_t i = 0; i < pts.size(); ++i) REQUIRE(rings[i] == ring_of[i]);
  // Within a ring azimuth only grows, from just above -180° to just below +180°.
  std::size_t start = 0;
  for (std::size_t i = 1; i <= pts.size(); ++i) {
    if (i < pts.size() && rings[i] == rings[i - 1]) {
      const double a0 = std::atan2(pts[i - 1].y, pts[i - 1].x), a1 = std::atan2(pts[i].y, pts[i].x);
      REQUIRE(a1 > a0);
      continue;
    }
    const double first = std::atan2(pts[start].y, pts[start].x) * 180 / 3.14159265358979;
    const double last = std::atan2(pts[i - 1].y, pts[i - 1].x) * 180 / 3.14159265358979;
    // The lasers below -13° lose up to ±40° behind the car to the ego vehicle's body, as in KITTI.
    const bool low = laser.beams[std::size_t(rings[start])].elevation < -13.0 * 3.14159265358979 / 180;
    CHECK(first < (low ? -140.0 : -175.0));
    CHECK(last > (low ? 140.0 : 175.0));
    if (!low) CHECK(i - start >= 700);  // 720 shots, 1 % lost
    start = i;
  }
  // Reflectance in steps of 0.01 within [0, 0.99].
  for (const auto& p : pts) {
    CHECK(p.reflectance >= 0.0f);
    CHECK(p.reflectance <= 0.99f);
    CHECK(std::abs(p.reflectance * 100 - std::round(p.reflectance * 100)) < 1e-3);
  }
}

TEST_CASE("sim: laser ranges and heights match known geometry") {
  // A wall 20 m ahead of camera 0 (W x = 20); the velodyne sits 27 cm behind and 8 cm above it.
  World w = World::flat(60.0, -kCameraHeight);
  w.add_box(21.0, 0.0, 0.0, 1.0, 30.0, -5.0, 20.0, w.add_style(Style{}));
  w.build_index();
  const Trajectory traj = standing_still();
  const Calibration calib = Calibration::kitti_like();
  const Eigen::Isometry3d world_from_velo = traj.world_pose_at(0) * calib.velo_to_cam0;
  const Eigen::Vector3d velo_in_w = world_from_velo.translation();
  CHECK(velo_in_w.z() == doctest::Approx(0.08).epsilon(1e-9));            // 1.73 m above the road
  CHECK(velo_in_w.x() == doctest::Approx(-0.27).epsilon(1e-9));
  LaserModel laser = LaserModel::hdl64e_like(64, 2000);
  std::vector<std::uint16_t> ring_of;
  const std::vector<LaserPoint> pts = simulate_scan(w, traj, 0, calib, laser, 4, &ring_of);
  // The ring nearest 0°: points straight ahead lie on the wall, 20.27 m away; in W the wall is at
  // x = 20 and the road at z = -1.65 (the velodyne is tilted slightly, like KITTI's).
  std::size_t zero = 0;
  for (std::size_t k = 0; k < laser.beams.size(); ++k)
    if (std::abs(laser.beams[k].elevation) < std::abs(laser.beams[zero].elevation)) zero = k;
  double sum = 0, sum2 = 0;
  int n = 0;
  double ground_z = 0;
  int ng = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double az = std::atan2(pts[i].y, pts[i].x);
    const Eigen::Vector3d pw = world_from_velo * Eigen::Vector3d(pts[i].x, pts[i].y, pts[i].z);
    if (ring_of[i] == zero && std::abs(az) < 0.05) {
      sum += pts[i].x, sum2 += double(pts[i].x) * pts[i].x, ++n;
      CHECK(std::abs(pw.x() - 20.0) < 0.1);
    }
    if (ring_of[i] >= 40 && std::abs(az) > 2.0) ground_z += pw.z(), ++ng;  // behind: only road
  }
  REQUIRE(n > 10);
  const double mean = sum / n, sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
  CHECK(mean == doctest::Approx(20.27).epsilon(0.001));
  CHECK(sd > 0.008);  // 2 cm range noise
  CHECK(sd < 0.04);
  REQUIRE(ng > 1000);
  CHECK(ground_z / ng == doctest::Approx(-kCameraHeight).epsilon(0.003));
  // Nothing beyond 120 m, nothing inside the ego vehicle's 0.9 m.
  for (const auto& p : pts) {
    const double r = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
    CHECK(r <= 120.0 + 1e-3);
    CHECK(r >= 0.9);
  }
}

TEST_CASE("sim: the camera projects like P2 in calib.txt and sees sky above and road below") {
  World w = World::flat(60.0, -kCameraHeight);
  const std::uint32_t st = w.add_style(Style{});
  // A pole at camera-0 coordinates (2, *, 10): 2 m right, 10 m ahead; W = A * camera.
  const Eigen::Vector3d pole_cam0(2.0, 0.5, 10.0);
  const Eigen::Vector3d pole_w = world_from_camera_axes() * pole_cam0;
  w.add_cylinder(pole_w.x(), pole_w.y(), 0.1, -kCameraHeight, 1.5, st);
  w.build_index();
  const Trajectory traj = standing_still();
  const Calibration calib = Calibration::kitti_like();
  const CameraModel cam = CameraModel::kitti(calib).downscaled(4);
  std::vector<std::uint8_t> rgb(std::size_t(cam.width * cam.height * 3));
  std::vector<float> depth(std::size_t(cam.width * cam.height));
  render_image(w, traj, 0, calib, cam, 1, rgb.data(), depth.data());
  // Where P2 puts the pole (full resolution), scaled to the 1/4 image.
  const Eigen::Vector3d uvw = calib.P[2] * pole_cam0.homogeneous();
  const double u = (uvw.x() / uvw.z() + 0.5) / 4.0 - 0.5, v = (uvw.y() / uvw.z() + 0.5) / 4.0 - 0.5;
  const int ui = int(std::lround(u)), vi = int(std::lround(v));
  const float d_pole = depth[std::size_t(vi * cam.width + ui)];
  CHECK(d_pole == doctest::Approx((pole_cam0 + Eigen::Vector3d(0.06, 0, 0)).norm()).epsilon(0.02));
  // A few pixels to either side: the road beyond, much farther.
  CHECK(depth[std::size_t(vi * cam.width + ui - 3)] > d_pole + 5.0);
  CHECK(depth[std::size_t(vi * cam.width + ui + 3)] > d_pole + 5.0);
  // Sky on the top row (no depth, bluish), road on the bottom row (near, grey).
  double top[3] = {0, 0, 0}, bottom[3] = {0, 0, 0};
  for (int x = 0; x < cam.width; ++x) {
    CHECK(std::isinf(depth[std::size_t(x)]));
    CHECK(depth[std::size_t((cam.height - 1) * cam.width + x)] < 10.0f);
    for (int c = 0; c < 3; ++c) {
      top[c] += rgb[std::size_t(x * 3 + c)];
      bottom[c] += rgb[std::size_t(((cam.height - 1) * cam.width + x) * 3 + c)];
    }
  }
  CHECK(top[2] > top[0]);
  CHECK(top[2] / cam.width > 150.0);
  CHECK(bottom[0] + bottom[1] + bottom[2] < top[0] + top[1] + top[2]);
  // The principal point row at the horizon: depth grows towards it from below.
  const int cy = int(std::lround(cam.cy));
  CHECK(depth[std::size_t((cy + 4) * cam.width + 10)] > depth[std::size_t((cy + 10) * cam.width + 10)]);
}

TEST_CASE("sim: the firing azimuths drift from turn to turn (a real HDL-64E), or repeat without jitter") {
  World w = World::flat(60.0, -kCameraHeight);
  w.add_cylinder(0, 0, 30.0, -5.0, 60.0, w.add_style(Style{}));
  w.build_index();
  const Trajectory traj = standing_still();
  const Calibration calib = Calibration::kitti_like();
  LaserModel laser = LaserModel::hdl64e_like(1, 720);
  // The azimuth of the first shot of the ring in frames 0 and 1 (the car stands still).
  auto first_azimuth = [&](std::size_t frame) {
    const std::vector<LaserPoint> pts = simulate_scan(w, traj, frame, calib, laser, 3);
    REQUIRE(pts.size() > 600);
    return std::atan2(double(pts[0].y), double(pts[0].x));
  };
  const double step = 2 * 3.14159265358979 / 720;
  const double a0 = first_azimuth(0), a1 = first_azimuth(1);
  CHECK(std::abs(a1 - a0) > 1e-3 * step);  // another phase this turn ...
  CHECK(std::abs(a1 - a0) < 1.01 * step);  // ... within one column step
  laser.firing_jitter = false;
  CHECK(std::abs(first_azimuth(1) - first_azimuth(0)) < 1e-6);
}

TEST_CASE("sim: a scan cropped to +-45 deg (a camera field of view) gives each laser's ring, flagged cropped") {
  // The simulator's 64 lasers in a world with a wall all around, then only the points within ±45°
  // of the front (KITTI's object benchmark crops its scans like this). The cropped layer must be the
  // full scan's layer restricted to the crop: same bins, nothing from other lasers.
  World w = World::flat(60.0, -kCameraHeight);
  w.add_cylinder(0, 0, 30.0, -5.0, 60.0, w.add_style(Style{}));
  w.build_index();
  const Trajectory traj = standing_still();
  const Calibration calib = Calibration::kitti_like();
  const LaserModel laser = LaserModel::hdl64e_like(64, 2000);
  const std::vector<LaserPoint> pts = simulate_scan(w, traj, 0, calib, laser, 3);
  std::vector<float> all, cropped;
  for (const LaserPoint& p : pts) {
    const float v[4] = {p.x, p.y, p.z, p.reflectance};
    all.insert(all.end(), v, v + 4);
    if (std::abs(std::atan2(double(p.y), double(p.x))) <= 45.0 * 3.14159265358979 / 180) cropped.insert(cropped.end(), v, v + 4);
  }
  const fusion::LaserVector full = fusion::preprocess_scan(all), crop = fusion::preprocess_scan(cropped);
  CHECK_FALSE(full.stats.cropped);
  CHECK(crop.stats.cropped);
  CHECK_FALSE(crop.stats.mixed_lasers);
  CHECK(crop.stats.coverage_deg == doctest::Approx(90.0).epsilon(0.02));
  CHECK(crop.stats.rings.size() == full.stats.rings.size());
  CHECK(crop.stats.layer == full.stats.layer);
  CHECK(std::abs(crop.stats.layer_median_elevation_deg - full.stats.layer_median_elevation_deg) < 0.05);  // fewer points
  std::size_t in_crop = 0, mismatches = 0;
  for (std::size_t b = 0; b < fusion::kLaserBins; ++b) {
    if (b == 450 || b == 3150) continue;  // the bins across ±45°: partly cropped
    const double az = b * fusion::kLaserBinWidthDeg;
    const bool inside = az < 45.0 || az > 315.0;
    if (inside) {
      in_crop += full.ranges[b] > 0;
      mismatches += crop.ranges[b] != full.ranges[b];
    } else {
      mismatches += crop.ranges[b] != 0.0f;
    }
  }
  CHECK(mismatches == 0);
  CHECK(crop.stats.bins_filled >= in_crop);  // a full scan's share of the covered azimuth (+ the edge bins)
  CHECK(crop.stats.bins_filled <= in_crop + 2);
  CHECK(in_crop > 450);  // 2000 shots a turn: 500 in 90°
  // Rings split in the cropped scan, one per laser, not every laser in one "ring".
  CHECK(crop.stats.rings.size() > 60);
}
