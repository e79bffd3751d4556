// The sse2 kernel path: the micro-kernel templates of kernels_impl.hpp instantiated for
// xsimd::sse2, conv tiles of 4x8. Compiled with the x86-64 baseline (no extra flags); exports only
// kernel_table_sse2().
#include <xsimd/xsimd.hpp>

#include "kernels/kernels_impl.hpp"
#include "kernels/winograd_kernels_impl.hpp"

namespace fusion {
namespace {

using Arch = xsimd::sse2;
constexpr std::size_t kVectors = 2;  // NR = 8 floats

const KernelTable table = {
    Isa::sse2,
    kVectors * xsimd::batch<float, Arch>::size,
    {
     {"f32_conv_gemm_bias_act_4x8__sse2", 4, &conv_tile<Arch, 4, kVectors>},
    },
    1,
    "f32_linear_bias_act_4rows__sse2",
    &linear_rows<Arch>,
    "f32_avg_pool__sse2",
    &avg_pool<Arch>,
    "f32_sigmoid__sse2",
    &sigmoid<Arch>,
    &fma_peak<Arch>,
    12 * 2 * xsimd::batch<float, Arch>::size,
    {"f32_winograd_f4x4_input__sse2", &winograd_input<Arch>, "f32_winograd_f4x4_output_bias_act__sse2", &winograd_output<Arch>},
};

}  // namespace

const KernelTable& kernel_table_sse2() { return table; }

}  // namespace fusion
