// Weight-file writer (see weight_writer.hpp), the mirror of weight_file.cpp.
#include "fusion/weights/weight_writer.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <stdexcept>

#include "fusion/weights/crc32.hpp"
#include "fusion/weights/half.hpp"

namespace fusion {
namespace {

void put_u32(std::vector<std::uint8_t>& b, std::size_t off, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[off + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u64(std::vector<std::uint8_t>& b, std::size_t off, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b[off + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_f32(std::vector<std::uint8_t>& b, std::size_t off, float f) {
  std::uint32_t v;
  std::memcpy(&v, &f, 4);
  put_u32(b, off, v);
}
void put_f64(std::vector<std::uint8_t>& b, std::size_t off, double d) {
  std::uint64_t v;
  std::memcpy(&v, &d, 8);
  put_u64(b, off, v);
}
std::size_t align64(std::size_t x) { return (x + 63) / 64 * 64; }

}  // namespace

ModelConfig paper_config(ModelKind kind) {
  ModelConfig c;
  c.kind = kind;
  if (c.has_laser()) {
    c.laser_channels = 2;
    c.laser_length = 3601;
    c.laser_convs = {{{32, 3, 1, 1, 0}, {32, 3, 2, 1, 2}, {64, 3, 1, 1, 0}, {64, 3, 2, 1, 2}, {128, 3, 1, 1, 0}, {128, 3, 2, 1, 2}}};
    c.laser_features = 256;
    c.laser_scale = 1.0f / 80.0f;
  }
  if (c.has_camera()) {
    c.camera_channels = 6;
    c.camera_height = 128;
    c.camera_width = 416;
    c.camera_convs = {{{64, 7, 2, 3}, {128, 5, 2, 2}, {256, 5, 2, 2}, {256, 3, 1, 1}, {512, 3, 2, 1},
                       {512, 3, 1, 1}, {512, 3, 2, 1}, {512, 3, 1, 1}, {1024, 3, 2, 1}}};
    c.camera_features = 256;
    c.camera_mean = {0.485f, 0.456f, 0.406f};
    c.camera_std = {0.229f, 0.224f, 0.225f};
  }
  c.head_hidden = 128;
  const double deg = 3.14159265358979323846 / 180.0;
  c.rotation = {112, -5.6 * deg, 0.1 * deg};
  c.translation = {270, 0.0, 0.01};
  return c;
}

std::vector<WeightTensor> random_weights(const ModelConfig& config, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<WeightTensor> out;
  for (const TensorSpec& spec : expected_tensors(config)) {
    WeightTensor t{spec.name, spec.shape, {}};
    std::size_t n = 1, fan_in = 1;
    for (std::size_t d = 0; d < spec.shape.size(); ++d) {
      n *= spec.shape[d];
      if (d > 0) fan_in *= spec.shape[d];
    }
    const float bound = spec.shape.size() == 1 ? 0.1f : float(std::sqrt(3.0 / double(fan_in)));
    std::uniform_real_distribution<float> dist(-bound, bound);
    t.values.resize(n);
    for (float& v : t.values) v = dist(rng);
    out.push_back(std::move(t));
  }
  return out;
}

std::vector<std::uint8_t> write_weight_file(const ModelConfig& c, const std::vector<WeightTensor>& tensors, TensorDtype dtype) {
  const std::size_t elem = dtype == TensorDtype::f32 ? 4 : 2;
  const std::size_t data_offset = align64(kWeightHeaderBytes + kTensorEntryBytes * tensors.size());
  std::size_t size = data_offset;
  std::vector<std::size_t> offsets;
  for (const WeightTensor& t : tensors) {
    offsets.push_back(size);
    size = align64(size + t.values.size() * elem);
  }
  std::vector<std::uint8_t> b(size, 0);
  std::memcpy(b.data(), kWeightMagic, 8);
  put_u32(b, 8, kWeightFormatVersion);
  put_u64(b, 16, size);
  put_u32(b, 24, static_cast<std::uint32_t>(c.kind));
  put_u32(b, 28, static_cast<std::uint32_t>(tensors.size()));
  put_u64(b, 32, kWeightHeaderBytes);
  put_u64(b, 40, data_offset);
  put_u32(b, 48, c.laser_channels);
  put_u32(b, 52, c.laser_length);
  put_u32(b, 56, c.has_laser() ? kLaserConvCount : 0);
  put_u32(b, 60, c.camera_channels);
  put_u32(b, 64, c.camera_height);
  put_u32(b, 68, c.camera_width);
  put_u32(b, 72, c.has_camera() ? kCameraConvCount : 0);
  put_u32(b, 76, c.laser_features);
  put_u32(b, 80, c.camera_features);
  put_u32(b, 84, c.head_hidden);
  put_f32(b, 88, c.laser_scale);
  for (std::size_t j = 0; j < 3; ++j) {
    put_f32(b, 92 + 4 * j, c.camera_mean[j]);
    put_f32(b, 104 + 4 * j, c.camera_std[j]);
  }
  put_u32(b, 116, c.rotation.classes);
  put_f64(b, 120, c.rotation.lo);
  put_f64(b, 128, c.rotation.width);
  put_u32(b, 136, c.translation.classes);
  put_f64(b, 144, c.translation.lo);
  put_f64(b, 152, c.translation.width);
  for (std::size_t i = 0; i < kLaserConvCount; ++i) {
    const LaserConvSpec& s = c.laser_convs[i];
    const std::uint32_t v[5] = {s.out_channels, s.kernel, s.stride, s.padding, s.pool};
    for (std::size_t k = 0; k < 5; ++k) put_u32(b, 160 + 20 * i + 4 * k, v[k]);
  }
  for (std::size_t i = 0; i < kCameraConvCount; ++i) {
    const CameraConvSpec& s = c.camera_convs[i];
    const std::uint32_t v[4] = {s.out_channels, s.kernel, s.stride, s.padding};
    for (std::size_t k = 0; k < 4; ++k) put_u32(b, 280 + 16 * i + 4 * k, v[k]);
  }
  for (std::size_t i = 0; i < tensors.size(); ++i) {
    const WeightTensor& t = tensors[i];
    const std::size_t e = kWeightHeaderBytes + kTensorEntryBytes * i;
    if (t.name.size() >= kTensorNameBytes) throw std::invalid_argument("tensor name too long: " + t.name);
    if (t.shape.empty() || t.shape.size() > 4) throw std::invalid_argument("tensor " + t.name + ": 1..4 dims");
    std::memcpy(b.data() + e, t.name.data(), t.name.size());
    put_u32(b, e + 56, static_cast<std::uint32_t>(dtype));
    put_u32(b, e + 60, static_cast<std::uint32_t>(t.shape.size()));
    for (std::size_t d = 0; d < t.shape.size(); ++d) put_u32(b, e + 64 + 4 * d, static_cast<std::uint32_t>(t.shape[d]));
    put_u64(b, e + 80, offsets[i]);
    put_u64(b, e + 88, t.values.size() * elem);
    for (std::size_t k = 0; k < t.values.size(); ++k) {
      if (dtype == TensorDtype::f32) {
        put_f32(b, offsets[i] + 4 * k, t.values[k]);
      } else {
        const std::uint16_t h = float_to_half(t.values[k]);
        b[offsets[i] + 2 * k] = static_cast<std::uint8_t>(h);
        b[offsets[i] + 2 * k + 1] = static_cast<std::uint8_t>(h >> 8);
      }
    }
  }
  put_u32(b, 12, crc32(b.data() + 16, b.size() - 16));
  return b;
}

void save_weight_file(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  if (!out || !out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size())))
    throw std::runtime_error(path + ": cannot write the weight file");
}

}  // namespace fusion
