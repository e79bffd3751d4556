// Conv2d operator: weight packing and the threaded loop over tiles (see conv2d.hpp).
#include "fusion/kernels/conv2d.hpp"

#include "conv_tiles.hpp"
#include "fusion/kernels/winograd_conv.hpp"

#include <stdexcept>

namespace fusion {
std::size_t conv_output_size(std::size_t in, std::size_t kernel, std::size_t stride, std::size_t pad) {
  if (stride == 0 || in + 2 * pad < kernel) return 0;
  return (in + 2 * pad - kernel) / stride + 1;
}

Conv2d::Conv2d() = default;
Conv2d::Conv2d(Conv2d&&) noexcept = default;
Conv2d& Conv2d::operator=(Conv2d&&) noexcept = default;
Conv2d::~Conv2d() = default;

Conv2d::Conv2d(const KernelTable& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
               Activation activation, float slope, const ConvPlan& plan)
    : kernels_(&kernels), shape_(shape), activation_(activation), slope_(slope) {
  if (plan.algorithm == ConvAlgorithm::winograd) {
    winograd_ = std::make_unique<WinogradConv>(kernels, shape, weight, bias, activation, slope, plan.height, plan.width);
    return;
  }
  for (std::size_t i = 0; i < kernels.conv_count; ++i)
    if (kernels.conv[i].mr > kMaxMr) throw std::logic_error("Conv2d: tile MR larger than kMaxMr");
  const std::size_t nr = kernels.nr;
  const std::size_t k_total = shape.kernel_h * shape.kernel_w * shape.in_channels;
  const std::size_t panels = (shape.out_channels + nr - 1) / nr;
  panel_floats_ = conv_tiles::panel_bytes<float>(nr, k_total) / sizeof(float);  // NR + K * NR
  packed_ = AlignedFloats(panels * panel_floats_);
  conv_tiles::pack_panels<float>(shape, nr, weight, bias, reinterpret_cast<unsigned char*>(packed_.data()),
                                 [](float v) { return v; });
}

void Conv2d::run(const ImageView& input, const ImageView& output, int threads) const {
  if (winograd_) {
    winograd_->run(input, output, threads);
    return;
  }
  const KernelTable& kt = *kernels_;
  const ConvVariant& variant = conv_variant_for(kt, output.height * output.width);
  const std::size_t cin = shape_.in_channels;
  // Pixel (0,0)'s receptive field starts at the top-left of the padded border.
  const float* origin = input.data - shape_.pad_h * input.row_stride - shape_.pad_w * cin;
  conv_tiles::for_each_tile(shape_, output.height, output.width, variant.mr, kt.nr, origin, input.row_stride, threads,
                            [&](const conv_tiles::Tile<float>& t) {
                              float* c_rows[kMaxMr];
                              for (std::size_t i = 0; i < variant.mr; ++i)
                                c_rows[i] = output.data + t.out_row[i] * output.row_stride + t.out_col[i] * output.channels + t.n0;
                              const ConvTileArgs args{t.a_rows, shape_.kernel_h, shape_.kernel_w * cin, input.row_stride,
                                                      packed_.data() + t.panel * panel_floats_, c_rows, t.m_valid,
                                                      t.n_valid, activation_, slope_};
                              variant.tile(args);
                            });
}

}  // namespace fusion
