// IEEE binary16 <-> binary32 conversion in portable code (used at load time only).
#pragma once

#include <cstdint>

namespace fusion {

float half_to_float(std::uint16_t h);
// Round to nearest even; overflow gives infinity.
std::uint16_t float_to_half(float f);

}  // namespace fusion
