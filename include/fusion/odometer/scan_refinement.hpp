// Scan refinement (beyond the paper): the network's motion for a frame pair, refined by the scan
// matcher (icp_2d.hpp) started from it, kept only where the two agree.
//
//   guess   phi = -delta_theta, (tx, ty) = delta_d (cos(phi / 2), sin(phi / 2)): the network's
//           motion along its chord, in the previous velodyne frame
//   match   Icp2d::match(previous layer, current layer, guess)
//   gate    z_d = (delta_d_icp - delta_d_net) / hypot(spread_t, translation_floor_m)
//           z_theta = (delta_theta_icp - delta_theta_net) / hypot(spread_r, rotation_floor_rad)
//           the ICP motion replaces the network's when ICP converged (ok) and z_d² + z_theta² < gate;
//           otherwise the network's motion stands (ICP lost or in a wrong minimum: a highway with
//           nothing beside the road, a scan that barely overlaps the previous one)
//
// The spreads are the heads' own (ordinal_spread in metres and radians): a head that is unsure
// lets ICP move further. The floors and the gate are fixed constants, set a priori, not fitted to
// any measurement (docs/results.md): 0.03 m, 0.001 rad (0.057°), 9 (3 σ in one coordinate).
//
// combination:
//   replace    the gate above; ICP's motion replaces the network's
//   weighted   each coordinate is the inverse-variance mean of the two, with the network's variance
//              s_net² = spread² + floor² and ICP's s_icp² = (icp_sigma_scale · σ_icp)², σ_icp from
//              ICP's Gauss-Newton covariance (IcpResult::variance_d / variance_theta): along a
//              direction the scene does not constrain (a corridor) ICP's variance is large and the
//              network's value stands; the gate reads z = Δ / sqrt(s_net² + s_icp²) per coordinate.
//              icp_sigma_scale: the Gauss-Newton σ is far too small for ICP's real error
//              (correspondence errors are correlated); the scale is measured on laser-only training
//              trajectories in worlds of their own (docs/results.md).
//   weighted_heading  replace's gate and replace's distance, the heading the inverse-variance mean as
//              in weighted.
#pragma once

#include <cstdint>

#include "fusion/odometer/icp_2d.hpp"
#include "fusion/odometer/planar_motion.hpp"

namespace fusion {

enum class RefinementCombination : std::uint8_t { replace = 0, weighted = 1, weighted_heading = 2 };

struct ScanRefinementOptions {
  double translation_floor_m = 0.03;
  double rotation_floor_rad = 0.001;
  double gate = 9.0;  // on z_d² + z_theta²
  RefinementCombination combination = RefinementCombination::replace;
  double icp_sigma_scale = 1.0;  // weighted: ICP's σ = this x its Gauss-Newton σ
};

struct RefinedMotion {
  PlanarMotion motion;       // what the frame integrates: ICP's (replace) or the mean (weighted) when refined, else the network's
  bool refined = false;
  double distance2 = 0.0;    // z_d² + z_theta² (infinite when ICP did not converge)
};

// The ICP starting point for a network motion.
IcpResult refinement_guess(const PlanarMotion& network);

// The gate above. spread_t_m, spread_r_rad: the heads' spreads (>= 0).
RefinedMotion refine_motion(const PlanarMotion& network, double spread_t_m, double spread_r_rad, const IcpResult& icp,
                            const ScanRefinementOptions& options = {});

}  // namespace fusion
