// The neon64 kernel path (aarch64): the micro-kernel templates of kernels_impl.hpp instantiated for
// xsimd::neon64, conv tiles of 6x16, 4x16. Advanced SIMD has 32 128-bit registers: a 6x16 tile keeps
// 24 accumulators, 4 panel vectors and one broadcast in registers. Compiled with the aarch64
// baseline (NEON and FMA are part of it); exports only kernel_table_neon64().
#include <xsimd/xsimd.hpp>

#include "kernels/kernels_impl.hpp"
#include "kernels/winograd_kernels_impl.hpp"

namespace fusion {
namespace {

using Arch = xsimd::neon64;
constexpr std::size_t kVectors = 4;  // NR = 16 floats

const KernelTable table = {
    Isa::neon64,
    kVectors * xsimd::batch<float, Arch>::size,
    {
     {"f32_conv_gemm_bias_act_6x16__neon64", 6, &conv_tile<Arch, 6, kVectors>},
     {"f32_conv_gemm_bias_act_4x16__neon64", 4, &conv_tile<Arch, 4, kVectors>},
    },
    2,
    "f32_linear_bias_act_4rows__neon64",
    &linear_rows<Arch>,
    "f32_avg_pool__neon64",
    &avg_pool<Arch>,
    "f32_sigmoid__neon64",
    &sigmoid<Arch>,
    &fma_peak<Arch>,
    12 * 2 * xsimd::batch<float, Arch>::size,
    {"f32_winograd_f4x4_input__neon64", &winograd_input<Arch>, "f32_winograd_f4x4_output_bias_act__neon64", &winograd_output<Arch>},
};

}  // namespace

const KernelTable& kernel_table_neon64() { return table; }

}  // namespace fusion
