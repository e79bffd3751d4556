// Maps a kernel path to its table (the tables live in the per-ISA files), and answers for the path
// what kernel_path.hpp asks. An x86-64 build carries the sse2, avx2 and avx512 tables, an aarch64
// build the neon64 one.
#include "kernels/kernel_table.hpp"

namespace fusion {

const KernelTable& kernel_table(Isa isa) {
#if defined(__aarch64__)
  static_cast<void>(isa);  // the one path of the architecture
  return kernel_table_neon64();
#else
  switch (isa) {
    case Isa::avx512: return kernel_table_avx512();
    case Isa::avx2: return kernel_table_avx2();
    case Isa::sse2: break;
    case Isa::neon64: break;  // not in an x86-64 build
  }
  return kernel_table_sse2();
#endif
}

Isa kernel_path_isa(const KernelTable& path) { return path.isa; }

bool kernel_path_runs(const KernelTable& path, ElementType e) {
  switch (e) {
    case ElementType::bf16: return path.bf16 != nullptr && path.bf16() != nullptr;
    case ElementType::int8: return int8_kernels(path.isa) != nullptr;
    case ElementType::f32: break;
  }
  return true;
}

void sigmoid(const KernelTable& path, const float* x, float* y, std::size_t n) { path.sigmoid(x, y, n); }

}  // namespace fusion
