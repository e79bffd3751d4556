// The gated scan-odometry baseline (see scan_odometry.hpp).
#include "fusion/odometer/scan_odometry.hpp"

#include <cmath>
#include <limits>

#include "fusion/odometer/scan_refinement.hpp"

namespace fusion {

ScanOdometry::ScanOdometry(const ScanOdometryOptions& options, std::size_t capacity)
    : options_(options), icp_(options.icp, capacity) {}

void ScanOdometry::reset() {
  speed_mps_ = yaw_rate_rad_s_ = 0.0;
  initialised_ = false;
  rejected_ = 0;
  last_match_ = IcpResult{};
  last_dt_ = 0.0;
}

bool ScanOdometry::plausible(const IcpResult& m, double dt) const {
  const double d = m.motion.delta_d, th = m.motion.delta_theta;
  return m.ok && m.correspondences >= options_.min_correspondences && std::isfinite(d) && std::isfinite(th) &&
         d <= options_.max_speed_mps * dt && std::abs(th) <= options_.max_yaw_rate_rad_s * dt;
}

ScanOdometryStep ScanOdometry::step(std::span<const float> prev, std::span<const float> curr, double dt) {
  ScanOdometryStep r;
  if (!(dt > 0.0) || !std::isfinite(dt)) return r;
  const PlanarMotion prior{speed_mps_ * dt, yaw_rate_rad_s_ * dt};
  // One sweep's share of a start's motion (de-skewing): of this pair's for the prior and the
  // re-initialisation's starts, of the last match's pair for the last match.
  const double share = options_.sweep_period_s / dt;
  const double last_share = last_dt_ > 0.0 ? options_.sweep_period_s / last_dt_ : share;
  r.motion = prior;
  bool accepted = false;
  if (initialised_) {
    // From the prior, and from the last match itself (its own tx, ty, phi): the one that pairs more
    // points is gated.
    r.icp = icp_.match(prev, curr, refinement_guess(prior), share);
    const IcpResult again = icp_.match(prev, curr, last_match_, last_share);
    if (again.ok && (!r.icp.ok || again.correspondences > r.icp.correspondences)) r.icp = again;
    const double gate_d = options_.max_acceleration_mps2 * dt * dt + options_.gate_slack_m;
    const double gate_r = options_.max_yaw_acceleration_rad_s2 * dt * dt + options_.gate_slack_rad;
    if (plausible(r.icp, dt) && std::abs(r.icp.motion.delta_d - prior.delta_d) <= gate_d &&
        std::abs(r.icp.motion.delta_theta - prior.delta_theta) <= gate_r) {
      r.motion = r.icp.motion;
      r.outcome = ScanMatchOutcome::matched;
      accepted = true;
    }
  }
  if (!accepted && (!initialised_ || ++rejected_ >= options_.reinit_after)) {
    // Restart from the prior, from rest and from straight motions: the plausible match that pairs
    // the most points wins (a wrong minimum pairs fewer), the lower residual among equals.
    IcpResult best;
    bool found = false;
    auto consider = [&](const PlanarMotion& start) {
      const IcpResult m = icp_.match(prev, curr, refinement_guess(start), share);
      if (plausible(m, dt) && (!found || m.correspondences > best.correspondences ||
                               (m.correspondences == best.correspondences && m.rms_m < best.rms_m))) {
        best = m;
        found = true;
      }
    };
    if (initialised_) consider(prior);
    for (double d : options_.reinit_speeds_m) consider(PlanarMotion{d, 0.0});
    if (initialised_) {  // and from the last accepted match itself
      const IcpResult m = icp_.match(prev, curr, last_match_, last_share);
      if (plausible(m, dt) && (!found || m.correspondences > best.correspondences ||
                               (m.correspondences == best.correspondences && m.rms_m < best.rms_m))) {
        best = m;
        found = true;
      }
    }
    if (found) {
      r.icp = best;
      r.motion = best.motion;
      r.outcome = ScanMatchOutcome::reinitialised;
      accepted = true;
    }
  }
  if (accepted) {
    last_match_ = r.icp;
    last_dt_ = dt;
    speed_mps_ = r.motion.delta_d / dt;
    yaw_rate_rad_s_ = r.motion.delta_theta / dt;
    initialised_ = true;
    rejected_ = 0;
  }
  return r;
}

}  // namespace fusion
