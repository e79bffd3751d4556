// libFuzzer target: the KITTI text readers — poses, calib.txt, times.txt and the raw layout's
// timestamps.txt — each on the same arbitrary text. Each either parses or throws DataError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fusion/data/data_error.hpp"
#include "fusion/data/kitti_files.hpp"
#include "fusion/data/pose_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    fusion::parse_kitti_poses(text, "fuzz/poses.txt");
  } catch (const fusion::DataError&) {
  }
  try {
    fusion::parse_kitti_calib(text, "fuzz/calib.txt");
  } catch (const fusion::DataError&) {
  }
  try {
    fusion::parse_kitti_times(text, "fuzz/times.txt");
  } catch (const fusion::DataError&) {
  }
  try {
    fusion::parse_kitti_raw_timestamps(text, "fuzz/timestamps.txt");
  } catch (const fusion::DataError&) {
  }
  return 0;
}
