// The list of every micro-kernel of this build, joined from the per-ISA files' lists (see
// kernel_registry.hpp).
#include "kernels/kernel_registry.hpp"

#include <algorithm>

#include "fusion/kernels/cpu_features.hpp"
#include "kernels/kernel_table.hpp"

namespace fusion {

std::string_view kernel_op_name(KernelOp op) {
  switch (op) {
    case KernelOp::conv_tile: return "conv_tile";
    case KernelOp::amx_conv: return "amx_conv";
    case KernelOp::winograd_input: return "winograd_input";
    case KernelOp::winograd_output: return "winograd_output";
    case KernelOp::linear_rows: return "linear_rows";
    case KernelOp::avg_pool: return "avg_pool";
    case KernelOp::sigmoid: return "sigmoid";
    case KernelOp::fma_peak: break;
  }
  return "fma_peak";
}

namespace {

bool path_runs(Isa isa) {
  const std::vector<Isa> paths = runnable_isas();
  return std::find(paths.begin(), paths.end(), isa) != paths.end();
}

}  // namespace

bool instruction_set_runs(std::string_view isa) {
  if (isa == "neon64") return path_runs(Isa::neon64);
  if (isa == "sse2") return path_runs(Isa::sse2);
  if (isa == "avx2") return path_runs(Isa::avx2);
  if (isa == "avxvnni") return path_runs(Isa::avx2) && cpu_has_avx_vnni();
  if (isa == "avx512f") return path_runs(Isa::avx512);
  if (isa == "avx512bf16") return path_runs(Isa::avx512) && cpu_has_avx512_bf16();
  if (isa == "avx512vnni") return path_runs(Isa::avx512) && cpu_has_avx512_vnni();
  if (isa == "amx-bf16") return path_runs(Isa::avx512) && cpu_has_avx512_bf16() && cpu_has_amx_bf16();
  if (isa == "amx-int8") return path_runs(Isa::avx512) && cpu_has_avx512_vnni() && cpu_has_amx_int8();
  return false;
}

namespace {

std::vector<KernelEntry> build_registry() {
#if defined(__aarch64__)
  const KernelList lists[] = {kernels_neon64()};
#else
  const KernelList lists[] = {kernels_avx512(),       kernels_avx512_bf16(), kernels_avx512_vnni(), kernels_amx(),
                              kernels_avx2(),        kernels_avxvnni_int8(), kernels_avx2_int8(),
                              kernels_sse2()};
#endif
  std::vector<KernelEntry> out;
  for (const KernelList& list : lists)
    for (std::size_t i = 0; i < list.count; ++i) {
      KernelEntry e = list.entries[i];
      e.runnable = instruction_set_runs(e.isa);
      out.push_back(e);
    }
  return out;
}

}  // namespace

const std::vector<KernelEntry>& kernel_registry() {
  static const std::vector<KernelEntry> registry = build_registry();
  return registry;
}

const KernelEntry* registry_kernel(Isa path, KernelOp op, ElementType element) {
  const KernelTable& t = kernel_table(path);
  const ElementKernels& k = t.of(element);
  const char* name = nullptr;
  switch (op) {
    case KernelOp::conv_tile: name = k.conv_count ? k.conv[0].name : nullptr; break;
    case KernelOp::amx_conv: name = k.amx.name; break;
    case KernelOp::winograd_input: name = k.winograd_input.name; break;
    case KernelOp::winograd_output: name = k.winograd_output.name; break;
    case KernelOp::linear_rows: name = k.linear.name; break;
    case KernelOp::avg_pool: name = element == ElementType::f32 ? t.avg_pool.name : nullptr; break;
    case KernelOp::sigmoid: name = element == ElementType::f32 ? t.sigmoid.name : nullptr; break;
    case KernelOp::fma_peak: name = element == ElementType::f32 ? t.fma_peak.name : nullptr; break;
  }
  if (name == nullptr) return nullptr;
  for (const KernelEntry& e : kernel_registry())
    if (std::string_view(e.name) == name) return &e;
  return nullptr;
}

}  // namespace fusion
