// Ground-truth planar motion between frames (docs/spec.md §2, §6) and the pose integration (docs/spec.md §7).
//
//   poses [N] --relative--> T_rel [N-1] --planar_motion--> (delta_d, delta_theta) [N-1]
//            delta_d = hypot(t.x, t.z), delta_theta = atan2(R[0][2], R[2][2])   of T_{t-1}^-1 T_t
//   (delta_d, delta_theta) [N-1] --integrate_motions--> poses [N], starting at the identity:
//            theta_t = theta_{t-1} + delta_theta
//            x_t = x_{t-1} + delta_d sin(theta_{t-1} + delta_theta / 2)
//            z_t = z_{t-1} + delta_d cos(theta_{t-1} + delta_theta / 2)
//            pose_t = [rot_y(theta_t) | (x_t, 0, z_t)]
//
// The integration moves along the chord of a constant-curvature arc, so a planar trajectory whose
// heading is tangent to circular arcs between frames is recovered exactly (up to float error); a
// 3D trajectory loses its height, pitch and roll. Units: metres, radians.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "fusion/model/model_config.hpp"
#include "fusion/odometer/pose.hpp"

namespace fusion {

struct PlanarMotion {
  double delta_d = 0.0;      // m, >= 0
  double delta_theta = 0.0;  // rad, positive turns right (toward camera +x)
};

// The planar part of one relative pose.
PlanarMotion planar_motion(const Pose& rel);
// One motion per consecutive pair: [N] poses -> [N-1] motions (empty for N < 2).
std::vector<PlanarMotion> ground_truth_motions(std::span<const Pose> poses);

// The ordinal classes of one motion (docs/spec.md §6): clamp(floor((v - lo) / width), 0, K - 1) per head.
struct MotionClasses {
  std::uint32_t translation = 0;  // class of delta_d
  std::uint32_t rotation = 0;     // class of delta_theta
};
MotionClasses motion_classes(const PlanarMotion& motion, const OrdinalBins& translation, const OrdinalBins& rotation);

// docs/spec.md §7, one frame at a time; starts at the identity (or at a given planar state).
class PlanarIntegrator {
 public:
  PlanarIntegrator() = default;
  PlanarIntegrator(double theta, double x, double z) : theta_(theta), x_(x), z_(z) {}

  // Advances by one motion and returns the new pose.
  Pose step(const PlanarMotion& motion);
  Pose pose() const { return planar_pose(theta_, x_, 0.0, z_); }
  double theta() const { return theta_; }
  double x() const { return x_; }
  double z() const { return z_; }

 private:
  double theta_ = 0.0, x_ = 0.0, z_ = 0.0;
};

// [N-1] motions -> [N] poses, the first the identity.
std::vector<Pose> integrate_motions(std::span<const PlanarMotion> motions);

}  // namespace fusion
