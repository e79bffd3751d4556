// The avx2 kernel path: the micro-kernel templates of kernels_impl.hpp instantiated for
// xsimd::fma3<xsimd::avx2>, conv tiles of 6x16, 4x16. Compiled with -mavx2 -mfma -mf16c (x86-64-v3);
// exports only kernels_avx2(), its registry entries.
#include <xsimd/xsimd.hpp>

#include "kernels/kernels_impl.hpp"
#include "kernels/winograd_kernels_impl.hpp"

namespace fusion {
namespace {

using Arch = xsimd::fma3<xsimd::avx2>;

constexpr KernelEntry entries[] = {  // constant-initialised: no start-up code compiled with this file's flags
    FUSION_F32_CONV_ENTRY(Isa::avx2, "avx2", "fma3_avx2", 6, 16),
    FUSION_F32_CONV_ENTRY(Isa::avx2, "avx2", "fma3_avx2", 4, 16),
    FUSION_F32_PATH_ENTRIES(Isa::avx2, "avx2", "fma3_avx2"),
};

}  // namespace

KernelList kernels_avx2() { return {entries, sizeof(entries) / sizeof(entries[0])}; }

}  // namespace fusion
