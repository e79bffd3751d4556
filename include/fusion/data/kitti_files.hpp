// Readers of the individual files of the KITTI layouts (docs/data.md):
//
//   times.txt         one time in seconds per line (odometry), finite and non-decreasing
//   calib.txt         "P0: 12 numbers" .. "P3:", "Tr: 12 numbers" (odometry; other keys are ignored)
//   timestamps.txt    "YYYY-MM-DD HH:MM:SS.fffffffff" per line (raw), returned as seconds since line 1
//   NNNNNN.bin        N x 4 float32 little-endian (x, y, z, reflectance), velodyne frame
//
// Poses are read by fusion/data/pose_file.hpp. Every problem is a DataError naming the file, the
// line, field or byte offset, what was expected and what was found.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "fusion/odometer/pose.hpp"

namespace fusion {

// The projection matrices of the four cameras (3x4 row-major) and the velodyne -> camera 0 transform.
struct KittiCalib {
  std::array<std::array<double, 12>, 4> P{};  // P0 .. P3
  Pose Tr;                                    // velodyne -> camera 0
};

std::vector<double> read_kitti_times(const std::string& path);
std::vector<double> parse_kitti_times(const std::string& text, const std::string& source);

KittiCalib read_kitti_calib(const std::string& path);
KittiCalib parse_kitti_calib(const std::string& text, const std::string& source);

std::vector<double> read_kitti_raw_timestamps(const std::string& path);
std::vector<double> parse_kitti_raw_timestamps(const std::string& text, const std::string& source);

// A scan: [count][4] floats (x, y, z, reflectance), as stored; non-finite values are kept (the laser
// pre-processing drops those points). An empty file is an empty scan.
struct PointCloud {
  std::vector<float> xyzr;  // [count][4]
  std::size_t count() const { return xyzr.size() / 4; }
};
inline constexpr std::size_t kVelodynePointBytes = 16;
inline constexpr std::size_t kMaxVelodyneBytes = std::size_t{256} << 20;  // ~16.7 M points

PointCloud read_velodyne_bin(const std::string& path);
PointCloud parse_velodyne_bin(std::span<const std::uint8_t> bytes, const std::string& source);

}  // namespace fusion
