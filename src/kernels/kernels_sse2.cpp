// The sse2 kernel path: the micro-kernel templates of kernels_impl.hpp instantiated for
// xsimd::sse2, conv tiles of 4x8. Compiled with the x86-64 baseline (no extra flags); exports only
// kernels_sse2(), its registry entries.
#include <xsimd/xsimd.hpp>

#include "kernels/kernels_impl.hpp"
#include "kernels/winograd_kernels_impl.hpp"

namespace fusion {
namespace {

using Arch = xsimd::sse2;

constexpr KernelEntry entries[] = {  // constant-initialised: no start-up code compiled with this file's flags
    FUSION_F32_CONV_ENTRY(Isa::sse2, "sse2", "sse2", 4, 8),
    FUSION_F32_PATH_ENTRIES(Isa::sse2, "sse2", "sse2"),
};

}  // namespace

KernelList kernels_sse2() { return {entries, sizeof(entries) / sizeof(entries[0])}; }

}  // namespace fusion
