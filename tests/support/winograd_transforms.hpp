// The registry's Winograd transforms of one element type, as the transform tests sweep them
// (test_winograd_conv.cpp: f32 F(4x4); test_conv2d_bf16.cpp: bf16 F(2x2)): each runnable input
// transform with its path's output transform.
#pragma once

#include <variant>
#include <vector>

#include "kernels/kernel_registry.hpp"

namespace fusion::test {

struct WinogradTransforms {
  const KernelEntry* input_entry;
  const KernelEntry* output_entry;  // nullptr: the path lists none (the tests REQUIRE one)
  WinogradInputFn input;
  WinogradOutputFn output;
};

inline std::vector<WinogradTransforms> registered_winograd_transforms(ElementType element) {
  std::vector<WinogradTransforms> out;
  for (const KernelEntry& e : kernel_registry()) {
    if (e.op != KernelOp::winograd_input || e.element != element || !e.runnable) continue;
    const KernelEntry* o = registry_kernel(e.path, KernelOp::winograd_output, element);
    out.push_back({&e, o, std::get<WinogradInputFn>(e.fn), o ? std::get<WinogradOutputFn>(o->fn) : nullptr});
  }
  return out;
}

}  // namespace fusion::test
