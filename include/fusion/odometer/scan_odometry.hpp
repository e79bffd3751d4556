// The classical baseline an engineer would run (`fusion run icp --icp-gate`): 2D scan odometry by
// point-to-line ICP (icp_2d.hpp) with a constant-velocity prior, a plausibility gate that falls
// back to the prior, and re-initialisation after a run of rejected pairs.
//
//   prior   the last accepted velocity (m/s, rad/s) over this pair's time dt
//   match   ICP started from the prior and from the last accepted match; the one pairing more points
//   gate    accepted when ICP converged (at least min_correspondences), the motion is a road
//           vehicle's over dt (max_speed_mps, max_yaw_rate_rad_s) and it changes the prior by at most
//           max_acceleration_mps2 · dt² + gate_slack_m in Δd and max_yaw_acceleration_rad_s2 · dt² +
//           gate_slack_rad in Δθ (a car cannot change speed faster; the slack is ICP's own noise)
//   reject  the prior is integrated (outcome `prior`); after reinit_after rejected pairs in a row,
//           or on the first pair, ICP is restarted from rest and from straight motions of
//           reinit_speeds_m per pair and the plausible result with the lowest residual is taken
//           (outcome `reinitialised`), so that one wrong velocity cannot hold the odometry forever
//
// With IcpOptions::deskew, each start de-skews the scans along its own motion over one sweep
// (sweep_period_s of the pair's dt; icp_2d.hpp).
// The scans are any 3601-bin ranges: the network's layer (laser_scan.hpp) or the obstacle scan of
// every ring (obstacle_scan.hpp, the all-rings variant). Allocation-free after construction.
#pragma once

#include <array>
#include <cstddef>
#include <span>

#include "fusion/odometer/icp_2d.hpp"
#include "fusion/odometer/planar_motion.hpp"

namespace fusion {

struct ScanOdometryOptions {
  IcpOptions icp;
  double max_speed_mps = 70.0;            // 252 km/h, as OdometerConfig's
  double max_yaw_rate_rad_s = 3.14159;    // 180 deg/s
  double max_acceleration_mps2 = 20.0;      // 2 g: beyond any braking; what it rejects is ICP's gross failures
  double max_yaw_acceleration_rad_s2 = 20.0;  // into a sharp turn: 0 to 115 deg/s in 0.1 s
  double gate_slack_m = 0.1, gate_slack_rad = 0.01;
  std::size_t min_correspondences = 50;
  std::size_t reinit_after = 2;
  std::array<double, 8> reinit_speeds_m = {0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5};  // per pair, straight ahead
  double sweep_period_s = 0.1;  // one laser revolution: what IcpOptions::deskew spreads a start's motion over
};

enum class ScanMatchOutcome { matched, prior, reinitialised };

struct ScanOdometryStep {
  PlanarMotion motion;       // what to integrate
  ScanMatchOutcome outcome = ScanMatchOutcome::prior;
  IcpResult icp;             // the match from the prior (or the re-initialisation's best)
};

class ScanOdometry {
 public:
  explicit ScanOdometry(const ScanOdometryOptions& options = {}, std::size_t capacity = kLaserBins);
  // One pair: `prev` and `curr` ranges, dt > 0 s apart (a non-positive or non-finite dt integrates
  // nothing and is an outcome `prior` of zero motion).
  ScanOdometryStep step(std::span<const float> prev, std::span<const float> curr, double dt);
  void reset();  // forget the velocity: the next pair re-initialises
  const ScanOdometryOptions& options() const { return options_; }

 private:
  bool plausible(const IcpResult& m, double dt) const;

  ScanOdometryOptions options_;
  Icp2d icp_;
  double speed_mps_ = 0.0, yaw_rate_rad_s_ = 0.0;
  IcpResult last_match_;  // the last accepted match
  double last_dt_ = 0.0;  // its pair's time
  bool initialised_ = false;
  std::size_t rejected_ = 0;
};

}  // namespace fusion
