// Conv2dBf16: bf16 weight packing, the threaded tile loop, and the bf16 conversions (see
// conv2d_bf16.hpp). Portable code: only the micro-kernels need AVX512_BF16.
#include "fusion/kernels/conv2d_bf16.hpp"

#include <cpuid.h>
#include "fusion/kernels/parallel_blocks.hpp"

#include <cstring>
#include <stdexcept>

namespace fusion {

bool cpu_has_avx512_bf16() {
  if (detect_isa() != Isa::avx512) return false;
  unsigned eax, ebx, ecx, edx;
  if (__get_cpuid_max(0, nullptr) < 7) return false;
  __cpuid_count(7, 1, eax, ebx, ecx, edx);
  return (eax >> 5) & 1u;
}

const Bf16KernelTable* bf16_kernels() {
  static const bool supported = cpu_has_avx512_bf16();
  return supported ? &bf16_kernel_table_avx512() : nullptr;
}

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
                       Activation activation, float slope)
    : kernels_(&kernels), shape_(shape), activation_(activation), slope_(slope) {
  const std::size_t cin = shape.in_channels, cout = shape.out_channels;
  if (cin % 2 != 0)
    throw std::invalid_argument("bf16 convolution: expected an even number of input channels, found " + std::to_string(cin));
  const std::size_t nr = kernels.nr;
  const std::size_t kh = shape.kernel_h, kw = shape.kernel_w;
  const std::size_t k_pairs = kh * kw * cin / 2;
  const std::size_t panels = (cout + nr - 1) / nr;
  panel_bytes_ = nr * sizeof(float) + k_pairs * nr * 2 * sizeof(std::uint16_t);  // multiple of 64 for nr = 32
  packed_ = AlignedFloats(panels * panel_bytes_ / sizeof(float));
  auto* base = reinterpret_cast<unsigned char*>(packed_.data());
  for (std::size_t p = 0; p < panels; ++p) {
    float* bias_row = reinterpret_cast<float*>(base + p * panel_bytes_);
    std::uint16_t* pairs = reinterpret_cast<std::uint16_t*>(bias_row + nr);
    for (std::size_t j = 0; j < nr; ++j) {
      const std::size_t n = p * nr + j;
      if (n >= cout) continue;
      bias_row[j] = bias ? bias[n] : 0.0f;
      for (std::size_t r = 0; r < kh; ++r)
        for (std::size_t s = 0; s < kw; ++s)
          for (std::size_t ci = 0; ci < cin; ++ci) {
            const std::size_t k = (r * kw + s) * cin + ci;  // pair k / 2, slot k % 2
            pairs[((k / 2) * nr + j) * 2 + (k % 2)] = float_to_bf16(weight[((n * cin + ci) * kh + r) * kw + s]);
          }
    }
  }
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
  const std::size_t m_total = ho * wo;
  const Bf16KernelTable::Variant* variant = &least_waste_variant(kt.conv, kt.conv_count, m_total);
  const std::size_t mr = variant->mr, nr = kt.nr;
  const std::size_t m_tiles = (m_total + mr - 1) / mr;
  const std::size_t n_tiles = (shape_.out_channels + nr - 1) / nr;
  const std::size_t tiles = m_tiles * n_tiles;
  const std::size_t cin = shape_.in_channels;
  const std::size_t sh = shape_.stride_h, sw = shape_.stride_w;
  const std::uint16_t* origin = input.data - shape_.pad_h * input.row_stride - shape_.pad_w * cin;
  const std::size_t elem = output_bf16 ? sizeof(std::uint16_t) : sizeof(float);
  auto* out_bytes = static_cast<unsigned char*>(out);
  const auto* panels = reinterpret_cast<const unsigned char*>(packed_.data());

  auto run_tiles = [&](std::size_t begin, std::size_t end) {
    const std::uint16_t* a_rows[kMaxMr];
    void* c_rows[kMaxMr];
    for (std::size_t t = begin; t < end; ++t) {
      const std::size_t nt = t / m_tiles, mt = t % m_tiles;
      const std::size_t m0 = mt * mr;
      const std::size_t m_valid = m_total - m0 < mr ? m_total - m0 : mr;
      const std::size_t n0 = nt * nr;
      const std::size_t n_valid = shape_.out_channels - n0 < nr ? shape_.out_channels - n0 : nr;
      for (std::size_t i = 0; i < mr; ++i) {
        const std::size_t m = m0 + (i < m_valid ? i : m_valid - 1);
        const std::size_t oh = m / wo, ow = m % wo;
        a_rows[i] = origin + oh * sh * input.row_stride + ow * sw * cin;
        c_rows[i] = out_bytes + (oh * out_stride + ow * out_c + n0) * elem;
      }
      Bf16ConvTileArgs args{a_rows,  shape_.kernel_h, shape_.kernel_w * cin, input.row_stride,
                            panels + nt * panel_bytes_, c_rows, output_bf16, m_valid, n_valid, activation_, slope_};
      variant->tile(args);
    }
  };
  parallel_blocks(threads, tiles, run_tiles);
}

}  // namespace fusion
