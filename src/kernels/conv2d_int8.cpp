// Conv2dInt8: weight quantisation and packing, the epilogue constants, the threaded tile loop (see
// conv2d_int8.hpp). Portable code: only the micro-kernels need AVX512-VNNI.
#include "kernels/conv2d_int8.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "conv_tiles.hpp"

namespace fusion {

#if defined(__x86_64__)
bool cpu_has_avx512_vnni() { return detect_isa() == Isa::avx512 && cpuid_leaf7_bit(0, 2, 11); }

bool cpu_has_avx_vnni() { return detect_isa() != Isa::sse2 && cpuid_leaf7_bit(1, 0, 4); }

const Int8KernelTable* int8_kernels(Isa isa) {
  static const bool avx512_vnni = cpu_has_avx512_vnni(), avx_vnni = cpu_has_avx_vnni();
  if (isa == Isa::avx512 && avx512_vnni) return &int8_kernel_table_avx512vnni();
  if (isa == Isa::avx512 || isa == Isa::avx2) return avx_vnni ? &int8_kernel_table_avxvnni() : &int8_kernel_table_avx2();
  return nullptr;
}

const Int8AmxKernels* int8_amx_kernels() {
  static const bool usable = cpu_has_avx512_vnni() && cpuid_leaf7_bit(0, 3, 25) && amx_tiles_usable();
  return usable ? &int8_amx_kernels_avx512() : nullptr;
}
#else  // no int8 kernels outside x86-64: precision int8 is refused as on the sse2 path
bool cpu_has_avx512_vnni() { return false; }
bool cpu_has_avx_vnni() { return false; }
const Int8KernelTable* int8_kernels(Isa) { return nullptr; }
const Int8AmxKernels* int8_amx_kernels() { return nullptr; }
#endif

const Int8KernelTable* int8_kernels() { return int8_kernels(selected_isa()); }

QuantParams QuantParams::from_range(float lo, float hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi))
    throw std::invalid_argument("int8 quantisation: expected a finite activation range, found [" + std::to_string(lo) +
                                ", " + std::to_string(hi) + "]");
  lo = std::min(lo, 0.0f);
  hi = std::max(hi, 0.0f);
  QuantParams q;
  if (hi - lo <= 0.0f) return q;  // all zero: any grid with 0 on it
  q.scale = (hi - lo) / 255.0f;
  q.zero_point = static_cast<std::int32_t>(std::clamp(std::nearbyint(-lo / q.scale), 0.0f, 255.0f));
  return q;
}

std::uint8_t QuantParams::quantize(float x) const {
  const float q = std::nearbyint(x / scale) + static_cast<float>(zero_point);
  return static_cast<std::uint8_t>(std::clamp(q, 0.0f, 255.0f));
}

void quantize_weights_per_channel(const float* weight, std::size_t cout, std::size_t k, std::int8_t* qw, float* scales) {
  for (std::size_t n = 0; n < cout; ++n) {
    const float* w = weight + n * k;
    float max_abs = 0.0f;
    for (std::size_t i = 0; i < k; ++i) max_abs = std::max(max_abs, std::fabs(w[i]));
    scales[n] = max_abs > 0.0f ? max_abs / 127.0f : 1.0f;
    for (std::size_t i = 0; i < k; ++i)
      qw[n * k + i] = static_cast<std::int8_t>(std::clamp(std::nearbyint(w[i] / scales[n]), -127.0f, 127.0f));
  }
}

Conv2dInt8::Conv2dInt8(const Int8KernelTable& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
                       Activation activation, float slope, QuantParams input, const Int8AmxKernels* amx)
    : kernels_(&kernels), amx_(amx && kernels.nr == 32 && amx_applies(shape) ? amx : nullptr), shape_(shape),
      activation_(activation), slope_(slope), input_(input) {
  const std::size_t cin = shape.in_channels, cout = shape.out_channels;
  if (cin % 4 != 0)
    throw std::invalid_argument("int8 convolution: expected a multiple of 4 input channels, found " + std::to_string(cin));
  if (!(input.scale > 0.0f) || !std::isfinite(input.scale) || input.zero_point < 0 || input.zero_point > 255)
    throw std::invalid_argument("int8 convolution: expected an input scale > 0 and a zero point in 0..255, found " +
                                std::to_string(input.scale) + " and " + std::to_string(input.zero_point));
  const std::size_t nr = kernels.nr;
  const std::size_t k_total = shape.kernel_h * shape.kernel_w * cin;
  const std::size_t panels = (cout + nr - 1) / nr;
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
  panel_bytes_ = conv_tiles::panel_bytes<std::int8_t>(nr, k_total);  // a multiple of 64 for nr = 32, K % 4 == 0
  packed_ = AlignedFloats(panels * panel_bytes_ / sizeof(float));
  conv_tiles::pack_panels<std::int8_t>(shape, nr, qw_float.data(), offset.data(),
                                       reinterpret_cast<unsigned char*>(packed_.data()),
                                       [](float v) { return static_cast<std::int8_t>(v); });
}

