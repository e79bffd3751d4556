// Conv2dBf16: bf16 weight packing, the threaded tile loop, and the bf16 conversions (see
// conv2d_bf16.hpp). Portable code: only the micro-kernels need AVX512_BF16.
#include "kernels/conv2d_bf16.hpp"

#include "conv_tiles.hpp"

#include <cstring>
#include <stdexcept>

namespace fusion {

#if defined(__x86_64__)
bool cpu_has_avx512_bf16() { return detect_isa() == Isa::avx512 && cpuid_leaf7_bit(1, 0, 5); }

const Bf16KernelTable* bf16_kernels() {
  static const bool supported = cpu_has_avx512_bf16();
  return supported ? &bf16_kernel_table_avx512() : nullptr;
}

const Bf16AmxKernels* bf16_amx_kernels() {
  static const bool usable = cpu_has_avx512_bf16() && cpuid_leaf7_bit(0, 3, 22) && amx_tiles_usable();
  return usable ? &bf16_amx_kernels_avx512() : nullptr;
}
#else  // no bf16 kernels outside x86-64: precision bf16 is refused as on an x86 CPU without AVX512_BF16
bool cpu_has_avx512_bf16() { return false; }
const Bf16KernelTable* bf16_kernels() { return nullptr; }
const Bf16AmxKernels* bf16_amx_kernels() { return nullptr; }
#endif

std::uint16_t float_to_bf16(float f) {
  std::uint32_t bits;
  std::memcpy(&bits, &f, 4);
  bits += 0x7fffu + ((bits >> 16) & 1u);
  return static_cast<std::uint16_t>(bits >> 16);
}

float bf16_to_float(std::uint16_t b) {
  const std::uint32_t bits = std::uint32_t(b) << 16;
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

Conv2dBf16::Conv2dBf16(const Bf16KernelTable& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
                       Activation activation, float slope, const Bf16AmxKernels* amx)
    : kernels_(&kernels), amx_(amx && amx_applies(shape) ? amx : nullptr), shape_(shape), activation_(activation), slope_(slope) {
  const std::size_t cin = shape.in_channels;
  if (cin % 2 != 0)
    throw std::invalid_argument("bf16 convolution: expected an even number of input channels, found " + std::to_string(cin));
  const std::size_t nr = kernels.nr;
  const std::size_t k_total = shape.kernel_h * shape.kernel_w * cin;
  const std::size_t panels = (shape.out_channels + nr - 1) / nr;
  panel_bytes_ = conv_tiles::panel_bytes<std::uint16_t>(nr, k_total);  // multiple of 64 for nr = 32
  packed_ = AlignedFloats(panels * panel_bytes_ / sizeof(float));
  conv_tiles::pack_panels<std::uint16_t>(shape, nr, weight, bias, reinterpret_cast<unsigned char*>(packed_.data()),
                                         float_to_bf16);
}

void Conv2dBf16::run(const Bf16ImageView& input, const Bf16ImageView& output, int threads) const {
  run_any(input, output.data, output.height, output.width, output.channels, output.row_stride, true, threads);
}

void Conv2dBf16::run(const Bf16ImageView& input, const ImageView& output, int threads) const {
  run_any(input, output.data, output.height, output.width, output.channels, output.row_stride, false, threads);
}

void Conv2dBf16::run_any(const Bf16ImageView& input, void* out, std::size_t ho, std::size_t wo, std::size_t out_c,
                         std::size_t out_stride, bool output_bf16, int threads) const {
  const Bf16KernelTable& kt = *kernels_;
  const Bf16KernelTable::Variant& variant = least_waste_variant(kt.conv, kt.conv_count, ho * wo);
  const std::size_t cin = shape_.in_channels;
  const std::uint16_t* origin = input.data - shape_.pad_h * input.row_stride - shape_.pad_w * cin;
  if (amx_) {
    run_amx(origin, input.row_stride, out, ho, wo, out_c, out_stride, output_bf16, threads);
    return;
  }
  const std::size_t elem = output_bf16 ? sizeof(std::uint16_t) : sizeof(float);
  auto* out_bytes = static_cast<unsigned char*>(out);
  const auto* panels = reinterpret_cast<const unsigned char*>(packed_.data());
  conv_tiles::for_each_tile(shape_, ho, wo, variant.mr, kt.nr, origin, input.row_stride, threads,
                            [&](const conv_tiles::Tile<std::uint16_t>& t) {
                              void* c_rows[kMaxMr];
                              for (std::size_t i = 0; i < variant.mr; ++i)
                                c_rows[i] = out_bytes + (t.out_row[i] * out_stride + t.out_col[i] * out_c + t.n0) * elem;
                              const Bf16ConvTileArgs args{t.a_rows,  shape_.kernel_h, shape_.kernel_w * cin,
                                                          input.row_stride, panels + t.panel * panel_bytes_, c_rows,
                                                          output_bf16, t.m_valid, t.n_valid, activation_, slope_};
                              variant.tile(args);
                            });
}

// conv_tiles::for_each_amx_block's runs through the AMX kernel.
void Conv2dBf16::run_amx(const std::uint16_t* origin, std::size_t input_row_stride, void* out, std::size_t ho,
                         std::size_t wo, std::size_t out_c, std::size_t out_stride, bool output_bf16,
                         int threads) const {
  const std::size_t cin = shape_.in_channels, nr = kernels_->nr, cout = shape_.out_channels;
  const std::size_t elem = output_bf16 ? sizeof(std::uint16_t) : sizeof(float);
  const std::size_t weight_bytes = shape_.kernel_h * shape_.kernel_w * cin * cout * sizeof(std::uint16_t);
  auto* out_bytes = static_cast<unsigned char*>(out);
  const auto* panels = reinterpret_cast<const unsigned char*>(packed_.data());
  conv_tiles::for_each_amx_block(
      ho, wo, (cout + nr - 1) / nr, weight_bytes, threads,
      [&](std::size_t panel, const conv_tiles::AmxRun* runs, std::size_t count) {
        const std::size_t n0 = panel * nr;
        Bf16AmxConvArgs args{{nullptr, nullptr}, shape_.stride_w * cin * sizeof(std::uint16_t), shape_.kernel_h,
                             shape_.kernel_w * cin, input_row_stride, panels + panel * panel_bytes_, {nullptr, nullptr},
                             out_c, conv_tiles::amx_run_pixels(wo), {0, 0}, output_bf16,
                             cout - n0 < nr ? cout - n0 : nr, activation_, slope_};
        for (std::size_t k = 0; k < count; ++k) {
          args.a[k] = origin + runs[k].out_row * shape_.stride_h * input_row_stride + runs[k].out_col * shape_.stride_w * cin;
          args.c[k] = out_bytes + (runs[k].out_row * out_stride + runs[k].out_col * out_c + n0) * elem;
          args.first_store[k] = runs[k].first_store;
        }
        amx_->conv(args);
      });
}

}  // namespace fusion
