// The per-path tables, selected from the registry once per path (see kernel_table.hpp), and what
// kernel_path.hpp asks of a path.
#include "kernels/kernel_table.hpp"

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "kernels/kernel_registry.hpp"

namespace fusion {
namespace {

// The paths whose entries a path's operators of element type e may use, preferred first.
std::size_t candidate_paths(Isa path, ElementType e, Isa (&out)[2]) {
  out[0] = path;
  if (path == Isa::avx512 && e == ElementType::int8) {
    out[1] = Isa::avx2;
    return 2;
  }
  return 1;
}

template <class Fn>
Kernel<Fn> kernel_of(const KernelEntry& e) {
  return {e.name, std::get<Fn>(e.fn)};
}

// only_isa empty: the selection rule; else that instruction set's conv tiles, on whichever candidate path has them.
ElementKernels select_element(Isa path, ElementType element, std::string_view only_isa = {}) {
  ElementKernels k;
  k.element = element;
  const std::vector<KernelEntry>& registry = kernel_registry();
  // f32 takes its path's entries (running the path is the caller's check); the others need the CPU's extension.
  auto usable = [&](const KernelEntry& e) {
    return (element == ElementType::f32 || e.runnable) && (only_isa.empty() || e.op != KernelOp::conv_tile || e.isa == only_isa);
  };
  Isa paths[2];
  const std::size_t path_count = candidate_paths(path, element, paths);
  for (std::size_t p = 0; p < path_count && k.conv_count == 0; ++p) {
    for (const KernelEntry& e : registry) {
      if (e.op != KernelOp::conv_tile || e.element != element || e.path != paths[p] || !usable(e)) continue;
      if (k.conv_count == 0) {
        k.isa = e.isa.data();
        k.nr = e.nr;
      } else if (e.isa != k.isa) {
        continue;  // another instruction set of the same path: the first one is preferred
      }
      if (k.conv_count == kMaxConvVariants) throw std::logic_error("kernel registry: more conv tiles than kMaxConvVariants");
      if (e.mr > kMaxMr || e.nr != k.nr) throw std::logic_error(std::string("kernel registry: conv tile ") + e.name +
                                                               " has an MR above kMaxMr or another NR");
      k.conv[k.conv_count++] = ConvVariant{e.name, e.mr, std::get<ConvTileFn>(e.fn)};
    }
  }
  k.runs = k.conv_count > 0;
  if (!k.runs) return k;
  for (const KernelEntry& e : registry) {
    if (e.element != element || e.path != path || !usable(e)) continue;
    switch (e.op) {
      case KernelOp::amx_conv:
        if (e.runnable && e.nr == k.nr && !k.amx) k.amx = kernel_of<AmxConvFn>(e);  // the same panels
        break;
      case KernelOp::winograd_input:
        if (!k.winograd_input) k.winograd_input = kernel_of<WinogradInputFn>(e);
        break;
      case KernelOp::winograd_output:
        if (!k.winograd_output) k.winograd_output = kernel_of<WinogradOutputFn>(e);
        break;
      case KernelOp::linear_rows:
        if (!k.linear) k.linear = kernel_of<LinearFn>(e);
        break;
      default: break;
    }
  }
  return k;
}

KernelTable select_path(Isa path) {
  KernelTable t;
  t.isa = path;
  for (ElementType e : {ElementType::f32, ElementType::bf16, ElementType::int8})
    t.elements[static_cast<int>(e)] = select_element(path, e);
  if (!t.of(ElementType::f32).runs)
    throw std::logic_error(std::string("kernel registry: no f32 conv tiles on the ") + std::string(isa_name(path)) +
                           " path");
  for (const KernelEntry& e : kernel_registry()) {
    if (e.path != path || e.element != ElementType::f32) continue;
    if (e.op == KernelOp::avg_pool && !t.avg_pool) t.avg_pool = kernel_of<AvgPoolFn>(e);
    if (e.op == KernelOp::sigmoid && !t.sigmoid) t.sigmoid = kernel_of<SigmoidFn>(e);
    if (e.op == KernelOp::fma_peak && !t.fma_peak) {
      t.fma_peak = kernel_of<FmaPeakFn>(e);
      t.fma_peak_flops_per_iteration = e.flops_per_iteration;
    }
  }
  return t;
}

}  // namespace

ElementKernels element_kernels_of(Isa path, ElementType e, std::string_view isa) { return select_element(path, e, isa); }

const KernelTable& kernel_table(Isa isa) {
#if defined(__aarch64__)
  static_cast<void>(isa);  // the one path of the architecture
  static const KernelTable neon64 = select_path(Isa::neon64);
  return neon64;
#else
  switch (isa) {
    case Isa::avx512: {
      static const KernelTable t = select_path(Isa::avx512);
      return t;
    }
    case Isa::avx2: {
      static const KernelTable t = select_path(Isa::avx2);
      return t;
    }
    case Isa::sse2: break;
    case Isa::neon64: break;  // not in an x86-64 build
  }
  static const KernelTable sse2 = select_path(Isa::sse2);
  return sse2;
#endif
}

const ConvVariant& conv_variant_for(const ElementKernels& kernels, std::size_t m) {
  const ConvVariant* best = &kernels.conv[0];
  std::size_t best_rows = (m + best->mr - 1) / best->mr * best->mr;
  for (std::size_t i = 1; i < kernels.conv_count; ++i) {
    const std::size_t rows = (m + kernels.conv[i].mr - 1) / kernels.conv[i].mr * kernels.conv[i].mr;
    if (rows < best_rows) {
      best = &kernels.conv[i];
      best_rows = rows;
    }
  }
  return *best;
}

Isa kernel_path_isa(const KernelTable& path) { return path.isa; }

bool kernel_path_runs(const KernelTable& path, ElementType e) { return path.of(e).runs; }

void sigmoid(const KernelTable& path, const float* x, float* y, std::size_t n) { path.sigmoid.fn(x, y, n); }

}  // namespace fusion
