// The list of every micro-kernel of this build, from the per-path tables (see kernel_registry.hpp).
#include "kernels/kernel_registry.hpp"

#include <algorithm>

#include "kernels/conv2d_bf16.hpp"  // cpu_has_avx512_bf16, bf16_amx_kernels
#include "kernels/conv2d_int8.hpp"  // cpu_has_avx512_vnni, cpu_has_avx_vnni, int8_amx_kernels
#include "fusion/kernels/cpu_features.hpp"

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

std::string_view base_isa(Isa isa) {
  switch (isa) {
    case Isa::avx512: return "avx512f";
    case Isa::avx2: return "avx2";
    case Isa::neon64: return "neon64";
    case Isa::sse2: break;
  }
  return "sse2";
}

const char* fma_peak_name(Isa isa) {
  switch (isa) {
    case Isa::avx512: return "f32_fma_peak__avx512f";
    case Isa::avx2: return "f32_fma_peak__avx2";
    case Isa::neon64: return "f32_fma_peak__neon64";
    case Isa::sse2: break;
  }
  return "f32_fma_peak__sse2";
}

void add_path(std::vector<KernelEntry>& out, Isa isa) {
  const KernelTable& t = kernel_table(isa);
  const bool runs = path_runs(isa);
  const std::string_view set = base_isa(isa);
  const ElementType f32 = ElementType::f32;
  for (std::size_t i = 0; i < t.conv_count; ++i)
    out.push_back({KernelOp::conv_tile, f32, isa, set, t.conv[i].mr, t.nr, t.conv[i].name, t.conv[i].tile, runs});
  if (t.winograd.input) {
    out.push_back({KernelOp::winograd_input, f32, isa, set, 0, 0, t.winograd.input_name, t.winograd.input, runs});
    out.push_back({KernelOp::winograd_output, f32, isa, set, 0, 0, t.winograd.output_name, t.winograd.output, runs});
  }
  out.push_back({KernelOp::linear_rows, f32, isa, set, 0, 0, t.linear_name, t.linear, runs});
  out.push_back({KernelOp::avg_pool, f32, isa, set, 0, 0, t.avg_pool_name, t.avg_pool, runs});
  out.push_back({KernelOp::sigmoid, f32, isa, set, 0, 0, t.sigmoid_name, t.sigmoid, runs});
  if (t.fma_peak) out.push_back({KernelOp::fma_peak, f32, isa, set, 0, 0, fma_peak_name(isa), t.fma_peak, runs});
}

#if defined(__x86_64__)
void add_bf16(std::vector<KernelEntry>& out) {
  const Bf16KernelTable& t = bf16_kernel_table_avx512();
  const bool runs = path_runs(Isa::avx512) && cpu_has_avx512_bf16();
  const ElementType e = ElementType::bf16;
  for (std::size_t i = 0; i < t.conv_count; ++i)
    out.push_back({KernelOp::conv_tile, e, Isa::avx512, "avx512bf16", t.conv[i].mr, t.nr, t.conv[i].name, t.conv[i].tile,
                   runs});
  out.push_back({KernelOp::winograd_input, e, Isa::avx512, "avx512bf16", 0, 0, t.winograd_input_name, t.winograd_input,
                 runs});
  out.push_back({KernelOp::winograd_output, e, Isa::avx512, "avx512bf16", 0, 0, t.winograd_output_name,
                 t.winograd_output, runs});
  out.push_back({KernelOp::linear_rows, e, Isa::avx512, "avx512bf16", 0, 0, t.linear_name, t.linear, runs});
  const Bf16AmxKernels& amx = bf16_amx_kernels_avx512();
  out.push_back({KernelOp::amx_conv, e, Isa::avx512, "amx-bf16", 0, 32, amx.conv_name, amx.conv,
                 runs && bf16_amx_kernels() != nullptr});
}

void add_int8(std::vector<KernelEntry>& out) {
  struct Source {
    const Int8KernelTable& table;
    Isa path;
    bool runs;
  };
  const bool avx512 = path_runs(Isa::avx512), avx2 = path_runs(Isa::avx2);
  const Source sources[] = {{int8_kernel_table_avx512vnni(), Isa::avx512, avx512 && cpu_has_avx512_vnni()},
                            {int8_kernel_table_avxvnni(), Isa::avx2, avx2 && cpu_has_avx_vnni()},
                            {int8_kernel_table_avx2(), Isa::avx2, avx2}};
  for (const Source& s : sources)
    for (std::size_t i = 0; i < s.table.conv_count; ++i)
      out.push_back({KernelOp::conv_tile, ElementType::int8, s.path, s.table.isa_name, s.table.conv[i].mr, s.table.nr,
                     s.table.conv[i].name, s.table.conv[i].tile, s.runs});
  const Int8AmxKernels& amx = int8_amx_kernels_avx512();
  out.push_back({KernelOp::amx_conv, ElementType::int8, Isa::avx512, "amx-int8", 0, 32, amx.conv_name, amx.conv,
                 avx512 && int8_amx_kernels() != nullptr});
}
#endif

std::vector<KernelEntry> build_registry() {
  std::vector<KernelEntry> out;
#if defined(__aarch64__)
  add_path(out, Isa::neon64);
#else
  for (Isa isa : {Isa::avx512, Isa::avx2, Isa::sse2}) add_path(out, isa);
  add_bf16(out);
  add_int8(out);
#endif
  return out;
}

}  // namespace

const std::vector<KernelEntry>& kernel_registry() {
  static const std::vector<KernelEntry> registry = build_registry();
  return registry;
}

const KernelEntry* registry_kernel(Isa path, KernelOp op, ElementType element) {
  const KernelEntry* found = nullptr;
  for (const KernelEntry& e : kernel_registry())
    if (e.path == path && e.op == op && e.element == element) found = &e;
  return found;
}

}  // namespace fusion
