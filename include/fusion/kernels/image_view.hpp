// Views of a channels-innermost activation: pixel (h, w) channel c at data[h * row_stride + w * channels + c].
// Rows may be padded (row_stride >= width * channels): a convolution with padding p reads the p
// rows and columns around the view, which the owner keeps at zero (at the zero point in int8).
//   ImageView       fp32
//   Bf16ImageView   bf16 (raw bits)
//   U8ImageView     u8 on a QuantParams grid
//   TensorView      any of the three, tagged with its ElementType (and its grid in int8): what
//                   Conv2d::run takes whatever element type its plan computes in
#pragma once

#include <cstddef>
#include <cstdint>

#include "fusion/kernels/element_type.hpp"

namespace fusion {

struct ImageView {
  float* data = nullptr;  // pixel (0, 0)
  std::size_t height = 0;
  std::size_t width = 0;
  std::size_t channels = 0;
  std::size_t row_stride = 0;  // floats between rows

  float* pixel(std::size_t h, std::size_t w) const { return data + h * row_stride + w * channels; }
};

struct Bf16ImageView {
  std::uint16_t* data = nullptr;
  std::size_t height = 0, width = 0, channels = 0, row_stride = 0;  // row_stride in elements
};

// x = scale * (q - zero_point) (src/kernels/direct_conv.hpp).
struct QuantParams {
  float scale = 1.0f;
  std::int32_t zero_point = 0;  // 0..255

  // The u8 grid over [min(lo, 0), max(hi, 0)] with 0 exactly on it (zero padding stays exact).
  // Refuses non-finite bounds; an all-zero range gets scale 1.
  static QuantParams from_range(float lo, float hi);
  std::uint8_t quantize(float x) const;  // round to nearest, clamped to 0..255
  float dequantize(std::uint8_t q) const { return scale * (static_cast<float>(q) - static_cast<float>(zero_point)); }
};

struct U8ImageView {
  std::uint8_t* data = nullptr;
  std::size_t height = 0, width = 0, channels = 0, row_stride = 0;  // row_stride in bytes

  std::uint8_t* pixel(std::size_t h, std::size_t w) const { return data + h * row_stride + w * channels; }
};

struct TensorView {
  void* data = nullptr;
  ElementType element = ElementType::f32;
  std::size_t height = 0, width = 0, channels = 0, row_stride = 0;  // row_stride in elements
  QuantParams quant;  // int8 only

  TensorView() = default;
  TensorView(const ImageView& v)  // NOLINT(google-explicit-constructor): an fp32 view is a tensor view
      : data(v.data), element(ElementType::f32), height(v.height), width(v.width), channels(v.channels),
        row_stride(v.row_stride) {}
  TensorView(const Bf16ImageView& v)  // NOLINT(google-explicit-constructor)
      : data(v.data), element(ElementType::bf16), height(v.height), width(v.width), channels(v.channels),
        row_stride(v.row_stride) {}
  TensorView(const U8ImageView& v, QuantParams q)
      : data(v.data), element(ElementType::int8), height(v.height), width(v.width), channels(v.channels),
        row_stride(v.row_stride), quant(q) {}

  ImageView f32() const { return {static_cast<float*>(data), height, width, channels, row_stride}; }
  Bf16ImageView bf16() const { return {static_cast<std::uint16_t*>(data), height, width, channels, row_stride}; }
  U8ImageView u8() const { return {static_cast<std::uint8_t*>(data), height, width, channels, row_stride}; }
};

}  // namespace fusion
