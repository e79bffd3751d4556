// libFuzzer target: PNG decoding (structure checks, then OpenCV imgcodecs and the conversions to
// 8-bit RGB) and the area resize to the network's 416 x 128. Either DataError or an image whose
// size matches its header; with a list of accepted sizes (as `fusion run` gives), an image of one of
// them.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fusion/data/data_error.hpp"
#include "fusion/data/camera_image.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const fusion::RgbImage img = fusion::decode_png({data, size}, "fuzz.png");
    if (img.pixels.size() != img.height * img.width * 3 || img.height == 0 || img.width == 0) std::abort();
    if (img.height * img.width <= (1u << 20)) {  // keep each run fast
      const fusion::RgbImage small = fusion::area_resize(img);
      if (small.pixels.size() != fusion::kCameraInputHeight * fusion::kCameraInputWidth * 3) std::abort();
    }
  } catch (const fusion::DataError&) {
  }
  try {
    const fusion::ImageSize accepted[] = {{1241, 376}, {416, 128}, {size % 64 + 1, size % 32 + 1}};
    const fusion::RgbImage img = fusion::decode_png({data, size}, "fuzz.png", nullptr, accepted);
    bool ok = false;
    for (const fusion::ImageSize& a : accepted) ok = ok || (img.width == a.width && img.height == a.height);
    if (!ok) std::abort();
  } catch (const fusion::DataError&) {
  }
  return 0;
}
