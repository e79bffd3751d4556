// How much a camera image changed between two frames, blind to pixel noise: the mean absolute
// difference of the images' block means (levels of 255), the standstill test of fusion::Odometer.
//
//   prev, cur [height][width][3] uint8 (the models' input, RGB)
//   block means [ceil(height / block)][ceil(width / block)][3]   (edge blocks average the pixels they hold)
//   change = mean over blocks and channels of |mean_cur - mean_prev|
//
// Averaging 8 x 8 pixels divides independent pixel noise by 8, so a standing car's noisy images
// differ by a fraction of a level while a moving car's differ by more (docs/embedding.md,
// "Standstill"). Allocation-free.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace fusion {

inline constexpr std::size_t kImageChangeBlock = 8;

// Both images width x height x 3; 0 for an empty image. block >= 1.
double block_mean_change(std::span<const std::uint8_t> prev, std::span<const std::uint8_t> cur, std::size_t width,
                         std::size_t height, std::size_t block = kImageChangeBlock) noexcept;

}  // namespace fusion
