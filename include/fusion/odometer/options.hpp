// The option structs and sizes of the odometer layer that the embedding API (odometer.hpp) holds:
// the laser layer (laser_scan.hpp), ICP (icp_2d.hpp), the refinement gate (scan_refinement.hpp)
// and the pre-processed input sizes (laser_scan.hpp, area_resize.hpp). Those headers include this
// one; it includes nothing of the project, so OdometerConfig comes without the pre-processing,
// the matcher or the network.
#pragma once

#include <cstddef>

namespace fusion {

// The laser layer: bins of 0.1° over [0°, 360°] (docs/spec.md §3); LaserScanView::ranges takes
// kLaserBins of them.
inline constexpr std::size_t kLaserBins = 3601;
inline constexpr double kLaserBinWidthDeg = 0.1;

// The CNN-Cam input (W x H) that area_resize.hpp resizes to (docs/spec.md §4).
inline constexpr std::size_t kCameraInputWidth = 416;
inline constexpr std::size_t kCameraInputHeight = 128;

// Laser pre-processing (laser_scan.hpp).
struct LaserOptions {
  int layer = -1;  // ring index in point order (0 = first ring stored); -1: median elevation closest to 0°
  // The sensor's range (HDL-64E: 120 m, 0.9 m; the simulator's too), on the horizontal range.
  double max_range_m = 120.0;
  double min_range_m = 0.9;
};

// Point-to-line ICP (icp_2d.hpp).
struct IcpOptions {
  int max_iterations = 30;
  double max_correspondence_m = 1.0;  // pairs farther apart are outliers
  double min_range_m = 1.0;           // ranges below (the car itself) are ignored
  double max_range_m = 80.0;
  double convergence = 1e-6;          // stop when the update is this small (m, rad)
  // Each point moved to the frame-time sensor pose along the match's starting motion before
  // matching (icp_2d.hpp, "De-skewing"): a spinning laser's raw scan is measured along its sweep.
  // On by default, chosen on the validation worlds (docs/results.md, "De-skewing the scans"); off
  // for scans that are motion-compensated already.
  bool deskew = true;
};

// The gate of the ICP refinement (scan_refinement.hpp).
struct ScanRefinementOptions {
  double translation_floor_m = 0.03;
  // A share of the network's distance added to the translation floor (in quadrature): the network's
  // error grows with speed, faster than its ordinal spread says beyond the speeds it saw most.
  double translation_floor_fraction = 0.05;
  double rotation_floor_rad = 0.001;
  double gate = 9.0;  // on z_d² + z_theta²
};

// The variance that the gate divides a translation difference by (scan_refinement.hpp).
inline double refinement_translation_variance(const ScanRefinementOptions& o, double spread_t_m,
                                              double network_delta_d_m) noexcept {
  const double relative = o.translation_floor_fraction * network_delta_d_m;
  return spread_t_m * spread_t_m + o.translation_floor_m * o.translation_floor_m + relative * relative;
}

}  // namespace fusion
