// The neon64 kernel path (aarch64): the micro-kernel templates of kernels_impl.hpp instantiated for
// xsimd::neon64, conv tiles of 6x16, 4x16. Advanced SIMD has 32 128-bit registers: a 6x16 tile keeps
// 24 accumulators, 4 panel vectors and one broadcast in registers. Compiled with the aarch64
// baseline (NEON and FMA are part of it); exports only kernels_neon64(), its registry entries.
#include <xsimd/xsimd.hpp>

#include "kernels/kernels_impl.hpp"
#include "kernels/winograd_kernels_impl.hpp"

namespace fusion {
namespace {

using Arch = xsimd::neon64;

constexpr KernelEntry entries[] = {  // constant-initialised: no start-up code compiled with this file's flags
    FUSION_F32_CONV_ENTRY(Isa::neon64, "neon64", "neon64", 6, 16),
    FUSION_F32_CONV_ENTRY(Isa::neon64, "neon64", "neon64", 4, 16),
    FUSION_F32_PATH_ENTRIES(Isa::neon64, "neon64", "neon64"),
};

}  // namespace

KernelList kernels_neon64() { return {entries, sizeof(entries) / sizeof(entries[0])}; }

}  // namespace fusion
