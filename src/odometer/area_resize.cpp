// The box-filter resize (area_resize.hpp). Both forms run the same arithmetic in the same order:
// pass 1 filters a source row horizontally, pass 2 accumulates w * row into the output row, taps in
// source order, so AreaResizer reproduces area_resize's bytes exactly.
#include "fusion/odometer/area_resize.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fusion {

namespace {

using AxisWeights = AreaResizer::AxisWeights;

AxisWeights axis_weights(std::size_t in, std::size_t out) {
  AxisWeights w;
  w.begin.reserve(out + 1);
  const double scale = double(in) / double(out);
  for (std::size_t o = 0; o < out; ++o) {
    w.begin.push_back(w.taps.size());
    const double lo = double(o) * double(in) / double(out);
    const double hi = o + 1 == out ? double(in) : double(o + 1) * double(in) / double(out);
    const std::size_t first = static_cast<std::size_t>(std::floor(lo));
    const std::size_t last = std::min(in, static_cast<std::size_t>(std::ceil(hi)));
    for (std::size_t i = first; i < last; ++i) {
      const double cover = std::min(hi, double(i + 1)) - std::max(lo, double(i));
      if (cover > 1e-12) w.taps.push_back({i, cover / scale});
    }
  }
  w.begin.push_back(w.taps.size());
  return w;
}

// One source row [W][3] -> [out_w][3], unrounded.
void filter_row(const std::uint8_t* s, const AxisWeights& wx, std::size_t out_width, double* d) {
  for (std::size_t ox = 0; ox < out_width; ++ox) {
    double r = 0, g = 0, b = 0;
    for (std::size_t t = wx.begin[ox]; t < wx.begin[ox + 1]; ++t) {
      const std::uint8_t* p = s + wx.taps[t].src * 3;
      const double w = wx.taps[t].weight;
      r += w * p[0];
      g += w * p[1];
      b += w * p[2];
    }
    d[3 * ox] = r;
    d[3 * ox + 1] = g;
    d[3 * ox + 2] = b;
  }
}

std::uint8_t round_to_u8(double v) {
  const double r = std::floor(v + 0.5);
  return static_cast<std::uint8_t>(r < 0.0 ? 0.0 : r > 255.0 ? 255.0 : r);
}

}  // namespace

std::vector<double> area_resize_exact(const RgbImage& src, std::size_t out_width, std::size_t out_height) {
  if (src.width == 0 || src.height == 0 || src.pixels.size() != src.width * src.height * 3)
    throw std::invalid_argument("area_resize: empty or inconsistent source image");
  if (out_width == 0 || out_height == 0) throw std::invalid_argument("area_resize: zero output size");
  const AxisWeights wx = axis_weights(src.width, out_width);
  const AxisWeights wy = axis_weights(src.height, out_height);

  // Pass 1: [H][W][3] -> [H][out_w][3].
  const std::size_t row_len = out_width * 3;
  std::vector<double> rows(src.height * row_len, 0.0);
  for (std::size_t y = 0; y < src.height; ++y)
    filter_row(src.pixels.data() + y * src.width * 3, wx, out_width, rows.data() + y * row_len);
  // Pass 2: [H][out_w][3] -> [out_h][out_w][3].
  std::vector<double> out(out_height * row_len, 0.0);
  for (std::size_t oy = 0; oy < out_height; ++oy) {
    double* d = out.data() + oy * row_len;
    for (std::size_t t = wy.begin[oy]; t < wy.begin[oy + 1]; ++t) {
      const double* s = rows.data() + wy.taps[t].src * row_len;
      const double w = wy.taps[t].weight;
      for (std::size_t k = 0; k < row_len; ++k) d[k] += w * s[k];
    }
  }
  return out;
}

RgbImage area_resize(const RgbImage& src, std::size_t out_width, std::size_t out_height) {
  const std::vector<double> v = area_resize_exact(src, out_width, out_height);
  RgbImage out;
  out.width = out_width;
  out.height = out_height;
  out.pixels.resize(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out.pixels[i] = round_to_u8(v[i]);
  return out;
}

AreaResizer::AreaResizer(std::size_t src_width, std::size_t src_height, std::size_t out_width, std::size_t out_height)
    : src_width_(src_width), src_height_(src_height), out_width_(out_width), out_height_(out_height) {
  if (src_width == 0 || src_height == 0 || out_width == 0 || out_height == 0)
    throw std::invalid_argument("AreaResizer: zero image size");
  wx_ = axis_weights(src_width, out_width);
  wy_ = axis_weights(src_height, out_height);
  row_.assign(out_width * 3, 0.0);
  acc_.assign(out_width * 3, 0.0);
}

bool AreaResizer::resize(const std::uint8_t* src, std::size_t stride_bytes, std::span<std::uint8_t> out) noexcept {
  const std::size_t row_len = out_width_ * 3;
  if (src == nullptr || out.size() != out_height_ * row_len || stride_bytes < src_width_ * 3) return false;
  for (std::size_t oy = 0; oy < out_height_; ++oy) {
    std::fill(acc_.begin(), acc_.end(), 0.0);
    for (std::size_t t = wy_.begin[oy]; t < wy_.begin[oy + 1]; ++t) {
      filter_row(src + wy_.taps[t].src * stride_bytes, wx_, out_width_, row_.data());
      const double w = wy_.taps[t].weight;
      for (std::size_t k = 0; k < row_len; ++k) acc_[k] += w * row_[k];
    }
    std::uint8_t* d = out.data() + oy * row_len;
    for (std::size_t k = 0; k < row_len; ++k) d[k] = round_to_u8(acc_[k]);
  }
  return true;
}

}  // namespace fusion
