// Every micro-kernel this build carries, as one list: (operation, element type, kernel path,
// instruction set, tile shape, name, function). The per-path tables (kernel_table.hpp) are where the
// operators find their kernels; the registry is the one place that lists them all, whether this CPU
// can run them or not, so that the tests' sweep (tests/test_kernel_sweep.cpp), the benchmark tiers
// and `fusion info --kernels` cover each kernel without knowing its table.
//   conv_tile        an MR x NR tile of the implicit-GEMM convolution (f32, bf16, int8)
//   amx_conv         a block of the convolution on Intel AMX tiles (bf16, int8)
//   winograd_input   the Winograd input transform of one tile (f32 F(4x4), bf16 F(2x2))
//   winograd_output  the Winograd output transform of one tile
//   linear_rows      batch-1 Linear rows (f32, bf16)
//   avg_pool, sigmoid, fma_peak (f32)
#pragma once

#include <cstddef>
#include <string_view>
#include <variant>
#include <vector>

#include "fusion/kernels/element_type.hpp"
#include "kernels/kernel_table.hpp"

namespace fusion {

enum class KernelOp { conv_tile, amx_conv, winograd_input, winograd_output, linear_rows, avg_pool, sigmoid, fma_peak };

std::string_view kernel_op_name(KernelOp op);

using KernelFn = std::variant<ConvTileFn, Bf16ConvTileFn, Int8ConvTileFn, Bf16AmxConvFn, Int8AmxConvFn, WinogradInputFn,
                              WinogradOutputFn, Bf16WinogradInputFn, Bf16WinogradOutputFn, LinearFn, Bf16LinearFn,
                              AvgPoolFn, SigmoidFn, FmaPeakFn>;

struct KernelEntry {
  KernelOp op;
  ElementType element;
  Isa path;                    // the kernel path whose operators use it
  std::string_view isa;        // the instruction set it needs: "avx512f", "avx512bf16", "avx512vnni", "avxvnni",
                               // "avx2", "sse2", "amx-bf16", "amx-int8", "neon64"
  std::size_t mr = 0, nr = 0;  // conv_tile: the tile (nr also for amx_conv)
  const char* name;
  KernelFn fn;
  bool runnable;               // this CPU (and, for AMX, Linux) runs it
};

// All of this build's kernels, runnable or not, in a fixed order (path, then element type, then
// operation, largest MR first).
const std::vector<KernelEntry>& kernel_registry();

// The registry's kernel of one operation and element type on a path (the last one listed: there is
// one per path but for conv tiles), or nullptr.
const KernelEntry* registry_kernel(Isa path, KernelOp op, ElementType element);

}  // namespace fusion
