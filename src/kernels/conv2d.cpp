// Conv2d operator: weight packing and the threaded loop over tiles (see conv2d.hpp).
#include "fusion/kernels/conv2d.hpp"

#include "fusion/kernels/parallel_blocks.hpp"

#include <stdexcept>

namespace fusion {
std::size_t conv_output_size(std::size_t in, std::size_t kernel, std::size_t stride, std::size_t pad) {
  if (stride == 0 || in + 2 * pad < kernel) return 0;
  return (in + 2 * pad - kernel) / stride + 1;
}

Conv2d::Conv2d(const KernelTable& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
               Activation activation, float slope)
    : kernels_(&kernels), shape_(shape), activation_(activation), slope_(slope) {
  for (std::size_t i = 0; i < kernels.conv_count; ++i)
    if (kernels.conv[i].mr > kMaxMr) throw std::logic_error("Conv2d: tile MR larger than kMaxMr");
  const std::size_t nr = kernels.nr;
  const std::size_t cin = shape.in_channels, cout = shape.out_channels;
  const std::size_t kh = shape.kernel_h, kw = shape.kernel_w;
  const std::size_t k_total = kh * kw * cin;
  const std::size_t panels = (cout + nr - 1) / nr;
  panel_floats_ = nr + k_total * nr;
  packed_ = AlignedFloats(panels * panel_floats_);
  for (std::size_t p = 0; p < panels; ++p) {
    float* panel = packed_.data() + p * panel_floats_;
    for (std::size_t j = 0; j < nr; ++j) {
      const std::size_t n = p * nr + j;
      if (n >= cout) continue;
      panel[j] = bias ? bias[n] : 0.0f;
      // K index (r, s, ci) -> panel row; PyTorch index [n][ci][r][s].
      for (std::size_t r = 0; r < kh; ++r)
        for (std::size_t s = 0; s < kw; ++s)
          for (std::size_t ci = 0; ci < cin; ++ci) {
            const std::size_t k = (r * kw + s) * cin + ci;
            panel[nr + k * nr + j] = weight[((n * cin + ci) * kh + r) * kw + s];
          }
    }
  }
}

void Conv2d::run(const ImageView& input, const ImageView& output, int threads) const {
  const KernelTable& kt = *kernels_;
  const std::size_t ho = output.height, wo = output.width;
  const std::size_t m_total = ho * wo;
  const ConvVariant& variant = conv_variant_for(kt, m_total);
  const std::size_t mr = variant.mr, nr = kt.nr;
  const std::size_t m_tiles = (m_total + mr - 1) / mr;
  const std::size_t n_tiles = (shape_.out_channels + nr - 1) / nr;
  const std::size_t tiles = m_tiles * n_tiles;
  const std::size_t cin = shape_.in_channels;
  const std::size_t row_run = shape_.kernel_w * cin;
  const std::size_t sh = shape_.stride_h, sw = shape_.stride_w;
  // Pixel (0,0)'s receptive field starts at the top-left of the padded border.
  const float* origin = input.data - shape_.pad_h * input.row_stride - shape_.pad_w * cin;

  auto run_tiles = [&](std::size_t begin, std::size_t end) {
    const float* a_rows[kMaxMr];
    float* c_rows[kMaxMr];
    for (std::size_t t = begin; t < end; ++t) {
      const std::size_t nt = t / m_tiles;
      const std::size_t mt = t % m_tiles;
      const std::size_t m0 = mt * mr;
      const std::size_t m_valid = m_total - m0 < mr ? m_total - m0 : mr;
      const std::size_t n0 = nt * nr;
      const std::size_t n_valid = shape_.out_channels - n0 < nr ? shape_.out_channels - n0 : nr;
      for (std::size_t i = 0; i < mr; ++i) {
        const std::size_t m = m0 + (i < m_valid ? i : m_valid - 1);
        const std::size_t oh = m / wo, ow = m % wo;
        a_rows[i] = origin + oh * sh * input.row_stride + ow * sw * cin;
        c_rows[i] = output.data + oh * output.row_stride + ow * output.channels + n0;
      }
      ConvTileArgs args{a_rows, shape_.kernel_h, row_run, input.row_stride,
                        packed_.data() + nt * panel_floats_, c_rows, m_valid, n_valid, activation_, slope_};
      variant.tile(args);
    }
  };
  parallel_blocks(threads, tiles, run_tiles);
}

}  // namespace fusion
