// A fixed-size, zero-initialised, 64-byte aligned float array: packed weights and activations.
// Allocated once (at load); never resized on the per-frame path. On Linux a large one asks for
// transparent huge pages over the 2 MiB-aligned part of it (madvise MADV_HUGEPAGE, before the
// first touch). A frame streams some 80 MB of packed fp32 weights, a TLB miss every 4 KiB with
// small pages, a two-level page walk inside a VM: huge pages leave the frame's median as it is and
// keep its tail from drifting over a long run of frames (docs/performance.md). The allocation is not
// rounded up to whole huge pages, so no memory is wasted; where the kernel gives no huge pages
// (THP "never", none free) the pages stay small and nothing else changes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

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
    ask_for_huge_pages(data_.get(), padded * sizeof(float));
    std::memset(data_.get(), 0, padded * sizeof(float));
  }

  float* data() { return data_.get(); }
  const float* data() const { return data_.get(); }
  std::size_t size() const { return size_; }
  float& operator[](std::size_t i) { return data_[i]; }
  float operator[](std::size_t i) const { return data_[i]; }

 private:
  static constexpr std::size_t kHugePage = std::size_t(2) << 20;
  // The whole 2 MiB pages inside [p, p + bytes), for a buffer of at least two of them.
  static void ask_for_huge_pages(void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (bytes < 2 * kHugePage) return;
    const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(p) + kHugePage - 1) / kHugePage * kHugePage;
    const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(p) + bytes) / kHugePage * kHugePage;
    if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // a hint: errors ignored
#else
    (void)p;
    (void)bytes;
#endif
  }
  struct Deleter {
    void operator()(float* p) const { ::operator delete[](p, std::align_val_t(kAlignment)); }
  };
  std::unique_ptr<float[], Deleter> data_;
  std::size_t size_ = 0;
};

}  // namespace fusion
