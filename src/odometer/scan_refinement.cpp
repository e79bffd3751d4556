// The network's motion refined by ICP where the two agree (see scan_refinement.hpp).
#include "fusion/odometer/scan_refinement.hpp"

#include <cmath>
#include <limits>

namespace fusion {

IcpResult refinement_guess(const PlanarMotion& network) {
  IcpResult g;
  g.phi = -network.delta_theta;
  g.tx = network.delta_d * std::cos(0.5 * g.phi);
  g.ty = network.delta_d * std::sin(0.5 * g.phi);
  g.motion = network;
  return g;
}

RefinedMotion refine_motion(const PlanarMotion& network, double spread_t_m, double spread_r_rad, const IcpResult& icp,
                            const ScanRefinementOptions& options) {
  RefinedMotion r;
  r.motion = network;
  r.distance2 = std::numeric_limits<double>::infinity();
  if (!icp.ok || !std::isfinite(icp.motion.delta_d) || !std::isfinite(icp.motion.delta_theta)) return r;
  const double var_net_d = refinement_translation_variance(options, spread_t_m, network.delta_d);
  const double var_net_r = spread_r_rad * spread_r_rad + options.rotation_floor_rad * options.rotation_floor_rad;
  const double diff_d = icp.motion.delta_d - network.delta_d, diff_r = icp.motion.delta_theta - network.delta_theta;
  r.distance2 = diff_d * diff_d / var_net_d + diff_r * diff_r / var_net_r;
  if (r.distance2 < options.gate) {  // false for NaN
    r.motion = icp.motion;
    r.refined = true;
  }
  return r;
}

}  // namespace fusion
