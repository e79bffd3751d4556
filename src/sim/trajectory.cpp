// Procedural drives and KITTI pose files (include/fusion/sim/trajectory.hpp).
//
// The procedural driver is a small vehicle model integrated at 100 Hz and sampled at 10 Hz:
// city blocks (8-14 m/s, 90-300 s) that end at an intersection where the car goes straight, turns
// 90° on a 9-22 m radius at 4-6.5 m/s (lateral acceleration <= 3.5 m/s²), or stops 2-20 s first;
// highway stretches (19-25 m/s, 30-90 s, curvature radius >= 800 m). Acceleration is limited to
// +2 / -3.5 m/s² with a jerk limit, curvature ramps in and out like a clothoid, the road height is smooth noise (grades
// up to about 3 %), and the body pitches with acceleration and rolls with lateral acceleration.
// The drive steers back toward the start when it wanders over ~1.5 km away, so the world stays small.
#include "fusion/sim/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "fusion/sim/random.hpp"

namespace fusion::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double alpha) {
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = qa.slerp(alpha, qb).normalized().toRotationMatrix();
  out.translation() = a.translation() + alpha * (b.translation() - a.translation());
  return out;
}

double wrap_angle(double a) {
  while (a > kPi) a -= 2.0 * kPi;
  while (a < -kPi) a += 2.0 * kPi;
  return a;
}

// Parses the 12 numbers of one pose line; returns false with `why` on failure.
bool parse_pose_line(const std::string& line, Eigen::Isometry3d& pose, std::string& why) {
  double v[12];
  const char* p = line.c_str();
  int count = 0;
  while (true) {
    while (*p == ' ' || *p == '\t' || *p == '\r') ++p;
    if (*p == '\0') break;
    char* end = nullptr;
    const double x = std::strtod(p, &end);
    if (end == p) {
      why = "expected a number, found '" + std::string(p, std::min<std::size_t>(std::strlen(p), 20)) + "'";
      return false;
    }
    if (count < 12) v[count] = x;
    ++count;
    p = end;
  }
  if (count != 12) {
    why = "expected 12 numbers (3x4 row-major pose), found " + std::to_string(count);
    return false;
  }
  for (double x : v)
    if (!std::isfinite(x)) {
      why = "non-finite value";
      return false;
    }
  pose = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) pose.matrix()(r, c) = v[r * 4 + c];
  const Eigen::Matrix3d R = pose.linear();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > 1e-3 || R.determinant() < 0.0) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "rotation is not a rotation (max |R^T R - I| = %.3g, det = %.3g)", ortho,
                  R.determinant());
    why = buf;
    return false;
  }
  return true;
}

Trajectory parse_poses_text(const std::string& text, const std::string& name) {
  Trajectory traj;
  std::istringstream in(text);
  std::string line;
  std::size_t line_no = 0, blank_line = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) {
      if (blank_line == 0) blank_line = line_no;
      continue;
    }
    if (blank_line != 0)
      throw std::runtime_error(name + ":" + std::to_string(blank_line) + ": blank line inside the pose list");
    Eigen::Isometry3d pose;
    std::string why;
    if (!parse_pose_line(line, pose, why)) throw std::runtime_error(name + ":" + std::to_string(line_no) + ": " + why);
    if (!traj.poses.empty()) {
      const double step = (pose.translation() - traj.poses.back().translation()).norm();
      if (step > 50.0)
        throw std::runtime_error(name + ":" + std::to_string(line_no) + ": the camera moves " + std::to_string(step) +
                                 " m in one frame (at most 50 m expected at 10 Hz)");
    }
    traj.poses.push_back(pose);
  }
  if (traj.poses.empty()) throw std::runtime_error(name + ": no poses (expected one 3x4 pose a line)");
  // KITTI's first pose is the identity; re-express the others relative to it if it is not.
  const Eigen::Isometry3d first = traj.poses.front();
  const double off = (first.matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-4) {
    const Eigen::Isometry3d inv = first.inverse();
    for (auto& p : traj.poses) p = inv * p;
    traj.rebased = true;
  }
  return traj;
}

// ---- procedural driver ------------------------------------------------------------------------

struct Driver {
  enum class Regime { city, highway };
  enum class Event { straight, left, right };
  enum class Phase { drive, stopped, turning };

  Rng rng;
  std::uint32_t noise_seed;
  Regime regime = Regime::city;
  Phase phase = Phase::drive;
  double t = 0, x = 0, y = 0, psi = 0, v = 0, a = 0, kappa = 0, s = 0;
  double cruise_v = 10, regime_end = 0;
  double s_event = 0, turn_radius = 12, turn_v = 5, heading_goal = 0, wait_until = 0;
  Event event = Event::straight;
  bool stop_first = false, ramping_out = false;

