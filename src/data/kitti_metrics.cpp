// KITTI odometry metrics (see kitti_metrics.hpp), written from the devkit's definitions.
#include "fusion/data/kitti_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "fusion/odometer/planar_motion.hpp"

namespace fusion {
namespace {

constexpr double kLengths[] = {100, 200, 300, 400, 500, 600, 700, 800};
constexpr std::size_t kStep = 10;
constexpr double kPi = 3.14159265358979323846;

std::vector<double> path_distances(std::span<const Pose> poses) {
  std::vector<double> d(poses.size(), 0.0);
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const double dx = poses[i].t(0) - poses[i - 1].t(0);
    const double dy = poses[i].t(1) - poses[i - 1].t(1);
    const double dz = poses[i].t(2) - poses[i - 1].t(2);
    d[i] = d[i - 1] + std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  return d;
}

double rotation_error(const Pose& e) {
  const double d = 0.5 * (e.r(0, 0) + e.r(1, 1) + e.r(2, 2) - 1.0);
  return std::acos(std::max(std::min(d, 1.0), -1.0));
}

double translation_error(const Pose& e) { return std::sqrt(e.t(0) * e.t(0) + e.t(1) * e.t(1) + e.t(2) * e.t(2)); }

}  // namespace

std::vector<SegmentError> kitti_segment_errors(std::span<const Pose> gt, std::span<const Pose> est) {
  if (gt.size() != est.size())
    throw std::invalid_argument("kitti metrics: expected as many estimated poses as ground-truth poses (" +
                                std::to_string(gt.size()) + "), found " + std::to_string(est.size()));
  const std::vector<double> dist = path_distances(gt);
  std::vector<SegmentError> out;
  for (std::size_t first = 0; first < gt.size(); first += kStep) {
    for (double length : kLengths) {
      std::size_t last = first;
      while (last < gt.size() && !(dist[last] > dist[first] + length)) ++last;
      if (last >= gt.size()) continue;
      const Pose delta_gt = relative(gt[first], gt[last]);
      const Pose delta_est = relative(est[first], est[last]);
      const Pose error = relative(delta_est, delta_gt);  // delta_est^-1 delta_gt
      out.push_back({first, length, translation_error(error) / length, rotation_error(error) / length});
    }
  }
  return out;
}

DriftScore mean_drift(std::span<const SegmentError> segments) {
  DriftScore s;
  s.segments = segments.size();
  if (segments.empty()) return s;
  double t = 0.0, r = 0.0;
  for (const SegmentError& e : segments) {
    t += e.t_err;
    r += e.r_err;
  }
  s.t_rel = 100.0 * t / double(segments.size());
  s.r_rel = r / double(segments.size()) * 180.0 / kPi * 100.0;
  return s;
}

std::vector<Pose> planar_projection(std::span<const Pose> gt) {
  std::vector<Pose> out;
  out.reserve(gt.size());
  for (const Pose& p : gt) out.push_back(planar_pose(std::atan2(p.r(0, 2), p.r(2, 2)), p.t(0), 0.0, p.t(2)));
  return out;
}

std::vector<Pose> planar_oracle(std::span<const Pose> gt) {
  const std::vector<PlanarMotion> motions = ground_truth_motions(gt);
  std::vector<Pose> poses = integrate_motions(motions);
  if (gt.empty()) poses.clear();
  return poses;
}

FrameErrors per_frame_errors(std::span<const Pose> gt, std::span<const Pose> est) {
  if (gt.size() != est.size())
    throw std::invalid_argument("per-frame errors: expected as many estimated poses as ground-truth poses (" +
                                std::to_string(gt.size()) + "), found " + std::to_string(est.size()));
  const std::vector<PlanarMotion> g = ground_truth_motions(gt), e = ground_truth_motions(est);
  FrameErrors f;
  f.frames = g.size();
  if (g.empty()) return f;
  for (std::size_t i = 0; i < g.size(); ++i) {
    double dtheta = e[i].delta_theta - g[i].delta_theta;
    dtheta = std::remainder(dtheta, 2.0 * kPi);
    f.sigma_r += std::fabs(dtheta) * 180.0 / kPi;
    f.sigma_t += std::fabs(e[i].delta_d - g[i].delta_d);
  }
  f.sigma_r /= double(g.size());
  f.sigma_t /= double(g.size());
  return f;
}

}  // namespace fusion
