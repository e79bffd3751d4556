// The avx512 kernel path: the micro-kernel templates of kernels_impl.hpp instantiated for
// xsimd::avx512f, conv tiles of 13x32, 12x32, 7x32. Compiled with -mavx512f and friends; exports only
// kernel_table_avx512().
#include <xsimd/xsimd.hpp>

#include "kernels/kernels_impl.hpp"
#include "kernels/winograd_kernels_impl.hpp"

namespace fusion {
namespace {

using Arch = xsimd::avx512f;
constexpr std::size_t kVectors = 2;  // NR = 32 floats

const KernelTable table = {
    Isa::avx512,
    kVectors * xsimd::batch<float, Arch>::size,
    {
     {"f32_conv_gemm_bias_act_13x32__avx512f", 13, &conv_tile<Arch, 13, kVectors>},
     {"f32_conv_gemm_bias_act_12x32__avx512f", 12, &conv_tile<Arch, 12, kVectors>},
     {"f32_conv_gemm_bias_act_7x32__avx512f", 7, &conv_tile<Arch, 7, kVectors>},
    },
    3,
    "f32_linear_bias_act_4rows__avx512f",
    &linear_rows<Arch>,
    "f32_avg_pool__avx512f",
    &avg_pool<Arch>,
    "f32_sigmoid__avx512f",
    &sigmoid<Arch>,
    &fma_peak<Arch>,
    12 * 2 * xsimd::batch<float, Arch>::size,
    {"f32_winograd_f4x4_input__avx512f", &winograd_input<Arch>, "f32_winograd_f4x4_output_bias_act__avx512f", &winograd_output<Arch>},
    &bf16_kernels,
};

}  // namespace

const KernelTable& kernel_table_avx512() { return table; }

}  // namespace fusion
