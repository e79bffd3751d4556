// The kernel paths (cpu_features.hpp detects them; NetworkOptions::isa forces one). A public header
// of the bottom layer, outside include/fusion/kernels/, so that the embedding API names the path
// without the kernel headers (tools/check_layers.py places it in the kernels layer).
#pragma once

#include <string_view>

namespace fusion {

// sse2, avx2 and avx512 are the x86-64 paths (each runs the ones below it); neon64 is the 64-bit Arm
// path (Advanced SIMD, mandatory on aarch64), the only one an aarch64 build carries.
enum class Isa { sse2 = 0, avx2 = 1, avx512 = 2, neon64 = 3 };

std::string_view isa_name(Isa isa);

// Parses the name of a path of the architecture the engine is built for: "avx512", "avx2" or "sse2"
// on x86-64, "neon64" on aarch64; throws std::runtime_error naming the value and those paths otherwise.
Isa parse_isa(std::string_view name);

}  // namespace fusion
