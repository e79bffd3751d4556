// Point-to-line ICP between two binned scans (see icp_2d.hpp). Neighbours are found on a uniform
// grid of the previous scan's points (cells of max_correspondence_m), so each iteration is linear
// in the number of points.
#include "fusion/data/icp_2d.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <unordered_map>

#include "fusion/odometer/laser_scan.hpp"

namespace fusion {
namespace {

struct ScanPoints {
  std::vector<Eigen::Vector2d> p;
  std::vector<std::size_t> bin;  // azimuth bin of each point, increasing
};

ScanPoints to_points(std::span<const float> ranges, const IcpOptions& o) {
  ScanPoints s;
  constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
  for (std::size_t b = 0; b < ranges.size(); ++b) {
    const double r = ranges[b];
    if (!(r >= o.min_range_m && r <= o.max_range_m)) continue;
    const double a = double(b) * kLaserBinWidthDeg * kDegToRad;
    s.p.emplace_back(r * std::cos(a), r * std::sin(a));
    s.bin.push_back(b);
  }
  return s;
}

long long cell_key(long long cx, long long cy) { return (cx << 32) ^ (cy & 0xffffffffLL); }

}  // namespace

IcpResult Icp2d::match(std::span<const float> prev, std::span<const float> curr, const IcpResult& guess) {
  const ScanPoints q = to_points(prev, options_), c = to_points(curr, options_);
  IcpResult res = guess;
  res.ok = false;
  res.iterations = 0;
  if (q.p.size() < 10 || c.p.size() < 10) return res;
  const double cell = options_.max_correspondence_m;
  std::unordered_map<long long, std::vector<std::size_t>> grid;
  grid.reserve(q.p.size());
  for (std::size_t i = 0; i < q.p.size(); ++i)
    grid[cell_key(std::llround(std::floor(q.p[i].x() / cell)), std::llround(std::floor(q.p[i].y() / cell)))].push_back(i);

  double tx = guess.tx, ty = guess.ty, phi = guess.phi;
  for (int it = 0; it < options_.max_iterations; ++it) {
    const Eigen::Rotation2Dd rot(phi);
    const Eigen::Matrix2d R = rot.toRotationMatrix();
    const Eigen::Vector2d t(tx, ty);
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    std::size_t pairs = 0;
    double sq = 0.0;
    for (const Eigen::Vector2d& pc : c.p) {
      const Eigen::Vector2d p = R * pc + t;
      const long long cx = std::llround(std::floor(p.x() / cell)), cy = std::llround(std::floor(p.y() / cell));
      std::size_t best = SIZE_MAX;
      double best_d2 = cell * cell;
      for (long long dx = -1; dx <= 1; ++dx)
        for (long long dy = -1; dy <= 1; ++dy) {
          const auto found = grid.find(cell_key(cx + dx, cy + dy));
          if (found == grid.end()) continue;
          for (std::size_t j : found->second) {
            const double d2 = (q.p[j] - p).squaredNorm();
            if (d2 < best_d2) {
              best_d2 = d2;
              best = j;
            }
          }
        }
      if (best == SIZE_MAX) continue;
      // The line through the nearest point and its neighbour along the scan (the closer one).
      std::size_t other = SIZE_MAX;
      double other_d2 = 4.0 * cell * cell;
      for (std::size_t j : {best - 1, best + 1}) {
        if (j >= q.p.size() || (j < best ? q.bin[best] - q.bin[j] : q.bin[j] - q.bin[best]) > 20) continue;
        const double d2 = (q.p[j] - q.p[best]).squaredNorm();
        if (d2 > 1e-12 && d2 < other_d2) {
          other_d2 = d2;
          other = j;
        }
      }
      if (other == SIZE_MAX) continue;
      const Eigen::Vector2d dir = (q.p[other] - q.p[best]).normalized();
      const Eigen::Vector2d n(-dir.y(), dir.x());
      const double e = n.dot(p - q.p[best]);
      // d p / d phi = R' pc = (-(R pc).y, (R pc).x)
      const Eigen::Vector2d rp = R * pc;
      const Eigen::Vector3d J(n.x(), n.y(), n.dot(Eigen::Vector2d(-rp.y(), rp.x())));
      H += J * J.transpose();
      g += J * e;
      sq += e * e;
      ++pairs;
    }
    res.iterations = it + 1;
    res.correspondences = pairs;
    res.rms_m = pairs ? std::sqrt(sq / double(pairs)) : 0.0;
    if (pairs < 10) break;
    const Eigen::Vector3d step = H.ldlt().solve(-g);
    if (!step.allFinite()) break;
    tx += step.x();
    ty += step.y();
    phi += step.z();
    res.ok = true;
    if (step.norm() < options_.convergence) break;
  }
  res.tx = tx;
  res.ty = ty;
  res.phi = phi;
  res.motion = PlanarMotion{std::hypot(tx, ty), -phi};
  return res;
}

}  // namespace fusion
