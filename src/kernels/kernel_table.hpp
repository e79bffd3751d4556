// A kernel path as the operators use it: the kernels of one instruction set per operation and
// element type, selected once from the registry (kernel_registry.hpp) when the path is first asked
// for, and held for the life of the process (internal to the kernels library: kernel_path.hpp is
// the opaque name the operators' users see).
//
// Selection, per (path, element type): the path's own entries the CPU runs, the first instruction
// set in registry order; int8 on the avx512 path falls back to the avx2 path's (AVX-VNNI, else
// AVX2: the same results, bit for bit) on a CPU without AVX512-VNNI. f32 always has the path's
// kernels; bf16 and int8 may have none (`runs` false), and the operators refuse them naming the path.
#pragma once

#include <cstddef>
#include <string_view>

#include "fusion/isa.hpp"
#include "fusion/kernels/element_type.hpp"
#include "fusion/kernels/kernel_path.hpp"
#include "kernels/kernel_args.hpp"

namespace fusion {

// One selected kernel: its registry name and function; empty where the path has none.
template <class Fn>
struct Kernel {
  const char* name = nullptr;
  Fn fn = nullptr;
  explicit operator bool() const { return fn != nullptr; }
};

// One conv micro-kernel: MR rows x the element kernels' NR columns.
struct ConvVariant {
  const char* name;  // e.g. "f32_conv_gemm_bias_act_13x32__avx512f"
  std::size_t mr;
  ConvTileFn tile;
};

// What one element type's operators use on a path.
struct ElementKernels {
  ElementType element = ElementType::f32;
  bool runs = false;
  const char* isa = "";                 // the conv tiles' instruction set, e.g. "avx512vnni"
  std::size_t nr = 0;                   // conv tile columns, common to all variants
  ConvVariant conv[kMaxConvVariants] = {};
  std::size_t conv_count = 0;           // largest MR first
  Kernel<AmxConvFn> amx;                // where the CPU and Linux grant the tiles
  Kernel<WinogradInputFn> winograd_input;
  Kernel<WinogradOutputFn> winograd_output;
  Kernel<LinearFn> linear;
};

struct KernelTable {
  Isa isa = Isa::sse2;
  ElementKernels elements[3];  // indexed by ElementType
  Kernel<AvgPoolFn> avg_pool;
  Kernel<SigmoidFn> sigmoid;
  Kernel<FmaPeakFn> fma_peak;
  std::size_t fma_peak_flops_per_iteration = 0;  // 12 accumulators x lanes x 2

  const ElementKernels& of(ElementType e) const { return elements[static_cast<int>(e)]; }
  // f32's, the kernels every path has.
  std::size_t nr() const { return of(ElementType::f32).nr; }
};

// The element kernels of one instruction set as the selection would build them (its conv tiles,
// and the path's other kernels of e), for tests and benchmarks that time or check a set the path
// would not pick (the AVX2 int8 tiles on a CPU with VNNI); `runs` false where the CPU cannot run it.
ElementKernels element_kernels_of(Isa path, ElementType e, std::string_view isa);

// Of `count` variants (each with an `mr`, largest first), the one that wastes the fewest rows on M
// output pixels (ceil(M / MR) * MR), the larger MR on a tie: 13 divides every camera layer's M of
// the paper network, 7 its conv6 (M = 14).
const ConvVariant& conv_variant_for(const ElementKernels& kernels, std::size_t m);
inline const ConvVariant& conv_variant_for(const KernelTable& table, std::size_t m) {
  return conv_variant_for(table.of(ElementType::f32), m);
}

}  // namespace fusion
