// 2D scan matching by point-to-line ICP (Censi's PLICP without the closed form) on the same laser
// layer the network sees. Two users: the classical baseline (`fusion run icp`, each pair started
// from the previous motion) and the Odometer's refinement (scan_refinement.hpp, each pair started
// from the network's motion).
//
//   scans [3601] mean ranges (0 = empty) -> 2D points in the velodyne frame (x forward, y left),
//   p = r (cos a, sin a), a = bin * 0.1°
//   find (R(phi), t) with prev ≈ R · curr + t: for each current point, the nearest previous point
//   and its neighbour along the scan give a line; Gauss-Newton on sum (n · (R p + t - q))^2 with
//   outliers beyond max_correspondence_m dropped; iterate from the guess.
//   (R, t) is the current velodyne pose in the previous one, so delta_d = |t| and
//   delta_theta = -phi (the spec's delta_theta turns right, velodyne yaw turns left).
// The lever arm between the velodyne and camera 0 is ignored (a few mm per frame when turning).
//
// De-skewing (IcpOptions::deskew). A spinning laser measures each point from where the sensor is at
// that instant, and raw scans (KITTI's, the simulator's) are not motion-compensated. The laser spins
// clockwise seen from above and faces forward at the frame time, so a point at azimuth a in
// (-180°, 180°] was measured tau(a) = -a / 360° of a frame from it (the rear-left half a frame
// before, the rear-right half a frame after). With the guess (R(phi), t) as the motion over one
// frame, both scans' points are moved to their frame-time sensor pose, to first order in tau:
//   p <- R(tau s phi) p + tau s t
// where s (`sweep_share`) is the share of the guess's motion that one sweep spans: 1 for
// consecutive frames, 1/2 for a pair across one missing frame (a sweep lasts one frame period
// whatever the pair's time). At 25 m/s it moves the rear points by up to 1.25 m. Without it, the
// distortion of the two scans does not cancel where the scene is not symmetric about the car, and
// ICP's heading takes a steady bias (docs/results.md, "De-skewing the scans").
//
// Allocation-free after construction (the Odometer calls it inside push): the points of both scans
// and the neighbour grid (an open-addressing table of cells of max_correspondence_m) live in
// buffers sized for `capacity` bins. A longer scan is refused with std::invalid_argument.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "fusion/odometer/laser_scan.hpp"
#include "fusion/odometer/options.hpp"  // IcpOptions
#include "fusion/odometer/planar_motion.hpp"

namespace fusion {

struct IcpResult {
  double tx = 0.0, ty = 0.0, phi = 0.0;  // velodyne frame: current pose in the previous one
  PlanarMotion motion;                    // the spec's (delta_d, delta_theta)
  int iterations = 0;
  std::size_t correspondences = 0;  // at the last iteration
  double rms_m = 0.0;               // point-to-line residual at the last iteration
  bool ok = false;                  // enough correspondences (>= 10) to trust the estimate
  // The Gauss-Newton covariance of (tx, ty, phi), row-major 3x3: rms_m² · H⁻¹ with H = Σ J Jᵀ of the
  // last iteration. Large along a direction the scene does not constrain (a corridor's axis); all
  // zero when not ok. The Odometer reports it (Estimate::sigma_d_icp, sigma_theta_icp).
  double covariance[9] = {};
  // Its projections on the spec's motion: the variance of delta_d = |t| (along t / |t|; the larger
  // eigenvalue of the translation block when |t| < 1 mm) and of delta_theta (= phi's).
  double variance_d() const;
  double variance_theta() const { return covariance[8]; }
};

class Icp2d {
 public:
  explicit Icp2d(const IcpOptions& options = {}, std::size_t capacity = kLaserBins);
  // Matches scan `curr` against `prev` (each at most `capacity` ranges), starting from `guess`;
  // with IcpOptions::deskew, both scans de-skewed along `sweep_share` x the guess's motion (above;
  // a share that is not finite and positive de-skews nothing).
  IcpResult match(std::span<const float> prev, std::span<const float> curr, const IcpResult& guess = {},
                  double sweep_share = 1.0);
  std::size_t memory_bytes() const;  // its buffers
  const IcpOptions& options() const { return options_; }

 private:
  struct Points {
    std::vector<double> x, y;
    std::vector<std::uint32_t> bin;  // azimuth bin of each point, increasing
    std::size_t size = 0;
  };
  // The ranges' points, de-skewed along (tx, ty, phi), the motion over one sweep, when options_.deskew.
  void to_points(std::span<const float> ranges, double tx, double ty, double phi, Points& out) const;
  void build_grid();                                      // cells of prev_
  std::uint32_t cell_head(std::int64_t key) const;        // first point of a cell, or kNone

  static constexpr std::uint32_t kNone = 0xffffffffu;
  IcpOptions options_;
  std::size_t capacity_;
  std::vector<double> cos_, sin_;  // of each bin's azimuth
  std::vector<double> sweep_time_;  // tau of each bin, in frames (de-skewing)
  Points prev_, curr_;
  // The grid: slot -> (key, first and last point of the cell); next_[point] chains a cell's points
  // in scan order. A slot is live when its generation is the current one.
  std::vector<std::int64_t> slot_key_;
  std::vector<std::uint32_t> slot_head_, slot_tail_, slot_generation_, next_;
  std::uint32_t generation_ = 0;
  std::size_t slot_mask_ = 0;
};

}  // namespace fusion
