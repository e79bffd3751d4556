// Scan refinement (beyond the paper): the network's motion for a frame pair, refined by the scan
// matcher (icp_2d.hpp) started from it, kept only where the two agree.
//
//   guess   phi = -delta_theta, (tx, ty) = delta_d (cos(phi / 2), sin(phi / 2)): the network's
//           motion along its chord, in the previous velodyne frame
//   match   Icp2d::match(previous layer, current layer, guess)
//   gate    z_d = (delta_d_icp - delta_d_net) / hypot(spread_t, translation_floor_m,
//                                                     translation_floor_fraction * delta_d_net)
//           z_theta = (delta_theta_icp - delta_theta_net) / hypot(spread_r, rotation_floor_rad)
//           the ICP motion replaces the network's when ICP converged (ok) and z_d² + z_theta² < gate;
//           otherwise the network's motion stands (ICP lost or in a wrong minimum: a highway with
//           nothing beside the road, a scan that barely overlaps the previous one)
//
// The spreads are the heads' own (ordinal_spread in metres and radians): a head that is unsure
// lets ICP move further. The floors and the gate are fixed constants, chosen before any
// measurement (docs/results.md): 0.03 m, 0.001 rad (0.057°), 9 (3 σ in one coordinate).
#pragma once

#include "fusion/odometer/icp_2d.hpp"
#include "fusion/odometer/options.hpp"  // ScanRefinementOptions
#include "fusion/odometer/planar_motion.hpp"

namespace fusion {

struct RefinedMotion {
  PlanarMotion motion;       // what the frame integrates: ICP's when refined, else the network's
  bool refined = false;
  double distance2 = 0.0;    // z_d² + z_theta² (infinite when ICP did not converge)
};

// The ICP starting point for a network motion.
IcpResult refinement_guess(const PlanarMotion& network);

// The gate above. spread_t_m, spread_r_rad: the heads' spreads (>= 0).
RefinedMotion refine_motion(const PlanarMotion& network, double spread_t_m, double spread_r_rad, const IcpResult& icp,
                            const ScanRefinementOptions& options = {});

}  // namespace fusion
