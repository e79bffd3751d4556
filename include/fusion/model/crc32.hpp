// CRC-32 (IEEE 802.3 / zlib polynomial 0xEDB88320), slicing-by-8; equals Python's zlib.crc32.
#pragma once

#include <cstddef>
#include <cstdint>

namespace fusion {

// Continues `crc` (start with 0) over `size` bytes.
std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc = 0);

}  // namespace fusion
