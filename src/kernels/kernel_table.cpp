// Maps a kernel path to its table (the tables live in the per-ISA files).
#include "fusion/kernels/kernel_table.hpp"

namespace fusion {

const KernelTable& kernel_table(Isa isa) {
  switch (isa) {
    case Isa::avx512: return kernel_table_avx512();
    case Isa::avx2: return kernel_table_avx2();
    case Isa::sse2: break;
  }
  return kernel_table_sse2();
}

const ConvVariant& conv_variant_for(const KernelTable& table, std::size_t m) {
  const ConvVariant* best = &table.conv[0];
  std::size_t best_rows = (m + best->mr - 1) / best->mr * best->mr;
  for (std::size_t i = 1; i < table.conv_count; ++i) {
    const ConvVariant& v = table.conv[i];
    const std::size_t rows = (m + v.mr - 1) / v.mr * v.mr;
    if (rows < best_rows) {
      best = &v;
      best_rows = rows;
    }
  }
  return *best;
}

}  // namespace fusion
