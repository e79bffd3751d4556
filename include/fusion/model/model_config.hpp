// The sizes of one fusion-v1 model, as read from its weight file, and what follows from them.
//
// The topology is fixed (docs/spec.md §5): CNN-Laser = 6 Conv1d (+ReLU, optional AvgPool1d) -> Linear ->
// ReLU; CNN-Cam = 9 Conv2d (+folded BatchNorm, LeakyReLU 0.1) -> Linear -> ReLU; two heads
// Linear -> ReLU -> Linear. Every size is a field here, so a tiny configuration runs the same code
// as the paper one. `validate()` checks that the sizes chain; `expected_tensors()` lists the
// tensors (name and shape) that a weight file of this configuration must hold.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace fusion {

enum class ModelKind : std::uint32_t { fusion = 1, laser = 2, camera = 3 };
std::string_view model_kind_name(ModelKind kind);

inline constexpr std::size_t kLaserConvCount = 6;
inline constexpr std::size_t kCameraConvCount = 9;
inline constexpr float kCameraLeakySlope = 0.1f;
// DeepVO's layer names, in order; tensor names are "camera.<name>.weight".
inline constexpr std::array<std::string_view, kCameraConvCount> kCameraConvNames = {
    "conv1", "conv2", "conv3", "conv3_1", "conv4", "conv4_1", "conv5", "conv5_1", "conv6"};

struct LaserConvSpec {
  std::uint32_t out_channels = 0, kernel = 0, stride = 0, padding = 0, pool = 0;  // pool 0: none
};
struct CameraConvSpec {
  std::uint32_t out_channels = 0, kernel = 0, stride = 0, padding = 0;
};
struct OrdinalBins {
  std::uint32_t classes = 0;  // K; the head has K - 1 outputs
  double lo = 0.0;            // rad for rotation, m for translation
  double width = 0.0;
};

struct ModelConfig {
  ModelKind kind = ModelKind::fusion;
  std::uint32_t laser_channels = 0, laser_length = 0;
  std::array<LaserConvSpec, kLaserConvCount> laser_convs{};
  std::uint32_t camera_channels = 0, camera_height = 0, camera_width = 0;
  std::array<CameraConvSpec, kCameraConvCount> camera_convs{};
  std::uint32_t laser_features = 0, camera_features = 0, head_hidden = 0;
  float laser_scale = 0.0f;
  std::array<float, 3> camera_mean{}, camera_std{};
  OrdinalBins rotation, translation;
  // [lo, hi] of the output of camera conv i (after LeakyReLU) for i = 0..7, conv1 .. conv5_1: the
  // inputs of conv2 .. conv6, measured on training frames (tools/export_weights.py --calibrate) for
  // Precision::int8. All zero: not calibrated (weight format version 2; version 1 has none).
  std::array<float, 2 * (kCameraConvCount - 1)> camera_activation_ranges{};
  // The file holds head_translation.log_prior [translation.classes]: log of the translation-label
  // histogram of the training pairs, which flat-prior decoding divides out (ordinal.hpp; weight
  // format version 3).
  bool translation_prior = false;

  bool int8_calibrated() const {
    for (float v : camera_activation_ranges)
      if (v != 0.0f) return true;
    return false;
  }
  bool has_laser() const { return kind != ModelKind::camera; }
  bool has_camera() const { return kind != ModelKind::laser; }
  std::size_t head_input() const {
    return (has_laser() ? laser_features : 0u) + (has_camera() ? camera_features : 0u);
  }
};

// Activation sizes through one branch: entry i is the output of layer i (after its pool, if any).
struct LayerSize {
  std::size_t height = 0, width = 0, channels = 0;
  std::size_t elements() const { return height * width * channels; }
};
std::vector<LayerSize> laser_layer_sizes(const ModelConfig& config);   // [6] (height 1)
std::vector<LayerSize> camera_layer_sizes(const ModelConfig& config);  // [9]

// Size limits that keep a hostile header from asking for absurd memory.
inline constexpr std::uint32_t kMaxDimension = 1u << 20;
inline constexpr std::size_t kMaxActivationElements = std::size_t{1} << 26;

// A problem with one field: what was expected and what was found.
struct ConfigProblem {
  std::string field, expected, found;
};
// Empty when the configuration is consistent; otherwise the first problem.
std::vector<ConfigProblem> validate(const ModelConfig& config);

struct TensorSpec {
  std::string name;
  std::vector<std::size_t> shape;
};
std::vector<TensorSpec> expected_tensors(const ModelConfig& config);

}  // namespace fusion
