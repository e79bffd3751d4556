// Camera pre-processing (docs/spec.md §4): PNG -> 8-bit RGB -> area-averaged 416 x 128 (W x H), the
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
// The resize (area_resize.hpp) is the project's own exact box filter, in the engine library.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "fusion/odometer/area_resize.hpp"

namespace fusion {

inline constexpr std::size_t kMaxImagePixels = std::size_t{1} << 26;  // 64 Mpixel

// What the PNG held before the conversion to 8-bit RGB.
struct DecodedFormat {
  int channels = 0;   // 1 grey, 2 grey + alpha, 3 BGR, 4 BGRA (as OpenCV returns them)
  int bit_depth = 0;  // 8 or 16
};

struct ImageSize {
  std::size_t width = 0, height = 0;
  bool operator==(const ImageSize&) const = default;
};

// DataError for a missing or unreadable file, a file that is not a PNG, or an undecodable one.
// `accepted` (when not empty): the sizes the caller can use; another size in the IHDR is refused
// before any pixel is decoded, so a hostile header costs no memory.
RgbImage read_png(const std::string& path, DecodedFormat* format = nullptr, std::span<const ImageSize> accepted = {});
RgbImage decode_png(std::span<const std::uint8_t> bytes, const std::string& source, DecodedFormat* format = nullptr,
                    std::span<const ImageSize> accepted = {});
// The size a PNG's IHDR declares, from its first 24 bytes (nothing decoded); DataError when the
// file cannot be read or does not start with a PNG signature and an IHDR chunk.
ImageSize read_png_size(const std::string& path);

}  // namespace fusion
