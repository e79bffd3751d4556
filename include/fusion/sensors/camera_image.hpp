// Camera pre-processing (spec §4): PNG -> 8-bit RGB -> area-averaged 416 x 128 (W x H), the
// [H][W][3] uint8 layout fusion::FrameInput takes. Normalisation ((x/255 - mean) / std) is applied
// by the engine with the weight file's constants, not here.
//
// The PNG's chunk structure is checked first (signature, IHDR first and at most kMaxImagePixels,
// every chunk inside the file, CRCs of critical chunks, IEND), so a truncated or corrupt file gets an
// error with its byte offset. Decoding goes through OpenCV imgcodecs (IMREAD_UNCHANGED), then:
//   8-bit BGR -> RGB;  8-bit BGRA -> RGB (alpha dropped);  8-bit grey (and grey + alpha) -> RGB by
//   replicating the grey value;  16-bit (any of those) -> 8-bit by v >> 8 (what libpng's strip_16, and
//   so cv::imread's 8-bit modes, give), then as above;  anything else -> DataError.
//
// The resize is an exact box filter: output pixel (ox, oy) is the mean of the source over the
// rectangle [ox·W/w, (ox+1)·W/w) x [oy·H/h, (oy+1)·H/h), border pixels weighted by the fraction
// they cover (cv::INTER_AREA's definition for downscaling). It is separable, in double precision,
// rounded half up at the end. Upscaling uses the same definition (not INTER_AREA's bilinear).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace fusion {

inline constexpr std::size_t kCameraInputWidth = 416;
inline constexpr std::size_t kCameraInputHeight = 128;
inline constexpr std::size_t kMaxImagePixels = std::size_t{1} << 26;  // 64 Mpixel

struct RgbImage {
  std::size_t height = 0, width = 0;
  std::vector<std::uint8_t> pixels;  // [height][width][3] R, G, B
};

// What the PNG held before the conversion to 8-bit RGB.
struct DecodedFormat {
  int channels = 0;   // 1 grey, 2 grey + alpha, 3 BGR, 4 BGRA (as OpenCV returns them)
  int bit_depth = 0;  // 8 or 16
};

// DataError for a missing or unreadable file, a file that is not a PNG, or an undecodable one.
RgbImage read_png(const std::string& path, DecodedFormat* format = nullptr);
RgbImage decode_png(std::span<const std::uint8_t> bytes, const std::string& source, DecodedFormat* format = nullptr);

// Box-filter resize of an RGB image; unrounded [out_h][out_w][3] values in [0, 255].
// std::invalid_argument for an empty source or a zero output size.
std::vector<double> area_resize_exact(const RgbImage& src, std::size_t out_width, std::size_t out_height);
// The same, rounded half up to uint8.
RgbImage area_resize(const RgbImage& src, std::size_t out_width = kCameraInputWidth,
                     std::size_t out_height = kCameraInputHeight);

}  // namespace fusion