  explicit Driver(std::uint64_t seed) : rng(hash_of(seed, 0x7A11ull)), noise_seed(std::uint32_t(hash_of(seed, 0xBEEFull))) {
    regime = rng.chance(0.2) ? Regime::highway : Regime::city;
    regime_end = regime == Regime::city ? rng.uniform(90, 300) : rng.uniform(30, 90);
    cruise_v = regime == Regime::city ? rng.uniform(8, 14) : rng.uniform(19, kMaxProceduralSpeed);
    v = rng.chance(0.4) ? 0.0 : cruise_v * rng.uniform(0.6, 1.0);
    psi = rng.uniform(-kPi, kPi);
    new_block();
  }

  double distance_from_start() const { return std::hypot(x, y); }

  void new_block() {
    phase = Phase::drive;
    ramping_out = false;
    if (t >= regime_end) {
      regime = regime == Regime::city ? Regime::highway : Regime::city;
      regime_end = t + (regime == Regime::city ? rng.uniform(90, 300) : rng.uniform(30, 90));
    }
    if (regime == Regime::highway) {
      cruise_v = rng.uniform(19, kMaxProceduralSpeed);
      s_event = s + rng.uniform(400, 1200);
      event = Event::straight;
      stop_first = false;
      return;
    }
    cruise_v = rng.uniform(8, 14);
    s_event = s + rng.uniform(60, 250);
    const double r = rng.uniform();
    event = r < 0.45 ? Event::straight : r < 0.72 ? Event::left : Event::right;
    if (distance_from_start() > 1200 && event != Event::straight && rng.chance(0.85)) {
      // Turn toward the start: left if the start lies to the left of the heading.
      const double to_start = std::atan2(-y, -x);
      event = wrap_angle(to_start - psi) > 0 ? Event::left : Event::right;
    }
    stop_first = rng.chance(0.3);
    turn_radius = event == Event::right ? rng.uniform(9, 16) : rng.uniform(12, 22);
    turn_v = std::min(rng.uniform(4.0, 6.5), std::sqrt(3.5 * turn_radius));
  }

  void step(double dt) {
    const double b = 1.8;  // planned braking, m/s²
    double v_cmd = cruise_v;
    double kappa_goal = 0.0;
    const double dist = s_event - s;
    if (phase == Phase::stopped) {
      v_cmd = 0.0;
      if (t >= wait_until) {
        phase = event == Event::straight ? Phase::drive : Phase::turning;
        stop_first = false;
        if (event == Event::straight) s_event = s;  // cross the intersection, then a new block
        else heading_goal = psi + (event == Event::left ? kPi / 2 : -kPi / 2);
      }
    } else if (phase == Phase::drive) {
      // Gentle bends inside a block; on the highway, home toward the start when far out.
      const double amp = regime == Regime::city ? 1.0 / 600 : 1.0 / 1500;
      kappa_goal = amp * value_noise2(s / 150.0, 0.5, noise_seed);
      if (regime == Regime::highway && distance_from_start() > 1800) {
        const double to_start = std::atan2(-y, -x);
        kappa_goal += (wrap_angle(to_start - psi) > 0 ? 1.0 : -1.0) / 900.0;
      }
      if (stop_first) v_cmd = std::min(v_cmd, std::sqrt(std::max(0.0, 2 * b * (dist - 1.0))));
      if (event != Event::straight) v_cmd = std::min(v_cmd, std::sqrt(turn_v * turn_v + 2 * b * std::max(0.0, dist)));
      if (stop_first && dist < 2.0 && v < 0.4) {
        phase = Phase::stopped;
        v = a = 0.0;
        wait_until = t + rng.uniform(2, 20);
      } else if (dist <= 0.0) {
        if (event == Event::straight) {
          new_block();
        } else {
          phase = Phase::turning;
          heading_goal = psi + (event == Event::left ? kPi / 2 : -kPi / 2);
        }
      }
    }
    if (phase == Phase::turning) {
      v_cmd = turn_v;
      const double dir = event == Event::left ? 1.0 : -1.0;
      const double remaining = dir * wrap_angle(heading_goal - psi);
      const double ramp = 6.0;  // m of curvature ramp in and out
      if (!ramping_out && remaining <= std::abs(kappa) * ramp * 0.5) ramping_out = true;
      kappa_goal = ramping_out ? 0.0 : dir / turn_radius;
      if (ramping_out && std::abs(kappa) < 1e-4) new_block();
    }
    // Speed: proportional controller with braking feed-forward for a stop line or a turn ahead,
    // acceleration and jerk limited.
    double a_cmd = std::clamp(0.8 * (v_cmd - v), -3.0, regime == Regime::city ? 2.0 : 1.5);
    if (phase == Phase::drive && stop_first) {
      const double need = v * v / (2.0 * std::max(dist - 1.0, 0.05));
      if (need > 0.3) a_cmd = std::min(a_cmd, -std::min(need, 3.5));
    } else if (phase == Phase::drive && event != Event::straight && v > turn_v && dist > 0.0) {
      const double need = (v * v - turn_v * turn_v) / (2.0 * std::max(dist, 0.5));
      if (need > 0.3) a_cmd = std::min(a_cmd, -std::min(need, 3.0));
    }
    a += std::clamp(a_cmd - a, -4.0 * dt, 4.0 * dt);
    if (phase == Phase::stopped) a = 0.0;
    // Curvature: a clothoid-like ramp, 0.1 1/m over 6 m of travel at most.
    const double kappa_rate = std::max(v, 1.0) * (1.0 / 10.0) / 6.0;
    kappa += std::clamp(kappa_goal - kappa, -kappa_rate * dt, kappa_rate * dt);
    v = std::clamp(v + a * dt, 0.0, kMaxProceduralSpeed);
    if (v == 0.0 && a < 0.0) a = 0.0;
    psi = wrap_angle(psi + v * kappa * dt);
    x += v * std::cos(psi) * dt;
    y += v * std::sin(psi) * dt;
    s += v * dt;
    t += dt;
  }

