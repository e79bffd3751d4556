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

}  // namespace fusion
