// The avx512 kernel path: the micro-kernel templates of kernels_impl.hpp instantiated for
// xsimd::avx512f, conv tiles of 13x32, 12x32, 7x32. Compiled with -mavx512f and friends; exports only
// kernels_avx512(), its registry entries.
#include <xsimd/xsimd.hpp>

#include "kernels/kernels_impl.hpp"
#include "kernels/winograd_kernels_impl.hpp"

namespace fusion {
namespace {

using Arch = xsimd::avx512f;

constexpr KernelEntry entries[] = {  // constant-initialised: no start-up code compiled with this file's flags
    FUSION_F32_CONV_ENTRY(Isa::avx512, "avx512f", "avx512f", 13, 32),
    FUSION_F32_CONV_ENTRY(Isa::avx512, "avx512f", "avx512f", 12, 32),
    FUSION_F32_CONV_ENTRY(Isa::avx512, "avx512f", "avx512f", 7, 32),
    FUSION_F32_PATH_ENTRIES(Isa::avx512, "avx512f", "avx512f"),
};

}  // namespace

KernelList kernels_avx512() { return {entries, sizeof(entries) / sizeof(entries[0])}; }

}  // namespace fusion
