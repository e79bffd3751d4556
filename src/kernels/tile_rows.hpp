// The row pointers every conv tile kernel reads A through (ConvTileArgs, kernel_args.hpp): the MR
// pixels' runs of one kernel row, as elements of the tile's type. Included by the per-ISA kernel
// files only; internal linkage, so each file keeps its own copy compiled with its own flags (engine
// notes, ODR), like epilogue_avx512.hpp.
#pragma once

#include <cstddef>

#include "kernels/kernel_args.hpp"

namespace fusion {
namespace {

// ap[i] = row i of A at kernel row r: a_rows[i] + r * input_row_stride elements.
template <class Elem, std::size_t MR>
inline void tile_rows(const ConvTileArgs& a, std::size_t r, const Elem* (&ap)[MR]) {
#pragma GCC unroll 16
  for (std::size_t i = 0; i < MR; ++i) ap[i] = static_cast<const Elem*>(a.a_rows[i]) + r * a.input_row_stride;
}

}  // namespace
}  // namespace fusion
