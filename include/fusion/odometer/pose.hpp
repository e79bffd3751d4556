// Rigid poses as KITTI writes them: a 3x4 row-major matrix [R | t], the implied last row being
// [0 0 0 1]. In KITTI odometry a pose is camera 0 at frame i in the frame of camera 0 at frame 0
// (docs/spec.md §2: x right, y down, z forward).
//
//   m = [ r00 r01 r02 tx ]      index  [ 0  1  2  3 ]
//       [ r10 r11 r12 ty ]             [ 4  5  6  7 ]
//       [ r20 r21 r22 tz ]             [ 8  9 10 11 ]
#pragma once

#include <array>
#include <cstddef>

namespace fusion {

struct Pose {
  std::array<double, 12> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};  // identity

  double r(std::size_t row, std::size_t col) const { return m[row * 4 + col]; }
  double t(std::size_t row) const { return m[row * 4 + 3]; }
  bool operator==(const Pose&) const = default;
};

Pose compose(const Pose& a, const Pose& b);  // a · b
Pose inverse(const Pose& a);                 // [R^T | -R^T t]
// T_rel = T_prev^-1 · T_curr: the motion from frame t-1 to frame t, in the frame of t-1.
Pose relative(const Pose& prev, const Pose& curr);

// Rotation about the camera y axis by theta (rad), translation t:
//   R = [cos 0 sin; 0 1 0; -sin 0 cos]; positive theta turns the forward axis z toward +x (right).
Pose planar_pose(double theta, double x, double y, double z);

// max |R·R^T - I| over the nine entries: 0 for an exact rotation.
double orthonormality_error(const Pose& p);

}  // namespace fusion
