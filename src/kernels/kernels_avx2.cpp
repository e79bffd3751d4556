// The avx2 kernel path: the micro-kernel templates of kernels_impl.hpp instantiated for
// xsimd::fma3<xsimd::avx2>, conv tiles of 6x16, 4x16. Compiled with -mavx2 -mfma -mf16c (x86-64-v3); exports only
// kernel_table_avx2().
#include <xsimd/xsimd.hpp>

#include "kernels/kernels_impl.hpp"
#include "kernels/winograd_kernels_impl.hpp"

namespace fusion {
namespace {

using Arch = xsimd::fma3<xsimd::avx2>;
constexpr std::size_t kVectors = 2;  // NR = 16 floats

const KernelTable table = {
    Isa::avx2,
    kVectors * xsimd::batch<float, Arch>::size,
    {
     {"f32_conv_gemm_bias_act_6x16__fma3_avx2", 6, &conv_tile<Arch, 6, kVectors>},
     {"f32_conv_gemm_bias_act_4x16__fma3_avx2", 4, &conv_tile<Arch, 4, kVectors>},
    },
    2,
    "f32_linear_bias_act_4rows__fma3_avx2",
    &linear_rows<Arch>,
    "f32_avg_pool__fma3_avx2",
    &avg_pool<Arch>,
    "f32_sigmoid__fma3_avx2",
    &sigmoid<Arch>,
    &fma_peak<Arch>,
    12 * 2 * xsimd::batch<float, Arch>::size,
    {"f32_winograd_f4x4_input__fma3_avx2", &winograd_input<Arch>, "f32_winograd_f4x4_output_bias_act__fma3_avx2", &winograd_output<Arch>},
};

}  // namespace

const KernelTable& kernel_table_avx2() { return table; }

}  // namespace fusion
