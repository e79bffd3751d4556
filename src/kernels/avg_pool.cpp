// Average pooling operator (see avg_pool.hpp): shape arithmetic around the per-ISA kernel.
#include "fusion/kernels/avg_pool.hpp"

#include "kernels/kernel_table.hpp"

namespace fusion {

std::size_t pool_output_size(std::size_t in, std::size_t kernel, std::size_t stride) {
  if (stride == 0 || kernel == 0 || in < kernel) return 0;
  return (in - kernel) / stride + 1;
}

void avg_pool(const KernelTable& kernels, const AvgPoolShape& shape, const ImageView& input, const ImageView& output) {
  AvgPoolArgs args{input.data,     input.row_stride, output.data,    output.row_stride, output.height,
                   output.width,   input.channels,   shape.kernel_h, shape.kernel_w,    shape.stride_h,
                   shape.stride_w};
  kernels.avg_pool.fn(args);
}

}  // namespace fusion
