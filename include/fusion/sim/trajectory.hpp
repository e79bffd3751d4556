// Vehicle trajectories for the simulator, in KITTI's convention (docs/spec.md §2): one camera-0
// pose per frame at 10 Hz, the pose of camera 0 at frame i in the frame of camera 0 at frame 0
// (camera x right, y down, z forward). Either procedural (city blocks with turns, tight turns and
// U-turns, stops and crawls in queues, highway stretches; speeds 0-27 m/s, up to 5.5°/frame) or
// read from a KITTI `poses/NN.txt` file with its full 6-DoF motion (height, pitch and roll included).
//
// The simulator's world frame W is z-up: W = A * (camera-0 frame of frame 0), with
//   A = [0 0 1; -1 0 0; 0 -1 0]   (camera z forward -> W x, camera x right -> W -y, camera y down -> W -z),
// so W is the velodyne-like frame (x forward, y left, z up) of the first camera pose.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace fusion::sim {

inline constexpr double kFramePeriod = 0.1;     // s (10 Hz)
inline constexpr double kCameraHeight = 1.65;   // m, camera 0 above the road
inline constexpr double kMaxProceduralSpeed = 27.0;  // m/s (2.7 m/frame)
// World::around lays a highway where the vehicle averages more than this; the procedural driver
// keeps its city blocks below it and its highway stretches above it.
inline constexpr double kHighwaySceneSpeed = 16.0;  // m/s

// Rotation taking camera-0 coordinates to W (and the camera axes into vehicle axes).
Eigen::Matrix3d world_from_camera_axes();

struct Trajectory {
  std::vector<Eigen::Isometry3d> poses;  // [frames] camera 0 in the camera-0 frame of frame 0
  bool rebased = false;                  // poses were re-expressed relative to the first one

  std::size_t size() const { return poses.size(); }
  // Pose at a fractional frame index: linear in translation, slerp in rotation; beyond the ends
  // it extrapolates the first or last frame-to-frame motion (the laser sweep reaches 0.05 s past).
  Eigen::Isometry3d pose_at(double frame) const;
  // Camera 0 pose in W at a fractional frame index.
  Eigen::Isometry3d world_pose_at(double frame) const;
};

// What a procedural drive is made of. `mixed`: city stretches with every manoeuvre and highway
// stretches (the whole label range, most frames straight). `turns`: city only, short blocks that
// nearly all end in a turn, tight corners and U-turns dealt as often as ordinary turns, so that over a
// quarter of the frames turn faster than 1°/frame: the rare end of the rotation labels, for training.
enum class DriveStyle { mixed, turns };
const char* drive_style_name(DriveStyle style);
DriveStyle parse_drive_style(const std::string& name);  // throws std::invalid_argument naming the value

// A procedural drive of `frames` frames, deterministic in `seed` and `style`.
Trajectory procedural_trajectory(std::size_t frames, std::uint64_t seed, DriveStyle style = DriveStyle::mixed);

// Reads a KITTI poses file (12 numbers a line, 3x4 row-major). Errors name the file and line.
Trajectory load_kitti_poses(const std::string& path);

// Writes poses in KITTI's format (12 numbers a line, "%e"), as in the odometry ground truth.
std::string format_kitti_poses(const Trajectory& trajectory);

// Planar motion between consecutive frames (docs/spec.md §2): delta_d = hypot(t.x, t.z), delta_theta =
// atan2(R[0][2], R[2][2]) of T_{i-1}^-1 T_i.
struct FrameMotion {
  double delta_d = 0.0, delta_theta = 0.0;
};
FrameMotion frame_motion(const Eigen::Isometry3d& previous, const Eigen::Isometry3d& current);

}  // namespace fusion::sim
