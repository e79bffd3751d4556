// Label coverage of the procedural drives: the odometry network learns delta_d in [0, 2.70) m and
// delta_theta in [-5.6°, +5.6°) per 10 Hz frame, so drives made for training data must reach the
// fast end (highway near 27 m/s), sharp turns of both signs (tight corners and U-turns near
// 5.5°/frame), slow crawls in queues and real standstills, and never leave the label range. Five
// seeds of 3000 frames each; the stretches above 19 m/s must also lie on highway road in the world
// built around them (World::around decides highway scenes from speed).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "fusion/sim/trajectory.hpp"
#include "fusion/sim/world.hpp"

using namespace fusion::sim;

namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;

// What the frames of some drives cover, delta_d in metres and delta_theta in radians.
struct LabelCoverage {
  double max_delta_d = 0.0;
  double max_positive_delta_theta = 0.0, max_negative_delta_theta = 0.0;  // the latter as a magnitude
  int fast_frames = 0;                  // delta_d > 2.5 m
  int sharp_positive_frames = 0, sharp_negative_frames = 0;  // |delta_theta| > 4.5°
  int crawl_frames = 0;                 // 0.03 < delta_d < 0.3 m
  int standstill_frames = 0;            // delta_d <= 1e-6 m
  int longest_crawl_run = 0, shortest_standstill_run = 1 << 30;  // in frames
};

void add_drive(const Trajectory& drive, LabelCoverage& c) {
  int crawl_run = 0, standstill_run = 0;
  for (std::size_t i = 1; i < drive.size(); ++i) {
    const FrameMotion m = frame_motion(drive.poses[i - 1], drive.poses[i]);
    c.max_delta_d = std::max(c.max_delta_d, m.delta_d);
    c.max_positive_delta_theta = std::max(c.max_positive_delta_theta, m.delta_theta);
    c.max_negative_delta_theta = std::max(c.max_negative_delta_theta, -m.delta_theta);
    c.fast_frames += m.delta_d > 2.5;
    c.sharp_positive_frames += m.delta_theta > 4.5 * kDegree;
    c.sharp_negative_frames += m.delta_theta < -4.5 * kDegree;
    const bool crawling = m.delta_d > 0.03 && m.delta_d < 0.3, standing = m.delta_d <= 1e-6;
    c.crawl_frames += crawling;
    c.standstill_frames += standing;
    crawl_run = crawling ? crawl_run + 1 : 0;
    c.longest_crawl_run = std::max(c.longest_crawl_run, crawl_run);
    // A stop ends when the car moves on; one still at the end of the drive is not counted.
    if (standing) {
      ++standstill_run;
    } else if (standstill_run > 0) {
      c.shortest_standstill_run = std::min(c.shortest_standstill_run, standstill_run);
      standstill_run = 0;
    }
  }
}

}  // namespace

TEST_CASE("sim: procedural drives cover the label range of the odometry network") {
  LabelCoverage all;
  int fast_frames_checked = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Trajectory drive = procedural_trajectory(3000, seed);
    add_drive(drive, all);
    // Every frame faster than the highway threshold plus a margin lies on highway road.
    const World world = World::around(drive, seed);
    for (std::size_t i = 1; i < drive.size(); ++i) {
      if (frame_motion(drive.poses[i - 1], drive.poses[i]).delta_d < (kHighwaySceneSpeed + 3.0) * kFramePeriod) continue;
      ++fast_frames_checked;
      const Eigen::Vector3d c = drive.world_pose_at(double(i)).translation();
      if (world.scene_at(c.x(), c.y()) != SceneType::highway)
        FAIL_CHECK("seed " << seed << ", frame " << i << ": a highway speed on " << scene_name(world.scene_at(c.x(), c.y())) << " road");
    }
  }
  INFO("max delta_d " << all.max_delta_d << " m, max delta_theta +" << all.max_positive_delta_theta / kDegree << "° / -"
                      << all.max_negative_delta_theta / kDegree << "°, fast " << all.fast_frames << ", sharp +"
                      << all.sharp_positive_frames << " / -" << all.sharp_negative_frames << ", crawl " << all.crawl_frames
                      << " (longest run " << all.longest_crawl_run << "), standstill " << all.standstill_frames
                      << " (shortest stop " << all.shortest_standstill_run << " frames)");
  // Inside the label range, with a little room for the grade.
  CHECK(all.max_delta_d <= 2.72);
  CHECK(all.max_positive_delta_theta < 5.6 * kDegree);
  CHECK(all.max_negative_delta_theta < 5.6 * kDegree);
  // Reaching its ends.
  CHECK(all.fast_frames > 0);
  CHECK(all.sharp_positive_frames > 0);
  CHECK(all.sharp_negative_frames > 0);
  CHECK(all.crawl_frames > 0);
  CHECK(all.longest_crawl_run >= 30);  // a queue crawls for seconds, not just the ramps of a stop
  CHECK(all.standstill_frames > 0);
  CHECK(all.shortest_standstill_run >= 15);  // stops are real waits (2-20 s), not a passing zero
  CHECK(fast_frames_checked > 100);
}

TEST_CASE("sim: the turns drive style is mostly sharp turns of both signs, in town, inside the label range") {
  int frames = 0, turning = 0, sharp_positive = 0, sharp_negative = 0, town_checked = 0;
  double max_abs_delta_theta = 0.0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const Trajectory drive = procedural_trajectory(2000, seed, DriveStyle::turns);
    CHECK(format_kitti_poses(drive) == format_kitti_poses(procedural_trajectory(2000, seed, DriveStyle::turns)));
    CHECK(format_kitti_poses(drive) != format_kitti_poses(procedural_trajectory(2000, seed)));
    const World world = World::around(drive, seed);
    for (std::size_t i = 1; i < drive.size(); ++i) {
      const FrameMotion m = frame_motion(drive.poses[i - 1], drive.poses[i]);
      ++frames;
      turning += std::abs(m.delta_theta) > 1.0 * kDegree;
      sharp_positive += m.delta_theta > 3.0 * kDegree;
      sharp_negative += m.delta_theta < -3.0 * kDegree;
      max_abs_delta_theta = std::max(max_abs_delta_theta, std::abs(m.delta_theta));
      CHECK(m.delta_d < kHighwaySceneSpeed * kFramePeriod);  // no highway stretch
      if (i % 50 == 0) {
        ++town_checked;
        const Eigen::Vector3d c = drive.world_pose_at(double(i)).translation();
        if (world.scene_at(c.x(), c.y()) == SceneType::highway) FAIL_CHECK("seed " << seed << ", frame " << i << ": on highway road");
      }
    }
  }
  INFO("turning " << turning << " of " << frames << " frames, sharp +" << sharp_positive << " / -" << sharp_negative
                  << ", max |delta_theta| " << max_abs_delta_theta / kDegree << "°");
  CHECK(turning > frames / 4);          // against 7 % for the mixed style
  CHECK(sharp_positive > frames / 20);  // |delta_theta| > 3°: 2.4 % of the mixed style's frames
  CHECK(sharp_negative > frames / 20);
  CHECK(max_abs_delta_theta < 5.6 * kDegree);
  CHECK(town_checked > 100);
}

TEST_CASE("sim: drive style names") {
  CHECK(parse_drive_style("turns") == DriveStyle::turns);
  CHECK(std::string(drive_style_name(parse_drive_style("mixed"))) == "mixed");
  CHECK_THROWS_WITH_AS(parse_drive_style("loops"), "--drive: expected mixed or turns, found 'loops'", std::invalid_argument);
}