void Conv2dInt8::run(const U8ImageView& input, const U8ImageView& output, QuantParams output_params, int threads) const {
  run_any(input, output.data, output.height, output.width, output.channels, output.row_stride, true, output_params,
          threads);
}

void Conv2dInt8::run(const U8ImageView& input, const ImageView& output, int threads) const {
  run_any(input, output.data, output.height, output.width, output.channels, output.row_stride, false, QuantParams{},
          threads);
}

void Conv2dInt8::run_any(const U8ImageView& input, void* out, std::size_t ho, std::size_t wo, std::size_t out_c,
                         std::size_t out_stride, bool output_u8, QuantParams output_params, int threads) const {
  const Int8KernelTable& kt = *kernels_;
  const Int8KernelTable::Variant& variant = least_waste_variant(kt.conv, kt.conv_count, ho * wo);
  const std::size_t cin = shape_.in_channels;
  const std::uint8_t* origin = input.data - shape_.pad_h * input.row_stride - shape_.pad_w * cin;
  const std::size_t elem = output_u8 ? sizeof(std::uint8_t) : sizeof(float);
  auto* out_bytes = static_cast<unsigned char*>(out);
  const auto* panels = reinterpret_cast<const unsigned char*>(packed_.data());
  const float inv_scale = 1.0f / output_params.scale;
  const float zero_point = static_cast<float>(output_params.zero_point);
  if (amx_) {
    run_amx(origin, input.row_stride, out, ho, wo, out_c, out_stride, output_u8, inv_scale, zero_point, threads);
    return;
  }
  conv_tiles::for_each_tile(shape_, ho, wo, variant.mr, kt.nr, origin, input.row_stride, threads,
                            [&](const conv_tiles::Tile<std::uint8_t>& t) {
                              void* c_rows[kMaxMr];
                              for (std::size_t i = 0; i < variant.mr; ++i)
                                c_rows[i] = out_bytes + (t.out_row[i] * out_stride + t.out_col[i] * out_c + t.n0) * elem;
                              const Int8ConvTileArgs args{t.a_rows,
                                                          shape_.kernel_h,
                                                          shape_.kernel_w * cin,
                                                          input.row_stride,
                                                          panels + t.panel * panel_bytes_,
                                                          multiplier_.data() + t.panel * kt.nr,
                                                          c_rows,
                                                          output_u8,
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
void Conv2dInt8::run_amx(const std::uint8_t* origin, std::size_t input_row_stride, void* out, std::size_t ho,
                         std::size_t wo, std::size_t out_c, std::size_t out_stride, bool output_u8, float inv_scale,
                         float zero_point, int threads) const {
  const std::size_t cin = shape_.in_channels, nr = kernels_->nr, cout = shape_.out_channels;
  const std::size_t elem = output_u8 ? sizeof(std::uint8_t) : sizeof(float);
  const std::size_t weight_bytes = shape_.kernel_h * shape_.kernel_w * cin * cout;
  auto* out_bytes = static_cast<unsigned char*>(out);
  const auto* panels = reinterpret_cast<const unsigned char*>(packed_.data());
  conv_tiles::for_each_amx_block(
      ho, wo, (cout + nr - 1) / nr, weight_bytes, threads,
      [&](std::size_t panel, const conv_tiles::AmxRun* runs, std::size_t count) {
        const std::size_t n0 = panel * nr;
        Int8AmxConvArgs args{{nullptr, nullptr}, shape_.stride_w * cin, shape_.kernel_h, shape_.kernel_w * cin,
                             input_row_stride, panels + panel * panel_bytes_, multiplier_.data() + n0,
                             {nullptr, nullptr}, out_c, conv_tiles::amx_run_pixels(wo), {0, 0}, output_u8, inv_scale,
                             zero_point, cout - n0 < nr ? cout - n0 : nr, activation_, slope_};
        for (std::size_t k = 0; k < count; ++k) {
          args.a[k] = origin + runs[k].out_row * shape_.stride_h * input_row_stride + runs[k].out_col * shape_.stride_w * cin;
          args.c[k] = out_bytes + (runs[k].out_row * out_stride + runs[k].out_col * out_c + n0) * elem;
          args.first_store[k] = runs[k].first_store;
        }
        amx_->conv(args);
      });
}

}  // namespace fusion
