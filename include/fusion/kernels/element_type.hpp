// The element type an operator computes in (a parameter of Conv2d's and Linear's plans):
//   f32   fp32 activations and weights
//   bf16  bf16 activations and weights, fp32 accumulation (AVX512_BF16)
//   int8  u8 activations and s8 weights, exact s32 accumulation (AVX512-VNNI, AVX-VNNI or AVX2)
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace fusion {

enum class ElementType { f32 = 0, bf16 = 1, int8 = 2 };

constexpr std::string_view element_type_name(ElementType e) {
  return e == ElementType::bf16 ? "bf16" : e == ElementType::int8 ? "int8" : "f32";
}

// Bytes of one element (int8: the u8 activation, or the s8 weight).
constexpr std::size_t element_size(ElementType e) {
  return e == ElementType::bf16 ? 2 : e == ElementType::int8 ? 1 : 4;
}

// The bf16 element: round-to-nearest-even float -> bf16 bits (finite inputs), and back.
std::uint16_t float_to_bf16(float f);
float bf16_to_float(std::uint16_t b);

}  // namespace fusion
