// Conv2d operator: weight packing and the threaded loop over tiles (see conv2d.hpp).
#include "fusion/kernels/conv2d.hpp"

#include "conv_tiles.hpp"
#include "kernels/conv2d_bf16.hpp"
#include "kernels/conv2d_int8.hpp"
#include "kernels/winograd_bf16_conv.hpp"
#include "kernels/winograd_conv.hpp"

#include <stdexcept>
#include <string>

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
    : kernels_(&kernels), shape_(shape), activation_(activation), slope_(slope), element_(plan.element) {
  if (plan.element == ElementType::bf16) {
    const Bf16KernelTable* bf16 = kernels.bf16 ? kernels.bf16() : nullptr;
    if (bf16 == nullptr)
      throw std::invalid_argument("Conv2d bf16: expected a CPU with AVX512_BF16 on the avx512 path, found the " +
                                  std::string(isa_name(kernels.isa)) + " path without it");
    if (plan.algorithm == ConvAlgorithm::winograd)
      winograd_bf16_ = std::make_unique<WinogradBf16Conv>(*bf16, shape, weight, bias, activation, slope, plan.height,
                                                          plan.width);
    else
      bf16_ = std::make_unique<Conv2dBf16>(*bf16, shape, weight, bias, activation, slope,
                                           plan.amx ? bf16_amx_kernels() : nullptr);
    return;
  }
  if (plan.element == ElementType::int8) {
    const Int8KernelTable* int8 = int8_kernels(kernels.isa);
    if (int8 == nullptr)
      throw std::invalid_argument("Conv2d int8: expected the avx512 or avx2 kernel path, found the " +
                                  std::string(isa_name(kernels.isa)) + " path");
    if (plan.algorithm == ConvAlgorithm::winograd)
      throw std::invalid_argument("Conv2d int8: expected the direct algorithm, found winograd");
    int8_ = std::make_unique<Conv2dInt8>(*int8, shape, weight, bias, activation, slope, plan.input,
                                         plan.amx && kernels.isa == Isa::avx512 ? int8_amx_kernels() : nullptr);
    return;
  }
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

bool Conv2d::winograd_applies(const Conv2dShape& shape, ElementType e, std::size_t height, std::size_t width) {
  if (e == ElementType::f32) return WinogradConv::applies(shape, height, width);
  if (e == ElementType::bf16) return WinogradBf16Conv::applies(shape, height, width);
  return false;
}

std::size_t Conv2d::winograd_tiles(ElementType e, std::size_t out_height, std::size_t out_width) {
  if (e == ElementType::f32) return WinogradConv::tile_count(out_height, out_width);
  if (e == ElementType::bf16) return WinogradBf16Conv::tile_count(out_height, out_width);
  return 0;
}

bool Conv2d::direct_runs_on_amx(const Conv2dShape& shape, ElementType e) {
  if (e == ElementType::bf16) return bf16_amx_kernels() != nullptr && Conv2dBf16::amx_applies(shape);
  if (e == ElementType::int8) return int8_amx_kernels() != nullptr && Conv2dInt8::amx_applies(shape);
  return false;
}

bool Conv2d::uses_amx() const { return (bf16_ && bf16_->uses_amx()) || (int8_ && int8_->uses_amx()); }

const char* Conv2d::algorithm_name() const {
  switch (element_) {
    case ElementType::bf16: return winograd_bf16_ ? "winograd_f2x2_bf16" : "bf16";
    case ElementType::int8: return "int8";
    case ElementType::f32: break;
  }
  return winograd_ ? "winograd_f4x4" : "direct";
}

namespace {

[[noreturn]] void wrong_element(const char* which, ElementType expected, ElementType found) {
  throw std::invalid_argument(std::string("Conv2d run: ") + which + ": expected " +
                              std::string(element_type_name(expected)) + ", found " +
                              std::string(element_type_name(found)));
}

}  // namespace

void Conv2d::run(const TensorView& input, const TensorView& output, int threads) const {
  if (input.element != element_) wrong_element("input", element_, input.element);
  if (output.element != element_ && output.element != ElementType::f32)
    wrong_element("output", element_, output.element);
  const bool f32_out = output.element == ElementType::f32;
  switch (element_) {
    case ElementType::f32:
      run(input.f32(), output.f32(), threads);
      return;
    case ElementType::bf16:
      if (winograd_bf16_) {
        if (f32_out) winograd_bf16_->run(input.bf16(), output.f32(), threads);
        else winograd_bf16_->run(input.bf16(), output.bf16(), threads);
      } else {
        if (f32_out) bf16_->run(input.bf16(), output.f32(), threads);
        else bf16_->run(input.bf16(), output.bf16(), threads);
      }
      return;
    case ElementType::int8:
      if (f32_out) int8_->run(input.u8(), output.f32(), threads);
      else int8_->run(input.u8(), output.u8(), output.quant, threads);
      return;
  }
}

void Conv2d::run(const ImageView& input, const ImageView& output, int threads) const {
  if (element_ != ElementType::f32) wrong_element("input", element_, ElementType::f32);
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
