// Linear layer at batch 1: y = act(W x + b), W [out][in] row-major, rows split over threads in
// groups of four. Memory-bound (each weight is read once per frame).
#pragma once

#include <cstddef>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/kernel_table.hpp"

namespace fusion {

class Linear {
 public:
  Linear() = default;
  // weight: [out][in]; bias: [out] or nullptr for zero.
  Linear(const KernelTable& kernels, std::size_t out, std::size_t in, const float* weight, const float* bias,
         Activation activation, float slope = 0.0f);

  // x: [in], y: [out]; may not alias.
  void run(const float* x, float* y, int threads) const;

  std::size_t out_features() const { return out_; }
  std::size_t in_features() const { return in_; }

 private:
  const KernelTable* kernels_ = nullptr;
  std::size_t out_ = 0, in_ = 0;
  Activation activation_ = Activation::none;
  float slope_ = 0.0f;
  AlignedFloats weight_;  // [out][in]
  AlignedFloats bias_;    // [out]
};

}  // namespace fusion
