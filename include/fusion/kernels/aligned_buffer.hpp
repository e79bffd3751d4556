// A fixed-size, zero-initialised, 64-byte aligned float array: packed weights and activations.
// Allocated once (at load); never resized on the per-frame path.
#pragma once

#include <cstddef>
#include <cstring>
#include <memory>
#include <new>

namespace fusion {

class AlignedFloats {
 public:
  static constexpr std::size_t kAlignment = 64;

  AlignedFloats() = default;
  explicit AlignedFloats(std::size_t count) : size_(count) {
    if (count == 0) return;
    // Round up so the byte count is a multiple of the alignment, as aligned new requires of
    // nothing but some allocators prefer; keeps vector tails inside the allocation too.
    const std::size_t padded = (count + 15) / 16 * 16;
    data_.reset(static_cast<float*>(::operator new[](padded * sizeof(float), std::align_val_t(kAlignment))));
    std::memset(data_.get(), 0, padded * sizeof(float));
  }

  float* data() { return data_.get(); }
  const float* data() const { return data_.get(); }
  std::size_t size() const { return size_; }
  float& operator[](std::size_t i) { return data_[i]; }
  float operator[](std::size_t i) const { return data_[i]; }

 private:
  struct Deleter {
    void operator()(float* p) const { ::operator delete[](p, std::align_val_t(kAlignment)); }
  };
  std::unique_ptr<float[], Deleter> data_;
  std::size_t size_ = 0;
};

}  // namespace fusion
