// A 2D test world for the scan matcher: a walled yard with four boxes, and the 3601-bin layer
// (docs/spec.md §3) ray-cast from a pose in it, at one instant or along a laser's sweep. Shared by test_icp_2d.cpp and test_scan_refinement.cpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "fusion/odometer/laser_scan.hpp"

namespace fusion::test_support {

struct Segment {
  double x0, y0, x1, y1;
};

inline std::vector<Segment> yard() {
  std::vector<Segment> w = {{-15, -10, 25, -10}, {25, -10, 25, 12}, {25, 12, -15, 12}, {-15, 12, -15, -10}};
  for (auto [cx, cy, h] : std::vector<std::array<double, 3>>{{5, 4, 0.8}, {12, -5, 1.2}, {-6, -4, 0.6}, {18, 6, 1.0}}) {
    w.push_back({cx - h, cy - h, cx + h, cy - h});
    w.push_back({cx + h, cy - h, cx + h, cy + h});
    w.push_back({cx + h, cy + h, cx - h, cy + h});
    w.push_back({cx - h, cy + h, cx - h, cy - h});
  }
  return w;
}

// The range along azimuth a (world frame) from (x, y) to the nearest segment, 0 beyond 80 m.
inline float ray_range(const std::vector<Segment>& world, double x, double y, double a) {
  const double dx = std::cos(a), dy = std::sin(a);
  double best = 1e9;
  for (const Segment& s : world) {
    const double ex = s.x1 - s.x0, ey = s.y1 - s.y0;
    const double den = dx * ey - dy * ex;
    if (std::fabs(den) < 1e-12) continue;
    const double t = ((s.x0 - x) * ey - (s.y0 - y) * ex) / den;
    const double u = ((s.x0 - x) * dy - (s.y0 - y) * dx) / den;
    if (t > 0 && u >= 0 && u <= 1) best = std::min(best, t);
  }
  return best < 80 ? float(best) : 0.0f;
}

// Ranges [3601] seen from (x, y, heading phi), bins of 0.1° as the pre-processing makes them.
inline std::vector<float> cast(const std::vector<Segment>& world, double x, double y, double phi) {
  std::vector<float> r(kLaserBins, 0.0f);
  for (std::size_t b = 0; b < kLaserBins; ++b) r[b] = ray_range(world, x, y, phi + double(b) * 0.1 * M_PI / 180.0);
  return r;
}

// The same layer measured along a clockwise sweep, as a spinning laser does (icp_2d.hpp,
// "De-skewing"): bin b, at azimuth a in (-180°, 180°], is cast from the pose at tau = -a / 360° of a
// frame from the frame time, the sensor moving by (tx, ty, phi) per frame in its own frame:
//   pose(tau) = (x, y, phi0) o (tau tx, tau ty, tau phi)
inline std::vector<float> cast_swept(const std::vector<Segment>& world, double x, double y, double phi0, double tx,
                                     double ty, double phi) {
  std::vector<float> r(kLaserBins, 0.0f);
  for (std::size_t b = 0; b < kLaserBins; ++b) {
    const double deg = double(b) * 0.1;
    const double tau = -(deg <= 180.0 ? deg : deg - 360.0) / 360.0;
    const double c = std::cos(phi0), s = std::sin(phi0);
    const double px = x + tau * (c * tx - s * ty), py = y + tau * (s * tx + c * ty);
    r[b] = ray_range(world, px, py, phi0 + tau * phi + deg * M_PI / 180.0);  // bin b's ray from pose(tau)
  }
  return r;
}

}  // namespace fusion::test_support
