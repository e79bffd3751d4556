// Conv2d operator: the plan's checks and the choice between the two algorithms (see conv2d.hpp);
// the algorithms are direct_conv.cpp and winograd_conv.cpp.
#include "fusion/kernels/conv2d.hpp"

#include <stdexcept>
#include <string>

#include "kernels/direct_conv.hpp"
#include "kernels/kernel_table.hpp"
#include "kernels/winograd_conv.hpp"

namespace fusion {
std::size_t conv_output_size(std::size_t in, std::size_t kernel, std::size_t stride, std::size_t pad) {
  if (stride == 0 || in + 2 * pad < kernel) return 0;
  return (in + 2 * pad - kernel) / stride + 1;
}

Conv2d::Conv2d() = default;
Conv2d::Conv2d(Conv2d&&) noexcept = default;
Conv2d& Conv2d::operator=(Conv2d&&) noexcept = default;
Conv2d::~Conv2d() = default;

namespace {

[[noreturn]] void refuse_element(const KernelTable& kernels, ElementType e) {
  const std::string name = "Conv2d " + std::string(element_type_name(e)) + ": expected ";
  if (e == ElementType::bf16)
    throw std::invalid_argument(name + "a CPU with AVX512_BF16 on the avx512 path, found the " +
                                std::string(isa_name(kernels.isa)) + " path without it");
  throw std::invalid_argument(name + "the avx512 or avx2 kernel path, found the " + std::string(isa_name(kernels.isa)) +
                              " path");
}

}  // namespace

Conv2d::Conv2d(const KernelTable& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
               Activation activation, float slope, const ConvPlan& plan)
    : shape_(shape), element_(plan.element) {
  const ElementKernels& k = kernels.of(plan.element);
  if (!k.runs) refuse_element(kernels, plan.element);
  if (plan.algorithm == ConvAlgorithm::winograd) {
    if (WinogradConv::tile_size(plan.element) == 0)
      throw std::invalid_argument("Conv2d " + std::string(element_type_name(plan.element)) +
                                  ": expected the direct algorithm, found winograd");
    winograd_ = std::make_unique<WinogradConv>(k, shape, weight, bias, activation, slope, plan.height, plan.width);
  } else {
    direct_ = std::make_unique<DirectConv>(k, shape, weight, bias, activation, slope, plan.input, plan.amx);
  }
}

bool Conv2d::winograd_applies(const Conv2dShape& shape, ElementType e, std::size_t height, std::size_t width) {
  return WinogradConv::applies(shape, e, height, width);
}

std::size_t Conv2d::winograd_tiles(ElementType e, std::size_t out_height, std::size_t out_width) {
  return WinogradConv::tile_count(e, out_height, out_width);
}

bool Conv2d::direct_runs_on_amx(const Conv2dShape& shape, ElementType e) {
  return e != ElementType::f32 && kernel_table(Isa::avx512).of(e).amx && DirectConv::amx_applies(shape, e);
}

bool Conv2d::uses_amx() const { return direct_ && direct_->uses_amx(); }

const char* Conv2d::algorithm_name() const {
  switch (element_) {
    case ElementType::bf16: return winograd_ ? "winograd_f2x2_bf16" : "bf16";
    case ElementType::int8: return "int8";
    case ElementType::f32: break;
  }
  return winograd_ ? "winograd_f4x4" : "direct";
}

const char* Conv2d::kernel_name(std::size_t out_height, std::size_t out_width) const {
  if (winograd_) return winograd_->kernel_name();
  return direct_ ? direct_->kernel_name(out_height * out_width) : "";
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
  if (winograd_) winograd_->run(input, output, threads);
  else direct_->run(input, output, threads);
}

void Conv2d::run(const ImageView& input, const ImageView& output, int threads) const {
  run(TensorView(input), TensorView(output), threads);
}

}  // namespace fusion
