// libFuzzer target: a Velodyne .bin from arbitrary bytes, then the laser pre-processing (ring
// recovery, layer choice, binning) on whatever points it holds. Either DataError or a result;
// the result's 3601 ranges must be finite and non-negative.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fusion/data/data_error.hpp"
#include "fusion/data/kitti_files.hpp"
#include "fusion/odometer/laser_scan.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const fusion::PointCloud cloud = fusion::parse_velodyne_bin({data, size}, "fuzz.bin");
    for (int layer : {-1, 1}) {
      const fusion::LaserVector v = fusion::preprocess_scan(cloud.xyzr, {layer});
      if (v.ranges.size() != fusion::kLaserBins) std::abort();
      for (float r : v.ranges)
        if (!std::isfinite(r) || r < 0.0f) std::abort();
    }
  } catch (const fusion::DataError&) {
  }
  return 0;
}
