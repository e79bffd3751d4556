// The tiny fusion-v1 configuration of the tests: the paper's topology with small sizes (laser 2 x 301,
// camera 6 x 40 x 72, 32 features, 16 hidden), read from tools/fusionpy/test_configs.json, the file the
// Python tools read for ModelConfig.tiny(): one "tiny" in both languages. Fields the file does not
// give are the paper's (ordinal bins, laser scale, camera mean and std).
#pragma once

#include <fstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "fusion/model/model_config.hpp"

#ifndef FUSION_TEST_CONFIGS
#error "FUSION_TEST_CONFIGS: expected the path of tools/fusionpy/test_configs.json (tests/CMakeLists.txt)"
#endif

namespace fusion::test {

inline const nlohmann::json& test_config_sizes(const std::string& name) {
  static const nlohmann::json all = [] {
    std::ifstream in(FUSION_TEST_CONFIGS);
    if (!in) throw std::runtime_error(std::string(FUSION_TEST_CONFIGS) + ": cannot open");
    return nlohmann::json::parse(in);
  }();
  if (!all.contains(name))
    throw std::runtime_error(std::string(FUSION_TEST_CONFIGS) + ": configuration '" + name + "' missing");
  return all.at(name);
}

inline ModelConfig tiny_config(ModelKind kind) {
  const nlohmann::json& t = test_config_sizes("tiny");
  ModelConfig c;
  c.kind = kind;
  if (c.has_laser()) {
    c.laser_channels = t.at("laser_channels").get<std::uint32_t>();
    c.laser_length = t.at("laser_length").get<std::uint32_t>();
    for (std::size_t i = 0; i < kLaserConvCount; ++i) {
      const auto& r = t.at("laser_convs").at(i);
      c.laser_convs[i] = {r.at(0).get<std::uint32_t>(), r.at(1).get<std::uint32_t>(), r.at(2).get<std::uint32_t>(),
                          r.at(3).get<std::uint32_t>(), r.at(4).get<std::uint32_t>()};
    }
    c.laser_features = t.at("laser_features").get<std::uint32_t>();
    c.laser_scale = 1.0f / 80.0f;
  }
  if (c.has_camera()) {
    c.camera_channels = t.at("camera_channels").get<std::uint32_t>();
    c.camera_height = t.at("camera_height").get<std::uint32_t>();
    c.camera_width = t.at("camera_width").get<std::uint32_t>();
    for (std::size_t i = 0; i < kCameraConvCount; ++i) {
      const auto& r = t.at("camera_convs").at(i);
      c.camera_convs[i] = {r.at(0).get<std::uint32_t>(), r.at(1).get<std::uint32_t>(), r.at(2).get<std::uint32_t>(),
                           r.at(3).get<std::uint32_t>()};
    }
    c.camera_features = t.at("camera_features").get<std::uint32_t>();
    c.camera_mean = {0.485f, 0.456f, 0.406f};
    c.camera_std = {0.229f, 0.224f, 0.225f};
  }
  c.head_hidden = t.at("head_hidden").get<std::uint32_t>();
  const double deg = 3.14159265358979323846 / 180.0;
  c.rotation = {112, -5.6 * deg, 0.1 * deg};
  c.translation = {270, 0.0, 0.01};
  return c;
}

// The paper's input sizes (3601 laser bins, 416 x 128 images, so raw scans and raw KITTI-size
// images go through the real pre-processing) with the tiny configuration's channels.
inline ModelConfig paper_inputs_tiny_config(ModelKind kind) {
  ModelConfig c = tiny_config(kind);
  if (c.has_laser()) c.laser_length = 3601;
  if (c.has_camera()) {
    c.camera_height = 128;
    c.camera_width = 416;
  }
  return c;
}

}  // namespace fusion::test
