// The obstacle scan (beyond the paper; docs/results.md): what the ICP baseline matches
// with `fusion run icp --icp-scan all-rings` instead of the networks' one horizontal layer. Every
// return of the whole Velodyne scan (all its rings) between min_height_m and max_height_m above
// the road, projected on the horizontal plane: guard rails, their posts, curbs' tops, parked cars,
// poles and walls, without the road itself (rings hitting the road draw circles that move with
// the car and would pull ICP to zero motion).
//
//   points [N][4] (x, y, z, reflectance; velodyne frame: x forward, y left, z up)
//   road   the plane z = a x + b y + c fitted to the points near the previous fit, starting from
//          the flat road sensor_height_m below the sensor (a = b = 0, c = -sensor_height_m), twice,
//          each time by least squares over the points within ground_band_m[i] of the current plane
//          at horizontal ranges [ground_min_range_m, ground_max_range_m]; kept only when it has
//          at least min_ground_points points and tilts less than max_tilt (else the flat road)
//   out    [3601] bins of 0.1° (azimuth atan2(y, x) in [0°, 360°), bin = round(azimuth / 0.1°) as
//          docs/spec.md §3): the nearest horizontal range of the points with height above the road in
//          [min_height_m, max_height_m] and horizontal range in [min_range_m, max_range_m]; 0 empty
//
// Allocation-free; non-finite points are skipped.
#pragma once

#include <cstddef>
#include <span>

namespace fusion {

struct ObstacleScanOptions {
  double sensor_height_m = 1.73;  // KITTI's velodyne above the road (and the simulator's)
  double min_height_m = 0.3;      // above the fitted road
  double max_height_m = 3.0;
  double min_range_m = 2.0, max_range_m = 60.0;  // horizontal
  double ground_band_m[2] = {0.4, 0.15};
  double ground_min_range_m = 3.0, ground_max_range_m = 30.0;
  std::size_t min_ground_points = 200;
  double max_tilt = 0.1;  // |a|, |b| of the road plane (a 10 % grade or roll against the sensor)
};

struct ObstacleScanStats {
  std::size_t points_read = 0;     // finite points
  std::size_t ground_points = 0;   // in the last fit
  bool road_fitted = false;        // false: the flat road was used
  double road[3] = {0.0, 0.0, 0.0};  // a, b, c of z = a x + b y + c
  std::size_t bins_filled = 0;
};

// out.size() must be kLaserBins (laser_scan.hpp); a bad size is a programming error (std::invalid_argument).
ObstacleScanStats obstacle_scan(std::span<const float> points, std::span<float> out,
                                const ObstacleScanOptions& options = {});

}  // namespace fusion
