// The tile configuration of the AMX conv kernels (kernels_amx.cpp):
// palette 1 with C0-C3 and A4-A5 of `rows` rows x 64 bytes (the accumulators and the pixel runs)
// and B6-B7 of 16 rows x 64 bytes (the panel's two channel halves). Included by AMX-compiled
// kernel files only (internal linkage, as epilogue_avx512.hpp).
#pragma once

#include <immintrin.h>

#include <cstddef>
#include <cstdint>

namespace fusion {
namespace {

struct alignas(64) TileConfig {  // ldtilecfg's 64-byte layout
  std::uint8_t palette_id = 1;
  std::uint8_t start_row = 0;
  std::uint8_t reserved[14] = {};
  std::uint16_t colsb[16] = {};  // bytes per row of tile t
  std::uint8_t rows[16] = {};    // rows of tile t
};
static_assert(sizeof(TileConfig) == 64);

// ldtilecfg for runs of `rows` pixels (1..16).
inline void configure_conv_tiles(std::size_t rows) {
  TileConfig config;
  for (int t = 0; t < 6; ++t) {  // C0-C3, A4, A5
    config.rows[t] = static_cast<std::uint8_t>(rows);
    config.colsb[t] = 64;
  }
  config.rows[6] = config.rows[7] = 16;  // B6, B7
  config.colsb[6] = config.colsb[7] = 64;
  _tile_loadconfig(&config);
}

}  // namespace
}  // namespace fusion
