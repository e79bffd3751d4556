// Every micro-kernel this build carries, as one list: (operation, element type, kernel path,
// instruction set, tile shape, name, function). Each per-ISA file exports its entries
// (KernelList); the registry joins them and marks what this CPU runs. It is the one place kernels
// are found: the per-path tables the operators use are selected from it once (kernel_table.hpp),
// and the tests' sweep (tests/test_kernel_sweep.cpp), the benchmark tiers and `fusion info
// --kernels` cover each kernel without knowing where it is used.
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

#include "fusion/isa.hpp"
#include "fusion/kernels/element_type.hpp"
#include "kernels/kernel_args.hpp"

namespace fusion {

enum class KernelOp { conv_tile, amx_conv, winograd_input, winograd_output, linear_rows, avg_pool, sigmoid, fma_peak };

std::string_view kernel_op_name(KernelOp op);

// One function type per operation (kernel_args.hpp), in KernelOp's order.
using KernelFn =
    std::variant<ConvTileFn, AmxConvFn, WinogradInputFn, WinogradOutputFn, LinearFn, AvgPoolFn, SigmoidFn, FmaPeakFn>;

struct KernelEntry {
  KernelOp op;
  ElementType element;
  Isa path;                    // the kernel path it belongs to
  std::string_view isa;        // the instruction set it needs: "avx512f", "avx512bf16", "avx512vnni", "avxvnni",
                               // "avx2", "sse2", "amx-bf16", "amx-int8", "neon64"
  std::size_t mr = 0, nr = 0;  // conv_tile: the tile (nr also for amx_conv)
  const char* name = "";
  KernelFn fn;
  std::size_t flops_per_iteration = 0;  // fma_peak: 12 accumulators x lanes x 2
  bool runnable = false;                // this CPU (and, for AMX, Linux) runs it: set by the registry
};

// The entries of one per-ISA file, in its order (conv tiles largest MR first).
struct KernelList {
  const KernelEntry* entries;
  std::size_t count;
};
KernelList kernels_sse2();          // kernels_sse2.cpp
KernelList kernels_avx2();          // kernels_avx2.cpp
KernelList kernels_avx512();        // kernels_avx512.cpp
KernelList kernels_avx512_bf16();   // kernels_avx512_bf16.cpp
KernelList kernels_avx512_vnni();   // kernels_avx512_vnni.cpp
KernelList kernels_avxvnni_int8();  // kernels_avxvnni_int8.cpp
KernelList kernels_avx2_int8();     // kernels_avx2_int8.cpp
KernelList kernels_amx();           // kernels_amx.cpp
KernelList kernels_neon64();        // kernels_neon64.cpp

// The entry of one conv tile, in a per-ISA file's list: named
// `<element>_conv_gemm_bias_act_<MR>x<NR>__<SUFFIX>` (SUFFIX, ISA: string literals; MR, NR: numbers).
#define FUSION_CONV_TILE_ENTRY(ELEMENT, PATH, ISA, SUFFIX, MR, NR, FN)                                          \
  KernelEntry {                                                                                                  \
    KernelOp::conv_tile, ElementType::ELEMENT, PATH, ISA, MR, NR, #ELEMENT "_conv_gemm_bias_act_" #MR "x" #NR "__" SUFFIX, \
        KernelFn { FN }                                                                                          \
  }

// Whether this CPU (and OS) runs code of an instruction set named as in KernelEntry::isa.
bool instruction_set_runs(std::string_view isa);

// All of this build's kernels, runnable or not, in a fixed order: by path (avx512, avx2, sse2;
// neon64), within a path f32 first, then bf16, then int8 (AVX512-VNNI, AVX-VNNI, AVX2), AMX last.
// Where two instruction sets offer one element type on a path, the earlier is the preferred one.
const std::vector<KernelEntry>& kernel_registry();

// The kernel the operators of `path` use for op and element type (the path's selection,
// kernel_table.hpp; for conv tiles the largest MR), or nullptr where there is none.
const KernelEntry* registry_kernel(Isa path, KernelOp op, ElementType element);

}  // namespace fusion
