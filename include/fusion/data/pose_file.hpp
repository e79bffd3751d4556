// KITTI pose files (`poses/NN.txt`, and the trajectories the evaluator compares): one pose per line,
// 12 numbers separated by spaces, the 3x4 row-major [R | t] of pose.hpp.
//
// Reading is strict: every line holds exactly 12 finite numbers, and R must be a rotation up to the
// file's print precision (max |R R^T - I| <= max_orthonormality_error); otherwise a DataError names
// the file, the line (and field), what was expected and what was found. Trailing blank lines are fine.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "fusion/odometer/pose.hpp"

namespace fusion {

struct PoseFileOptions {
  double max_orthonormality_error = 1e-3;  // KITTI's %e poses are orthonormal to ~1e-6
};

std::vector<Pose> read_kitti_poses(const std::string& path, const PoseFileOptions& options = {});
// Parses text already in memory; `source` names it in errors.
std::vector<Pose> parse_kitti_poses(const std::string& text, const std::string& source, const PoseFileOptions& options = {});

// One line without its newline: 12 numbers in "%.9e", space-separated.
std::string format_kitti_pose(const Pose& pose);
// Writes every pose, one line each; DataError if the file cannot be written.
void write_kitti_poses(const std::string& path, std::span<const Pose> poses);

}  // namespace fusion
