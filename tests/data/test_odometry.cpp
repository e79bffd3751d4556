// Odometry (docs/spec.md §2, §6, §7): pose algebra, ground-truth (delta_d, delta_theta) from poses, their
// ordinal classes, and the round trip poses -> motions -> integration. Planar trajectories made of
// circular arcs (heading tangent to the path) come back exactly up to float error; a 3D trajectory
// with pitch and roll comes back within the bound derived in its test case.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#include "data/data_test_support.hpp"
#include "fusion/odometer/planar_motion.hpp"
#include "fusion/odometer/pose.hpp"
#include "fusion/data/pose_file.hpp"
#include "fusion/model/weight_writer.hpp"

using namespace fusion;

namespace {

constexpr double kPi = 3.14159265358979323846;

// R = R_y(yaw) R_x(pitch) R_z(roll), camera axes (x right, y down, z forward).
Pose pose_3d(double yaw, double pitch, double roll, double x, double y, double z) {
  const double cy = std::cos(yaw), sy = std::sin(yaw), cp = std::cos(pitch), sp = std::sin(pitch), cr = std::cos(roll),
               sr = std::sin(roll);
  const double Ry[9] = {cy, 0, sy, 0, 1, 0, -sy, 0, cy};
  const double Rx[9] = {1, 0, 0, 0, cp, -sp, 0, sp, cp};
  const double Rz[9] = {cr, -sr, 0, sr, cr, 0, 0, 0, 1};
  double A[9] = {}, R[9] = {};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) A[i * 3 + j] += Ry[i * 3 + k] * Rx[k * 3 + j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) R[i * 3 + j] += A[i * 3 + k] * Rz[k * 3 + j];
  Pose p;
  p.m = {R[0], R[1], R[2], x, R[3], R[4], R[5], y, R[6], R[7], R[8], z};
  return p;
}

double heading_of(const Pose& p) { return std::atan2(p.r(0, 2), p.r(2, 2)); }

double angle_diff(double a, double b) { return std::remainder(a - b, 2 * kPi); }

}  // namespace

TEST_CASE("data/odometry: pose algebra") {
  const Pose a = pose_3d(0.3, -0.1, 0.05, 1, 2, 3), b = pose_3d(-1.2, 0.2, -0.3, -4, 0.5, 7);
  const Pose id = compose(a, inverse(a));
  for (std::size_t k = 0; k < 12; ++k) CHECK(id.m[k] == doctest::Approx(Pose{}.m[k]).epsilon(1e-12));
  const Pose rel = relative(a, b);
  const Pose back = compose(a, rel);
  for (std::size_t k = 0; k < 12; ++k) CHECK(back.m[k] == doctest::Approx(b.m[k]).epsilon(1e-12));
  CHECK(orthonormality_error(a) < 1e-12);
  Pose bad = a;
  bad.m[0] = NAN;
  CHECK(std::isinf(orthonormality_error(bad)));
  // docs/spec.md §2: positive delta_theta turns the forward axis toward +x.
  const Pose right = planar_pose(0.1, 0, 0, 0);
  CHECK(right.r(0, 2) > 0);
  CHECK(planar_motion(right).delta_theta == doctest::Approx(0.1));
}

TEST_CASE("data/odometry: ground-truth motions and their ordinal classes") {
  const ModelConfig c = paper_config(ModelKind::fusion);
  std::vector<Pose> poses = {Pose{}, planar_pose(0.0, 0.0, 0.3, 0.015)};
  std::vector<PlanarMotion> m = ground_truth_motions(poses);
  REQUIRE(m.size() == 1);
  CHECK(m[0].delta_d == doctest::Approx(0.015));  // y (height) is not part of delta_d
  CHECK(m[0].delta_theta == 0.0);
  MotionClasses k = motion_classes(m[0], c.translation, c.rotation);
  CHECK(k.translation == 1);
  CHECK(k.rotation == 56);  // zero rotation sits on the edge of bin 56
  k = motion_classes(PlanarMotion{2.739, -4.78 * kPi / 180}, c.translation, c.rotation);
  CHECK(k.translation == 269);  // clamped (KITTI 01's largest step)
  CHECK(k.rotation == 8);       // floor((-4.78 + 5.6) / 0.1)
  CHECK(ground_truth_motions(std::vector<Pose>{}).empty());
  CHECK(ground_truth_motions(std::vector<Pose>{Pose{}}).empty());
}

