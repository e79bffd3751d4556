// Shape arithmetic and consistency checks of a fusion-v1 configuration (see model_config.hpp).
#include "fusion/model/model_config.hpp"

#include <cmath>

#include "fusion/kernels/avg_pool.hpp"
#include "fusion/kernels/conv2d.hpp"

namespace fusion {

std::string_view model_kind_name(ModelKind kind) {
  switch (kind) {
    case ModelKind::fusion: return "fusion";
    case ModelKind::laser: return "laser";
    case ModelKind::camera: return "camera";
  }
  return "unknown";
}

std::vector<LayerSize> laser_layer_sizes(const ModelConfig& c) {
  std::vector<LayerSize> sizes;
  std::size_t length = c.laser_length;
  for (const LaserConvSpec& s : c.laser_convs) {
    length = conv_output_size(length, s.kernel, s.stride, s.padding);
    if (s.pool > 0) length = pool_output_size(length, s.pool, s.pool);
    sizes.push_back({1, length, s.out_channels});
  }
  return sizes;
}

std::vector<LayerSize> camera_layer_sizes(const ModelConfig& c) {
  std::vector<LayerSize> sizes;
  std::size_t h = c.camera_height, w = c.camera_width;
  for (const CameraConvSpec& s : c.camera_convs) {
    h = conv_output_size(h, s.kernel, s.stride, s.padding);
    w = conv_output_size(w, s.kernel, s.stride, s.padding);
    sizes.push_back({h, w, s.out_channels});
  }
  return sizes;
}

namespace {

struct Checker {
  std::vector<ConfigProblem> problems;
  bool ok() const { return problems.empty(); }
  void fail(std::string field, std::string expected, std::string found) {
    if (problems.empty()) problems.push_back({std::move(field), std::move(expected), std::move(found)});
  }
  void range(const std::string& field, std::uint64_t value, std::uint64_t lo, std::uint64_t hi) {
    if (value < lo || value > hi)
      fail(field, std::to_string(lo) + ".." + std::to_string(hi), std::to_string(value));
  }
  void zero(const std::string& field, double value, std::string_view why) {
    if (value != 0.0) fail(field, "0 (" + std::string(why) + ")", std::to_string(value));
  }
  void positive_finite(const std::string& field, double value) {
    if (!(std::isfinite(value) && value > 0.0)) fail(field, "a finite value > 0", std::to_string(value));
  }
  void finite(const std::string& field, double value) {
    if (!std::isfinite(value)) fail(field, "a finite value", std::to_string(value));
  }
};

void check_bins(Checker& ck, const std::string& head, const OrdinalBins& b) {
  ck.range(head + "_classes", b.classes, 2, 1u << 16);
  ck.finite(head + "_lo", b.lo);
  ck.positive_finite(head + "_width", b.width);
}

void check_sizes(Checker& ck, const std::string& prefix, const std::vector<LayerSize>& sizes) {
  for (std::size_t i = 0; i < sizes.size() && ck.ok(); ++i) {
    const LayerSize& s = sizes[i];
    if (s.height == 0 || s.width == 0)
      ck.fail(prefix + "[" + std::to_string(i) + "]", "an output of at least 1 x 1 (kernel fits the padded input)",
              "an empty output (input too small for kernel, stride and pool)");
    else if (s.elements() > kMaxActivationElements)
      ck.fail(prefix + "[" + std::to_string(i) + "]", "an output of at most " + std::to_string(kMaxActivationElements) + " values",
              std::to_string(s.elements()) + " values");
  }
}

}  // namespace

std::vector<ConfigProblem> validate(const ModelConfig& c) {
  Checker ck;
  const std::uint32_t kind = static_cast<std::uint32_t>(c.kind);
  if (kind < 1 || kind > 3) {
    ck.fail("model_kind", "1 (fusion), 2 (laser) or 3 (camera)", std::to_string(kind));
    return ck.problems;
  }
  if (c.has_laser()) {
    ck.range("laser_channels", c.laser_channels, 2, 2);
    ck.range("laser_length", c.laser_length, 1, kMaxDimension);
    ck.range("laser_features", c.laser_features, 1, 1u << 16);
    ck.positive_finite("laser_scale", c.laser_scale);
    for (std::size_t i = 0; i < kLaserConvCount; ++i) {
      const LaserConvSpec& s = c.laser_convs[i];
      const std::string f = "laser_conv[" + std::to_string(i) + "].";
      ck.range(f + "out_channels", s.out_channels, 1, 1u << 14);
      ck.range(f + "kernel", s.kernel, 1, 255);
      ck.range(f + "stride", s.stride, 1, 255);
      ck.range(f + "padding", s.padding, 0, s.kernel ? s.kernel - 1 : 0);
      if (s.pool != 0) ck.range(f + "pool", s.pool, 1, 255);
    }
    if (ck.ok()) check_sizes(ck, "laser_conv", laser_layer_sizes(c));
  } else {
    ck.zero("laser_channels", c.laser_channels, "camera model");
    ck.zero("laser_length", c.laser_length, "camera model");
    ck.zero("laser_features", c.laser_features, "camera model");
    ck.zero("laser_scale", c.laser_scale, "camera model");
    for (std::size_t i = 0; i < kLaserConvCount; ++i) {
      const LaserConvSpec& s = c.laser_convs[i];
      ck.zero("laser_conv[" + std::to_string(i) + "]", double(s.out_channels) + s.kernel + s.stride + s.padding + s.pool,
              "camera model");
    }
  }
  if (c.has_camera()) {
    ck.range("camera_channels", c.camera_channels, 6, 6);
    ck.range("camera_height", c.camera_height, 1, kMaxDimension);
    ck.range("camera_width", c.camera_width, 1, kMaxDimension);
    ck.range("camera_features", c.camera_features, 1, 1u << 16);
    for (std::size_t j = 0; j < 3; ++j) {
      ck.finite("camera_mean[" + std::to_string(j) + "]", c.camera_mean[j]);
      ck.positive_finite("camera_std[" + std::to_string(j) + "]", c.camera_std[j]);
    }
    for (std::size_t i = 0; i < kCameraConvCount; ++i) {
      const CameraConvSpec& s = c.camera_convs[i];
      const std::string f = "camera_conv[" + std::to_string(i) + "] (" + std::string(kCameraConvNames[i]) + ").";
      ck.range(f + "out_channels", s.out_channels, 1, 1u << 14);
      ck.range(f + "kernel", s.kernel, 1, 255);
      ck.range(f + "stride", s.stride, 1, 255);
      ck.range(f + "padding", s.padding, 0, s.kernel ? s.kernel - 1 : 0);
    }
    if (ck.ok()) check_sizes(ck, "camera_conv", camera_layer_sizes(c));
    if (c.int8_calibrated())
      for (std::size_t i = 0; i + 1 < kCameraConvCount; ++i) {
        const float lo = c.camera_activation_ranges[2 * i], hi = c.camera_activation_ranges[2 * i + 1];
        if (std::isfinite(lo) && std::isfinite(hi) && lo <= 0.0f && hi > 0.0f) continue;
        std::string field("camera_activation_ranges[");
        field += std::to_string(2 * i) + ".." + std::to_string(2 * i + 1) + "] (" + std::string(kCameraConvNames[i]) + " output)";
        std::string found("[");
        found += std::to_string(lo) + ", " + std::to_string(hi) + "]";
        ck.fail(field, "finite lo <= 0 < hi (a calibrated LeakyReLU output), or all 16 values 0 (not calibrated)", found);
      }
  } else {
    ck.zero("camera_channels", c.camera_channels, "laser model");
    ck.zero("camera_height", c.camera_height, "laser model");
    ck.zero("camera_width", c.camera_width, "laser model");
    ck.zero("camera_features", c.camera_features, "laser model");
    for (std::size_t j = 0; j < 3; ++j) {
      ck.zero("camera_mean[" + std::to_string(j) + "]", c.camera_mean[j], "laser model");
      ck.zero("camera_std[" + std::to_string(j) + "]", c.camera_std[j], "laser model");
    }
    for (std::size_t i = 0; i < kCameraConvCount; ++i) {
      const CameraConvSpec& s = c.camera_convs[i];
      ck.zero("camera_conv[" + std::to_string(i) + "]", double(s.out_channels) + s.kernel + s.stride + s.padding,
              "laser model");
    }
    for (std::size_t j = 0; j < c.camera_activation_ranges.size(); ++j)
      ck.zero("camera_activation_ranges[" + std::to_string(j) + "]", c.camera_activation_ranges[j], "laser model");
  }
  ck.range("head_hidden", c.head_hidden, 1, 1u << 16);
  check_bins(ck, "rotation", c.rotation);
  check_bins(ck, "translation", c.translation);
  // The first Linear of each branch must fit in memory terms too (it is also bounded by the file).
  return ck.problems;
}

std::vector<TensorSpec> expected_tensors(const ModelConfig& c) {
  std::vector<TensorSpec> t;
  if (c.has_laser()) {
    std::size_t in = c.laser_channels;
    for (std::size_t i = 0; i < kLaserConvCount; ++i) {
      const LaserConvSpec& s = c.laser_convs[i];
      const std::string n = "laser.conv" + std::to_string(i + 1);
      t.push_back({n + ".weight", {s.out_channels, in, s.kernel}});
      t.push_back({n + ".bias", {s.out_channels}});
      in = s.out_channels;
    }
    const LayerSize last = laser_layer_sizes(c).back();
    t.push_back({"laser.fc.weight", {c.laser_features, last.elements()}});
    t.push_back({"laser.fc.bias", {c.laser_features}});
  }
  if (c.has_camera()) {
    std::size_t in = c.camera_channels;
    for (std::size_t i = 0; i < kCameraConvCount; ++i) {
      const CameraConvSpec& s = c.camera_convs[i];
      const std::string n = "camera." + std::string(kCameraConvNames[i]);
      t.push_back({n + ".weight", {s.out_channels, in, s.kernel, s.kernel}});
      t.push_back({n + ".bias", {s.out_channels}});
      in = s.out_channels;
    }
    const LayerSize last = camera_layer_sizes(c).back();
    t.push_back({"camera.fc.weight", {c.camera_features, last.elements()}});
    t.push_back({"camera.fc.bias", {c.camera_features}});
  }
  for (const char* head : {"head_rotation", "head_translation"}) {
    const OrdinalBins& b = std::string_view(head) == "head_rotation" ? c.rotation : c.translation;
    const std::string n(head);
    t.push_back({n + ".fc1.weight", {c.head_hidden, c.head_input()}});
    t.push_back({n + ".fc1.bias", {c.head_hidden}});
    t.push_back({n + ".fc2.weight", {b.classes - 1, c.head_hidden}});
    t.push_back({n + ".fc2.bias", {b.classes - 1}});
  }
  if (c.translation_prior) t.push_back({"head_translation.log_prior", {c.translation.classes}});
  return t;
}

}  // namespace fusion
