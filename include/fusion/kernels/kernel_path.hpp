// A kernel path (one instruction set's micro-kernels, chosen once at run time) as the operators
// (conv2d.hpp, linear.hpp, avg_pool.hpp) take it: an opaque table. What the micro-kernels take and
// how they are listed are internal to the kernels library (src/kernels/kernel_table.hpp,
// src/kernels/kernel_registry.hpp).
#pragma once

#include <cstddef>

#include "fusion/isa.hpp"
#include "fusion/kernels/element_type.hpp"

namespace fusion {

enum class Activation { none = 0, relu = 1, leaky_relu = 2 };

struct KernelTable;  // src/kernels/kernel_table.hpp: the path's kernels, selected from the registry

// The table of one path. Calling a path the CPU cannot run is the caller's error (check
// runnable_isas() first).
const KernelTable& kernel_table(Isa isa);

Isa kernel_path_isa(const KernelTable& path);
// Whether this CPU runs the path's operators in element type e: f32 always; bf16 on the avx512
// path of a CPU with AVX512_BF16; int8 on the avx512 and avx2 paths (AVX512-VNNI, AVX-VNNI or AVX2).
bool kernel_path_runs(const KernelTable& path, ElementType e);

// y[i] = 1 / (1 + exp(-x[i])) for i < n through the path's kernel; x and y may alias.
void sigmoid(const KernelTable& path, const float* x, float* y, std::size_t n);

}  // namespace fusion
