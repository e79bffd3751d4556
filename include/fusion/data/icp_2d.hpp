// The classical baseline: 2D scan matching by point-to-line ICP (Censi's PLICP without the
// closed form) on the same laser layer the network sees, in Eigen.
//
//   scans [3601] mean ranges (0 = empty) -> 2D points in the velodyne frame (x forward, y left),
//   p = r (cos a, sin a), a = bin * 0.1°
//   find (R(phi), t) with prev ≈ R · curr + t: for each current point, the nearest previous point
//   and its neighbour along the scan give a line; Gauss-Newton on sum (n · (R p + t - q))^2 with
//   outliers beyond max_correspondence_m dropped; iterate from the previous frame's motion.
//   (R, t) is the current velodyne pose in the previous one, so delta_d = |t| and
//   delta_theta = -phi (the spec's delta_theta turns right, velodyne yaw turns left).
// The lever arm between the velodyne and camera 0 is ignored (a few mm per frame when turning).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "fusion/odometer/planar_motion.hpp"

namespace fusion {

struct IcpOptions {
  int max_iterations = 30;
  double max_correspondence_m = 1.0;  // pairs farther apart are outliers
  double min_range_m = 1.0;           // ranges below (the car itself) are ignored
  double max_range_m = 80.0;
  double convergence = 1e-6;          // stop when the update is this small (m, rad)
};

struct IcpResult {
  double tx = 0.0, ty = 0.0, phi = 0.0;  // velodyne frame: current pose in the previous one
  PlanarMotion motion;                    // the spec's (delta_d, delta_theta)
  int iterations = 0;
  std::size_t correspondences = 0;  // at the last iteration
  double rms_m = 0.0;               // point-to-line residual at the last iteration
  bool ok = false;                  // enough correspondences (>= 10) to trust the estimate
};

class Icp2d {
 public:
  explicit Icp2d(const IcpOptions& options = {}) : options_(options) {}
  // Matches scan `curr` against `prev` (each [3601] ranges), starting from `guess`.
  IcpResult match(std::span<const float> prev, std::span<const float> curr, const IcpResult& guess = {});

 private:
  IcpOptions options_;
};

}  // namespace fusion