  // Road height and its grade at arc length s.
  double height(double at) const { return 5.0 * fbm2(at / 400.0, 3.7, noise_seed + 11, 3); }

  Eigen::Isometry3d camera_pose() const {
    const double grade = (height(s + 1.0) - height(s - 1.0)) / 2.0;
    const double vib_p = 0.05 * kDeg * value_noise2(t * 2.0, 1.5, noise_seed + 21);
    const double vib_r = 0.05 * kDeg * value_noise2(t * 2.0, 7.5, noise_seed + 23);
    const double pitch_up = std::atan(grade) + 0.25 * kDeg * a + vib_p;   // nose up when accelerating
    const double roll = 0.35 * kDeg * v * v * kappa + vib_r;             // body rolls out of the turn
    const Eigen::Matrix3d R_world_vehicle = (Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()) *
                                             Eigen::AngleAxisd(-pitch_up, Eigen::Vector3d::UnitY()) *
                                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                                .toRotationMatrix();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R_world_vehicle * world_from_camera_axes();
    T.translation() = Eigen::Vector3d(x, y, height(s) + kCameraHeight);
    return T;
  }
};

}  // namespace

Eigen::Matrix3d world_from_camera_axes() {
  Eigen::Matrix3d A;
  A << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return A;
}

Eigen::Isometry3d Trajectory::pose_at(double frame) const {
  if (poses.empty()) throw std::logic_error("Trajectory::pose_at on an empty trajectory");
  if (poses.size() == 1) return poses.front();
  const double last = double(poses.size() - 2);
  const double i = std::clamp(std::floor(frame), 0.0, last);
  const auto k = std::size_t(i);
  return interpolate(poses[k], poses[k + 1], frame - i);
}

Eigen::Isometry3d Trajectory::world_pose_at(double frame) const {
  Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
  A.linear() = world_from_camera_axes();
  return A * pose_at(frame);
}

Trajectory procedural_trajectory(std::size_t frames, std::uint64_t seed) {
  if (frames == 0) throw std::invalid_argument("procedural trajectory: frames must be at least 1");
  Driver d(seed);
  std::vector<Eigen::Isometry3d> world;
  world.reserve(frames);
  const int substeps = 10;
  for (std::size_t i = 0; i < frames; ++i) {
    if (i > 0)
      for (int k = 0; k < substeps; ++k) d.step(kFramePeriod / substeps);
    world.push_back(d.camera_pose());
  }
  Trajectory traj;
  const Eigen::Isometry3d inv0 = world.front().inverse();
  for (const auto& T : world) traj.poses.push_back(inv0 * T);
  // Round-trip through the file format so the simulated poses are exactly the written ones.
  Trajectory exact = parse_poses_text(format_kitti_poses(traj), "procedural trajectory");
  exact.rebased = false;
  return exact;
}

Trajectory load_kitti_poses(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the poses file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_poses_text(ss.str(), path);
}

std::string format_kitti_poses(const Trajectory& trajectory) {
  std::string out;
  out.reserve(trajectory.size() * 160);
  char buf[32];
  for (const auto& p : trajectory.poses) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        std::snprintf(buf, sizeof buf, "%e", p.matrix()(r, c));
        if (r != 0 || c != 0) out += ' ';
        out += buf;
      }
    out += '\n';
  }
  return out;
}

FrameMotion frame_motion(const Eigen::Isometry3d& previous, const Eigen::Isometry3d& current) {
  const Eigen::Isometry3d rel = previous.inverse() * current;
  const Eigen::Matrix3d R = rel.linear();
  return {std::hypot(rel.translation().x(), rel.translation().z()), std::atan2(R(0, 2), R(2, 2))};
}

}  // namespace fusion::sim
