// Camera resize (docs/spec.md §4): an exact box filter from any RGB image to the 416 x 128 (W x H) CNN-Cam
// input, the project's own (no OpenCV imgproc).
//
// Output pixel (ox, oy) is the mean of the source over the rectangle [ox·W/w, (ox+1)·W/w) x
// [oy·H/h, (oy+1)·H/h), border pixels weighted by the fraction they cover (cv::INTER_AREA's
// definition for downscaling). It is separable, in double precision, rounded half up at the end.
// Upscaling uses the same definition (not INTER_AREA's bilinear).
//
//   area_resize / area_resize_exact   allocate their result (tools, training cache)
//   AreaResizer                       one source and output size fixed at construction; `resize`
//                                     allocates nothing and gives area_resize's bytes (the embedding API)
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "fusion/odometer/options.hpp"  // kCameraInputWidth, kCameraInputHeight

namespace fusion {

struct RgbImage {
  std::size_t height = 0, width = 0;
  std::vector<std::uint8_t> pixels;  // [height][width][3] R, G, B
};

// Box-filter resize of an RGB image; unrounded [out_h][out_w][3] values in [0, 255].
// std::invalid_argument for an empty source or a zero output size.
std::vector<double> area_resize_exact(const RgbImage& src, std::size_t out_width, std::size_t out_height);
// The same, rounded half up to uint8.
RgbImage area_resize(const RgbImage& src, std::size_t out_width = kCameraInputWidth,
                     std::size_t out_height = kCameraInputHeight);

// Pre-sized resize for a per-frame loop. The source rows may be padded: row y starts at
// src + y * stride_bytes, pixels R, G, B interleaved.
class AreaResizer {
 public:
  // std::invalid_argument for a zero size.
  AreaResizer(std::size_t src_width, std::size_t src_height, std::size_t out_width = kCameraInputWidth,
              std::size_t out_height = kCameraInputHeight);

  // out: [out_height][out_width][3]. False (nothing written) if out has another size or
  // stride_bytes < 3 * src_width.
  bool resize(const std::uint8_t* src, std::size_t stride_bytes, std::span<std::uint8_t> out) noexcept;

  std::size_t src_width() const { return src_width_; }
  std::size_t src_height() const { return src_height_; }
  std::size_t out_width() const { return out_width_; }
  std::size_t out_height() const { return out_height_; }

  struct Tap {
    std::size_t src;
    double weight;
  };
  struct AxisWeights {
    std::vector<std::size_t> begin;  // [out + 1] offsets into taps
    std::vector<Tap> taps;
  };

 private:
  std::size_t src_width_, src_height_, out_width_, out_height_;
  AxisWeights wx_, wy_;
  std::vector<double> row_, acc_;  // [out_width][3] each: one horizontally filtered source row, one output row
};

}  // namespace fusion
