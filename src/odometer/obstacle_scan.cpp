// The obstacle scan: the road plane fitted, then the returns above it binned by azimuth
// (see obstacle_scan.hpp).
#include "fusion/odometer/obstacle_scan.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "fusion/odometer/laser_scan.hpp"
#include "solve_symmetric3.hpp"

namespace fusion {
ObstacleScanStats obstacle_scan(std::span<const float> points, std::span<float> out, const ObstacleScanOptions& o) {
  if (out.size() != kLaserBins)
    throw std::invalid_argument("obstacle_scan: expected an output of " + std::to_string(kLaserBins) + " bins, found " +
                                std::to_string(out.size()));
  ObstacleScanStats st;
  double a = 0.0, b = 0.0, c = -o.sensor_height_m;
  const std::size_t n = points.size() / 4;
  for (double band : o.ground_band_m) {
    double m[9] = {}, v[3] = {};
    std::size_t count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double x = points[4 * i], y = points[4 * i + 1], z = points[4 * i + 2];
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
      const double r = std::hypot(x, y);
      if (r < o.ground_min_range_m || r > o.ground_max_range_m || std::fabs(z - (a * x + b * y + c)) > band) continue;
      const double f[3] = {x, y, 1.0};
      for (int p = 0; p < 3; ++p) {
        for (int q = 0; q < 3; ++q) m[3 * p + q] += f[p] * f[q];
        v[p] += f[p] * z;
      }
      ++count;
    }
    double s[3];
    if (count < o.min_ground_points || !detail::solve_symmetric3(m, v, s) || std::fabs(s[0]) > o.max_tilt || std::fabs(s[1]) > o.max_tilt) {
      a = 0.0, b = 0.0, c = -o.sensor_height_m;  // the flat road: no fit to trust
      st.road_fitted = false;
      st.ground_points = count;
      break;
    }
    a = s[0], b = s[1], c = s[2];
    st.road_fitted = true;
    st.ground_points = count;
  }
  st.road[0] = a, st.road[1] = b, st.road[2] = c;

  std::fill(out.begin(), out.end(), 0.0f);
  constexpr double kRadToBin = 180.0 / 3.14159265358979323846 / kLaserBinWidthDeg;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = points[4 * i], y = points[4 * i + 1], z = points[4 * i + 2];
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
    ++st.points_read;
    const double r = std::hypot(x, y);
    if (r < o.min_range_m || r > o.max_range_m) continue;
    const double h = z - (a * x + b * y + c);
    if (h < o.min_height_m || h > o.max_height_m) continue;
    double az = std::atan2(y, x) * kRadToBin;  // in bins, (-1800, 1800]
    if (az < 0.0) az += 3600.0;
    const auto bin = static_cast<std::size_t>(std::lround(az));  // 0 .. 3600
    float& slot = out[bin < kLaserBins ? bin : kLaserBins - 1];
    if (slot == 0.0f || float(r) < slot) slot = float(r);
  }
  for (float v : out) st.bins_filled += v > 0.0f;
  return st;
}

}  // namespace fusion
