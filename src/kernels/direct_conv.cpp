// DirectConv: the packing of each element type, the int8 epilogue constants, and the threaded loops
// over tiles and AMX blocks (see direct_conv.hpp). Portable code: only the micro-kernels need
// their instruction sets.
#include "kernels/direct_conv.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "conv_tiles.hpp"

namespace fusion {
namespace {

void check_channels(const Conv2dShape& shape, ElementType e) {
  const std::size_t group = Conv2d::channel_group(e), cin = shape.in_channels;
  if (cin % group == 0) return;
  if (e == ElementType::bf16)
    throw std::invalid_argument("bf16 convolution: expected an even number of input channels, found " + std::to_string(cin));
  throw std::invalid_argument("int8 convolution: expected a multiple of 4 input channels, found " + std::to_string(cin));
}

}  // namespace

DirectConv::DirectConv(const ElementKernels& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
                       Activation activation, float slope, QuantParams input, bool amx)
    : kernels_(&kernels), shape_(shape), activation_(activation), slope_(slope),
      amx_(amx && kernels.amx && amx_applies(shape, kernels.element)) {
  const ElementType e = kernels.element;
  check_channels(shape, e);
  const std::size_t nr = kernels.nr, cout = shape.out_channels;
  const std::size_t k_total = shape.kernel_h * shape.kernel_w * shape.in_channels;
  const std::size_t panels = (cout + nr - 1) / nr;
  panel_bytes_ = nr * sizeof(float) + k_total * nr * element_size(e);  // a multiple of 64 for nr = 32, whole groups
  packed_ = AlignedFloats(panels * panel_bytes_ / sizeof(float));
  auto* base = reinterpret_cast<unsigned char*>(packed_.data());
  switch (e) {
    case ElementType::f32:
      conv_tiles::pack_panels<float>(shape, nr, weight, bias, base, [](float v) { return v; });
      return;
    case ElementType::bf16:
      conv_tiles::pack_panels<std::uint16_t>(shape, nr, weight, bias, base, float_to_bf16);
      return;
    case ElementType::int8: break;
  }
  if (!(input.scale > 0.0f) || !std::isfinite(input.scale) || input.zero_point < 0 || input.zero_point > 255)
    throw std::invalid_argument("int8 convolution: expected an input scale > 0 and a zero point in 0..255, found " +
                                std::to_string(input.scale) + " and " + std::to_string(input.zero_point));
  std::vector<std::int8_t> qw(cout * k_total);
  std::vector<float> w_scale(cout), qw_float(cout * k_total), offset(cout);
  quantize_weights_per_channel(weight, cout, k_total, qw.data(), w_scale.data());
  multiplier_ = AlignedFloats(panels * nr);
  for (std::size_t n = 0; n < cout; ++n) {
    long sum = 0;
    for (std::size_t i = 0; i < k_total; ++i) {
      sum += qw[n * k_total + i];
      qw_float[n * k_total + i] = qw[n * k_total + i];
    }
    multiplier_.data()[n] = input.scale * w_scale[n];
    offset[n] = (bias ? bias[n] : 0.0f) - multiplier_.data()[n] * static_cast<float>(input.zero_point * sum);
  }
  conv_tiles::pack_panels<std::int8_t>(shape, nr, qw_float.data(), offset.data(), base,
                                       [](float v) { return static_cast<std::int8_t>(v); });
}

const char* DirectConv::kernel_name(std::size_t m) const {
  return amx_ ? kernels_->amx.name : conv_variant_for(*kernels_, m).name;
}

void DirectConv::run(const TensorView& input, const TensorView& output, int threads) const {
  const ElementKernels& k = *kernels_;
  const std::size_t elem = element_size(k.element), cin = shape_.in_channels;
  // Pixel (0,0)'s receptive field starts at the top-left of the padded border.
  const auto* origin = static_cast<const unsigned char*>(input.data) -
                       (shape_.pad_h * input.row_stride + shape_.pad_w * cin) * elem;
  const bool requantize = output.element == ElementType::int8;
  const float inv_scale = requantize ? 1.0f / output.quant.scale : 1.0f;
  const float zero_point = requantize ? static_cast<float>(output.quant.zero_point) : 0.0f;
  if (amx_) {
    run_amx(origin, input, output, inv_scale, zero_point, threads);
    return;
  }
  const ConvVariant& variant = conv_variant_for(k, output.height * output.width);
  const std::size_t out_elem = element_size(output.element);
  auto* out_bytes = static_cast<unsigned char*>(output.data);
  const auto* panels = reinterpret_cast<const unsigned char*>(packed_.data());
  const float* multiplier = k.element == ElementType::int8 ? multiplier_.data() : nullptr;
  conv_tiles::for_each_tile(
      shape_, output.height, output.width, variant.mr, k.nr, origin, input.row_stride, elem, threads,
      [&](const conv_tiles::Tile& t) {
        void* c_rows[kMaxMr];
        for (std::size_t i = 0; i < variant.mr; ++i)
          c_rows[i] = out_bytes + (t.out_row[i] * output.row_stride + t.out_col[i] * output.channels + t.n0) * out_elem;
        const ConvTileArgs args{t.a_rows,
                                shape_.kernel_h,
                                shape_.kernel_w * cin,
                                input.row_stride,
                                panels + t.panel * panel_bytes_,
                                multiplier ? multiplier + t.panel * k.nr : nullptr,
                                c_rows,
                                output.element,
                                inv_scale,
                                zero_point,
                                t.m_valid,
                                t.n_valid,
                                activation_,
                                slope_};
        variant.tile(args);
      });
}

// conv_tiles::for_each_amx_block's runs through the AMX kernel.
void DirectConv::run_amx(const unsigned char* origin, const TensorView& input, const TensorView& output,
                         float inv_scale, float zero_point, int threads) const {
  const ElementKernels& k = *kernels_;
  const std::size_t elem = element_size(k.element), out_elem = element_size(output.element);
  const std::size_t cin = shape_.in_channels, nr = k.nr, cout = shape_.out_channels, wo = output.width;
  const std::size_t weight_bytes = shape_.kernel_h * shape_.kernel_w * cin * cout * elem;
  const std::size_t row_bytes = input.row_stride * elem, pixel_bytes = cin * elem;
  auto* out_bytes = static_cast<unsigned char*>(output.data);
  const auto* panels = reinterpret_cast<const unsigned char*>(packed_.data());
  const float* multiplier = k.element == ElementType::int8 ? multiplier_.data() : nullptr;
  conv_tiles::for_each_amx_block(
      output.height, wo, (cout + nr - 1) / nr, weight_bytes, threads,
      [&](std::size_t panel, const conv_tiles::AmxRun* runs, std::size_t count) {
        const std::size_t n0 = panel * nr;
        AmxConvArgs args{{nullptr, nullptr}, shape_.stride_w * pixel_bytes, shape_.kernel_h, shape_.kernel_w * cin,
                         input.row_stride, panels + panel * panel_bytes_, multiplier ? multiplier + n0 : nullptr,
                         {nullptr, nullptr}, output.channels, conv_tiles::amx_run_pixels(wo), {0, 0}, output.element,
                         inv_scale, zero_point, cout - n0 < nr ? cout - n0 : nr, activation_, slope_};
        for (std::size_t r = 0; r < count; ++r) {
          args.a[r] = origin + runs[r].out_row * shape_.stride_h * row_bytes + runs[r].out_col * shape_.stride_w * pixel_bytes;
          args.c[r] = out_bytes + (runs[r].out_row * output.row_stride + runs[r].out_col * output.channels + n0) * out_elem;
          args.first_store[r] = runs[r].first_store;
        }
        k.amx.fn(args);
      });
}

}  // namespace fusion
