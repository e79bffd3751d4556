// The avx512 kernel path: the micro-kernel templates of kernels_impl.hpp instantiated for
// xsimd::avx512f, 12x32 conv tiles. Compiled with -mavx512f and friends; exports only
// kernel_table_avx512().
#include <xsimd/xsimd.hpp>

#include "kernels/kernels_impl.hpp"

namespace fusion {
namespace {

using Arch = xsimd::avx512f;
constexpr std::size_t kMr = 12;
constexpr std::size_t kVectors = 2;  // NR = 32 floats

const KernelTable table = {
    Isa::avx512,
    "f32_conv_gemm_bias_act_12x32__avx512f",
    kMr,
    kVectors * xsimd::batch<float, Arch>::size,
    &conv_tile<Arch, kMr, kVectors>,
    "f32_linear_bias_act_4rows__avx512f",
    &linear_rows<Arch>,
    "f32_avg_pool__avx512f",
    &avg_pool<Arch>,
    "f32_sigmoid__avx512f",
    &sigmoid<Arch>,
    &fma_peak<Arch>,
    12 * 2 * xsimd::batch<float, Arch>::size,
};

}  // namespace

const KernelTable& kernel_table_avx512() { return table; }

}  // namespace fusion
