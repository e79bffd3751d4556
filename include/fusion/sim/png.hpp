// PNG encoding and decoding of 8-bit RGB images for the simulator, through OpenCV imgcodecs
// (kept out of the public headers; OpenCV's channel order is hidden here).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace fusion::sim {

// rgb: [height][width][3]; level: zlib compression level 0..9.
std::vector<std::uint8_t> encode_png_rgb(const std::uint8_t* rgb, int width, int height, int level);

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // [height][width][3]
};
// Reads a PNG file as 8-bit RGB; throws naming the file when it cannot.
RgbImage read_png_rgb(const std::string& path);

}  // namespace fusion::sim