TEST_CASE("data/odometry: planar round trip is exact (circle and random arcs)") {
  SUBCASE("a circle") {
    const double R = 50.0, step = 0.02;
    const std::size_t n = 400;
    std::vector<Pose> poses;
    for (std::size_t i = 0; i < n; ++i) {
      const double th = step * double(i);
      poses.push_back(planar_pose(th, R * (1 - std::cos(th)), 0.0, R * std::sin(th)));
    }
    const std::vector<PlanarMotion> m = ground_truth_motions(poses);
    for (const PlanarMotion& x : m) {
      CHECK(x.delta_theta == doctest::Approx(step).epsilon(1e-10));
      CHECK(x.delta_d == doctest::Approx(2 * R * std::sin(step / 2)).epsilon(1e-10));
    }
    const std::vector<Pose> back = integrate_motions(m);
    REQUIRE(back.size() == n);
    double worst = 0;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t k = 0; k < 12; ++k) worst = std::max(worst, std::fabs(back[i].m[k] - poses[i].m[k]));
    CHECK(worst < 1e-9);
  }
  SUBCASE("random arcs, both directions, standing still") {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> curvature(-0.08, 0.08), length(0.0, 2.7);
    double th = 0.4, x = -3, z = 10;
    std::vector<Pose> poses = {planar_pose(th, x, 0, z)};
    for (int i = 0; i < 2000; ++i) {
      const double k = i % 50 == 0 ? 0.0 : curvature(rng), s = i % 77 == 0 ? 0.0 : length(rng), th1 = th + k * s;
      if (k == 0.0) {
        x += s * std::sin(th);
        z += s * std::cos(th);
      } else {  // exact arc of a constant-curvature path whose heading is its tangent
        x += (std::cos(th) - std::cos(th1)) / k;
        z += (std::sin(th1) - std::sin(th)) / k;
      }
      th = th1;
      poses.push_back(planar_pose(th, x, 0, z));
    }
    const std::vector<PlanarMotion> m = ground_truth_motions(poses);
    PlanarIntegrator integ(heading_of(poses[0]), poses[0].t(0), poses[0].t(2));
    double worst_pos = 0, worst_heading = 0;
    for (std::size_t i = 0; i < m.size(); ++i) {
      const Pose p = integ.step(m[i]);
      worst_pos = std::max(worst_pos, std::hypot(p.t(0) - poses[i + 1].t(0), p.t(2) - poses[i + 1].t(2)));
      worst_heading = std::max(worst_heading, std::fabs(angle_diff(integ.theta(), heading_of(poses[i + 1]))));
    }
    MESSAGE("2000 random arcs (~2.7 km): worst position error " << worst_pos << " m, heading " << worst_heading << " rad");
    CHECK(worst_pos < 1e-8);
    CHECK(worst_heading < 1e-10);
    // Through a KITTI pose file (%.9e) the trajectory survives to the printed precision.
    fusion::test::TempDir tmp;
    const std::vector<Pose> integrated = integrate_motions(m);
    write_kitti_poses(tmp / "est.txt", integrated);
    const std::vector<Pose> read = read_kitti_poses(tmp / "est.txt");
    REQUIRE(read.size() == integrated.size());
    for (std::size_t i = 0; i < read.size(); i += 97)
      for (std::size_t k = 0; k < 12; ++k) CHECK(read[i].m[k] == doctest::Approx(integrated[i].m[k]).epsilon(1e-9));
  }
}

TEST_CASE("data/odometry: a 3D trajectory comes back within the planar bound") {
  // A car on hilly, banked roads: pitch up to 3 deg, roll up to 2 deg, varying over ~100-300 m, moving
  // along its own forward axis ~1 m per frame for 1500 frames (~1.5 km). The 2D estimate cannot see
  // height, pitch or roll: delta_d is measured in the pitched camera frame, so it overstates the
  // ground distance by 1/cos(pitch) - 1 <= 0.14 %, and the yaw increments picked from the rotated
  // frames drift with the products of pitch and roll (rotations about tilted axes do not add up to
  // the yaw about the vertical). Bound: position error at most 1 % of the distance travelled,
  // heading error at most 1 deg (measured here: 0.51 % and 0.42 deg; see the MESSAGE).
  const std::size_t n = 1500;
  std::vector<Pose> poses;
  double yaw = 0, px = 0, py = 0, pz = 0, path = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = double(i);
    const double pitch = 3.0 * kPi / 180 * std::sin(t / 60.0), roll = 2.0 * kPi / 180 * std::sin(t / 37.0 + 1.0);
    const Pose p = pose_3d(yaw, pitch, roll, px, py, pz);
    poses.push_back(p);
    const double s = 1.0 + 0.5 * std::sin(t / 23.0);
    px += s * p.r(0, 2);  // along the camera's forward axis (third column)
    py += s * p.r(1, 2);
    pz += s * p.r(2, 2);
    path += s;
    yaw += 0.03 * std::sin(t / 90.0);
  }
  const std::vector<Pose> est = integrate_motions(ground_truth_motions(poses));
  double worst_pos = 0, worst_heading = 0, travelled = 0, worst_rel = 0;
  for (std::size_t i = 1; i < n; ++i) {
    travelled += std::hypot(poses[i].t(0) - poses[i - 1].t(0), poses[i].t(2) - poses[i - 1].t(2));
    const double e = std::hypot(est[i].t(0) - poses[i].t(0), est[i].t(2) - poses[i].t(2));
    worst_pos = std::max(worst_pos, e);
    worst_rel = std::max(worst_rel, e / std::max(travelled, 100.0));
    worst_heading = std::max(worst_heading, std::fabs(angle_diff(heading_of(est[i]), heading_of(poses[i]))));
  }
  MESSAGE("3D trajectory, " << travelled << " m on the ground plane: worst position error " << worst_pos << " m ("
                            << 100 * worst_rel << " % of the distance travelled), heading " << worst_heading * 180 / kPi << " deg");
  CHECK(worst_rel < 0.01);
  CHECK(worst_heading < 1.0 * kPi / 180);
  // Sanity: the trajectory does leave the plane.
  double max_height = 0;
  for (const Pose& p : poses) max_height = std::max(max_height, std::fabs(p.t(1)));
  CHECK(max_height > 5.0);
}
