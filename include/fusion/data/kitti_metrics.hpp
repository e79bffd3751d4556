// The KITTI odometry metrics (docs/spec.md §8, the devkit's evaluate_odometry.cpp), in two views.
//
//   distances d[i]: path length along the ground truth; segments start every 10 frames, lengths
//   100, 200, ..., 800 m; last = first frame with d[last] > d[first] + length (else skipped);
//   E = (P_f^-1 P_l)^-1 (G_f^-1 G_l); t_err = |E.t| / length; r_err = acos(clamp((tr E.R - 1) / 2)) / length.
//   t_rel = 100 mean(t_err) %, r_rel = mean(r_err) in deg / 100 m; pooled = plain mean over every
//   segment of every sequence.
// official view: against the full 3D ground truth. planar view: against the ground truth projected
// to (x, z, theta) (what a 2D estimator can know). The 2D oracle integrates the ground truth's own
// (delta_d, delta_theta) with docs/spec.md §7 and scores it in the official view: the floor of any planar
// estimator on that sequence. sigma_r / sigma_t: mean per-frame |error| of delta_theta (deg) and
// delta_d (m), from consecutive poses.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "fusion/odometer/pose.hpp"

namespace fusion {

struct SegmentError {
  std::size_t first_frame = 0;
  double length = 0.0;  // m
  double t_err = 0.0;   // per m (fraction)
  double r_err = 0.0;   // rad per m
};

// Every segment of one sequence; est and gt must have the same length (std::invalid_argument).
std::vector<SegmentError> kitti_segment_errors(std::span<const Pose> gt, std::span<const Pose> est);

struct DriftScore {
  double t_rel = 0.0;  // %
  double r_rel = 0.0;  // deg / 100 m
  std::size_t segments = 0;
};
DriftScore mean_drift(std::span<const SegmentError> segments);

// The ground truth projected to (x, z, theta): rot_y(heading) and (x, 0, z).
std::vector<Pose> planar_projection(std::span<const Pose> gt);
// docs/spec.md §7 integration of the ground truth's own planar motions.
std::vector<Pose> planar_oracle(std::span<const Pose> gt);

struct FrameErrors {
  double sigma_r = 0.0;  // deg, mean |delta_theta_est - delta_theta_gt|
  double sigma_t = 0.0;  // m, mean |delta_d_est - delta_d_gt|
  std::size_t frames = 0;
};
FrameErrors per_frame_errors(std::span<const Pose> gt, std::span<const Pose> est);

}  // namespace fusion
