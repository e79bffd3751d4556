// Writing a weight file from C++ (docs/weight-format.md): used by the tests (to build valid and
// deliberately broken files), the benchmark and `fusion random-weights`. The exporter of trained
// models is tools/export_weights.py; both follow weight_layout.def and write the same bytes for the
// same tensors (tests/test_weight_file.cpp checks it on the Python-written fixtures).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "fusion/model/model_config.hpp"
#include "fusion/model/weight_file.hpp"

namespace fusion {

struct WeightTensor {
  std::string name;
  std::vector<std::size_t> shape;
  std::vector<float> values;
};

// The docs/spec.md §5 configuration of one model kind, with the exporter's default normalisation.
ModelConfig paper_config(ModelKind kind);

// Random weights of the right shapes (uniform, fan-in scaled), deterministic per seed.
std::vector<WeightTensor> random_weights(const ModelConfig& config, std::uint32_t seed);

// The bytes of a complete weight file, tensors in the given order, checksum filled in.
std::vector<std::uint8_t> write_weight_file(const ModelConfig& config, const std::vector<WeightTensor>& tensors,
                                            TensorDtype dtype = TensorDtype::f32);

void save_weight_file(const std::string& path, const std::vector<std::uint8_t>& bytes);

}  // namespace fusion
