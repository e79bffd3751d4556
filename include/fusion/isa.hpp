// The kernel paths (cpu_features.hpp detects them; NetworkOptions::isa forces one). A public header
// of the bottom layer, outside include/fusion/kernels/, so that the embedding API names the path
// without the kernel headers (tools/check_layers.py places it in the kernels layer).
#pragma once

#include <string_view>

namespace fusion {

enum class Isa { sse2 = 0, avx2 = 1, avx512 = 2 };

std::string_view isa_name(Isa isa);

// Parses "avx512", "avx2" or "sse2"; throws std::runtime_error naming the value otherwise.
Isa parse_isa(std::string_view name);

}  // namespace fusion
