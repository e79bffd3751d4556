// KITTI pose files (see pose_file.hpp).
#include "fusion/data/pose_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "data/text_lines.hpp"
#include "fusion/data/data_error.hpp"

namespace fusion {

namespace {
constexpr std::size_t kMaxPoseFileBytes = std::size_t{1} << 30;
}

std::vector<Pose> parse_kitti_poses(const std::string& text, const std::string& source, const PoseFileOptions& options) {
  std::vector<Pose> poses;
  for (const detail::TextLine& line : detail::split_lines(text)) {
    const auto fields = detail::split_fields(line.text);
    const std::vector<double> v =
        detail::parse_finite_numbers(source, line, fields, 12, "a 3x4 row-major pose r00 r01 r02 tx ... r22 tz");
    Pose p;
    for (std::size_t k = 0; k < 12; ++k) p.m[k] = v[k];
    const double err = orthonormality_error(p);
    if (!(err <= options.max_orthonormality_error)) {
      char found[64];
      std::snprintf(found, sizeof found, "max |R R^T - I| = %.3g", err);
      char expected[96];
      std::snprintf(expected, sizeof expected, "a rotation in columns 1-3, 5-7, 9-11 (max |R R^T - I| <= %.3g)",
                    options.max_orthonormality_error);
      throw DataError(source, detail::line_where(line.number), expected, found);
    }
    poses.push_back(p);
  }
  return poses;
}

std::vector<Pose> read_kitti_poses(const std::string& path, const PoseFileOptions& options) {
  return parse_kitti_poses(detail::read_text_file(path, kMaxPoseFileBytes), path, options);
}

std::string format_kitti_pose(const Pose& pose) {
  std::string line;
  char buf[32];
  for (std::size_t k = 0; k < 12; ++k) {
    std::snprintf(buf, sizeof buf, k == 0 ? "%.9e" : " %.9e", pose.m[k]);
    line += buf;
  }
  return line;
}

void write_kitti_poses(const std::string& path, std::span<const Pose> poses) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw DataError(path, "file", "a writable file", std::string("cannot open (") + std::strerror(errno) + ")");
  for (const Pose& p : poses) out << format_kitti_pose(p) << '\n';
  out.flush();
  out.close();
  if (!out) throw DataError(path, "file", "a complete write", "a write error");
}

}  // namespace fusion
