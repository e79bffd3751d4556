// The weight file's byte layout as C++ constants, from weight_layout.def (the one description the
// Python exporter and checker parse too), and the little-endian field accessors the reader and the
// writer share.
//
//   weight_layout::header::laser_length   Field{offset 52, count 1, 4 bytes each}
//   weight_layout::entry::dims            Field{offset 64, count 4, 4 bytes each} (within an entry)
//   weight_layout::header_bytes           512
//
// Compile-time checks: the fields of the header (and of an entry) ascend without overlapping and fit
// in their 512 (96) bytes. Bytes of the header that no field covers are reserved (`is_reserved`).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

namespace fusion::weight_layout {

struct Field {
  std::size_t offset = 0;  // bytes from the start of the header (or of the table entry)
  std::size_t count = 0;   // values
  std::size_t size = 0;    // bytes per value
  constexpr std::size_t end() const { return offset + count * size; }
};

inline constexpr std::size_t bytes_of_char = 1, bytes_of_u32 = 4, bytes_of_u64 = 8, bytes_of_f32 = 4,
                             bytes_of_f64 = 8;

#define FUSION_WEIGHT_HEADER(name, off, type, n)
#define FUSION_WEIGHT_ENTRY(name, off, type, n)
#define FUSION_WEIGHT_CONSTANT(name, value) inline constexpr std::size_t name = value;
#include "fusion/model/weight_layout.def"
#undef FUSION_WEIGHT_CONSTANT
#undef FUSION_WEIGHT_HEADER
#undef FUSION_WEIGHT_ENTRY

#define FUSION_WEIGHT_CONSTANT(name, value)
#define FUSION_WEIGHT_ENTRY(name, off, type, n)
namespace header {
#define FUSION_WEIGHT_HEADER(name, off, type, n) inline constexpr Field name{off, n, bytes_of_##type};
#include "fusion/model/weight_layout.def"
#undef FUSION_WEIGHT_HEADER
#define FUSION_WEIGHT_HEADER(name, off, type, n) name,
inline constexpr Field all[] = {
#include "fusion/model/weight_layout.def"
};
#undef FUSION_WEIGHT_HEADER
}  // namespace header
#undef FUSION_WEIGHT_ENTRY

#define FUSION_WEIGHT_HEADER(name, off, type, n)
namespace entry {
#define FUSION_WEIGHT_ENTRY(name, off, type, n) inline constexpr Field name{off, n, bytes_of_##type};
#include "fusion/model/weight_layout.def"
#undef FUSION_WEIGHT_ENTRY
#define FUSION_WEIGHT_ENTRY(name, off, type, n) name,
inline constexpr Field all[] = {
#include "fusion/model/weight_layout.def"
};
#undef FUSION_WEIGHT_ENTRY
}  // namespace entry
#undef FUSION_WEIGHT_HEADER
#undef FUSION_WEIGHT_CONSTANT

template <std::size_t N>
constexpr bool ascending_within(const Field (&fields)[N], std::size_t bytes) {
  for (std::size_t i = 0; i < N; ++i) {
    if (fields[i].end() > bytes || fields[i].count == 0) return false;
    if (i > 0 && fields[i].offset < fields[i - 1].end()) return false;
  }
  return true;
}
static_assert(ascending_within(header::all, header_bytes), "weight_layout.def: header fields overlap or overflow");
static_assert(ascending_within(entry::all, entry_bytes), "weight_layout.def: entry fields overlap or overflow");
static_assert(header::table_offset.size == 8 && entry::offset.size == 8 && header::file_size.size == 8);

// A header byte that no field covers (it must be zero).
constexpr bool is_reserved(std::size_t byte) {
  for (const Field& f : header::all)
    if (byte >= f.offset && byte < f.end()) return false;
  return byte < header_bytes;
}

// Little-endian accessors at `base` + field offset + index * size. The caller has checked that the
// bytes exist (the reader checks the header's and each entry's size first).
inline std::uint64_t get_uint(std::span<const std::uint8_t> b, const Field& f, std::size_t index = 0,
                              std::size_t base = 0) {
  const std::size_t at = base + f.offset + index * f.size;
  std::uint64_t v = 0;
  for (std::size_t k = 0; k < f.size; ++k) v |= std::uint64_t(b[at + k]) << (8 * k);
  return v;
}
inline std::uint32_t get_u32(std::span<const std::uint8_t> b, const Field& f, std::size_t index = 0, std::size_t base = 0) {
  return static_cast<std::uint32_t>(get_uint(b, f, index, base));
}
inline std::uint64_t get_u64(std::span<const std::uint8_t> b, const Field& f, std::size_t index = 0, std::size_t base = 0) {
  return get_uint(b, f, index, base);
}
inline float get_f32(std::span<const std::uint8_t> b, const Field& f, std::size_t index = 0) {
  const std::uint32_t v = get_u32(b, f, index);
  float x;
  std::memcpy(&x, &v, 4);
  return x;
}
inline double get_f64(std::span<const std::uint8_t> b, const Field& f, std::size_t index = 0) {
  const std::uint64_t v = get_u64(b, f, index);
  double x;
  std::memcpy(&x, &v, 8);
  return x;
}

inline void put_uint(std::span<std::uint8_t> b, const Field& f, std::uint64_t v, std::size_t index = 0,
                     std::size_t base = 0) {
  const std::size_t at = base + f.offset + index * f.size;
  for (std::size_t k = 0; k < f.size; ++k) b[at + k] = static_cast<std::uint8_t>(v >> (8 * k));
}
inline void put_f32(std::span<std::uint8_t> b, const Field& f, float x, std::size_t index = 0) {
  std::uint32_t v;
  std::memcpy(&v, &x, 4);
  put_uint(b, f, v, index);
}
inline void put_f64(std::span<std::uint8_t> b, const Field& f, double x, std::size_t index = 0) {
  std::uint64_t v;
  std::memcpy(&v, &x, 8);
  put_uint(b, f, v, index);
}

}  // namespace fusion::weight_layout
