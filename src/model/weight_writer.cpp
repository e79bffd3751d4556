// Weight-file writer (see weight_writer.hpp), the mirror of weight_file.cpp.
#include "fusion/model/weight_writer.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <stdexcept>

#include "fusion/model/crc32.hpp"
#include "fusion/model/half.hpp"

namespace fusion {
namespace {

std::size_t align_up(std::size_t x) { return (x + weight_layout::alignment - 1) / weight_layout::alignment * weight_layout::alignment; }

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
    if (spec.name == "head_translation.log_prior") {  // a distribution: log(w / sum w), w = 1 + v in (0.9, 1.1)
      double sum = 0.0;
      for (float v : t.values) sum += double(v) + 1.0;
      for (float& v : t.values) v = float(std::log((double(v) + 1.0) / sum));
    }
    out.push_back(std::move(t));
  }
  return out;
}

std::vector<std::uint8_t> write_weight_file(const ModelConfig& c, const std::vector<WeightTensor>& tensors, TensorDtype dtype) {
  namespace hdr = weight_layout::header;
  namespace ent = weight_layout::entry;
  using weight_layout::put_f32;
  using weight_layout::put_f64;
  using weight_layout::put_uint;
  const std::size_t elem = dtype == TensorDtype::f32 ? 4 : 2;
  const std::size_t data_offset = align_up(kWeightHeaderBytes + kTensorEntryBytes * tensors.size());
  std::size_t size = data_offset;  // no padding after the last tensor (as tools/export_weights.py)
  std::vector<std::size_t> offsets;
  for (const WeightTensor& t : tensors) {
    size = align_up(size);
    offsets.push_back(size);
    size += t.values.size() * elem;
  }
  std::vector<std::uint8_t> bytes(size, 0);
  const std::span<std::uint8_t> b(bytes);
  std::memcpy(b.data() + hdr::magic.offset, kWeightMagic, hdr::magic.count);
  put_uint(b, hdr::format_version, kWeightFormatVersion);
  put_uint(b, hdr::file_size, size);
  put_uint(b, hdr::model_kind, static_cast<std::uint32_t>(c.kind));
  put_uint(b, hdr::tensor_count, tensors.size());
  put_uint(b, hdr::table_offset, kWeightHeaderBytes);
  put_uint(b, hdr::data_offset, data_offset);
  put_uint(b, hdr::laser_channels, c.laser_channels);
  put_uint(b, hdr::laser_length, c.laser_length);
  put_uint(b, hdr::laser_conv_count, c.has_laser() ? kLaserConvCount : 0);
  put_uint(b, hdr::camera_channels, c.camera_channels);
  put_uint(b, hdr::camera_height, c.camera_height);
  put_uint(b, hdr::camera_width, c.camera_width);
  put_uint(b, hdr::camera_conv_count, c.has_camera() ? kCameraConvCount : 0);
  put_uint(b, hdr::laser_features, c.laser_features);
  put_uint(b, hdr::camera_features, c.camera_features);
  put_uint(b, hdr::head_hidden, c.head_hidden);
  put_f32(b, hdr::laser_scale, c.laser_scale);
  for (std::size_t j = 0; j < 3; ++j) {
    put_f32(b, hdr::camera_mean, c.camera_mean[j], j);
    put_f32(b, hdr::camera_std, c.camera_std[j], j);
  }
  put_uint(b, hdr::rotation_classes, c.rotation.classes);
  put_f64(b, hdr::rotation_lo, c.rotation.lo);
  put_f64(b, hdr::rotation_width, c.rotation.width);
  put_uint(b, hdr::translation_classes, c.translation.classes);
  put_f64(b, hdr::translation_lo, c.translation.lo);
  put_f64(b, hdr::translation_width, c.translation.width);
  for (std::size_t i = 0; i < kLaserConvCount; ++i) {
    const LaserConvSpec& s = c.laser_convs[i];
    const std::uint32_t v[5] = {s.out_channels, s.kernel, s.stride, s.padding, s.pool};
    for (std::size_t k = 0; k < 5; ++k) put_uint(b, hdr::laser_convs, v[k], 5 * i + k);
  }
  for (std::size_t i = 0; i < kCameraConvCount; ++i) {
    const CameraConvSpec& s = c.camera_convs[i];
    const std::uint32_t v[4] = {s.out_channels, s.kernel, s.stride, s.padding};
    for (std::size_t k = 0; k < 4; ++k) put_uint(b, hdr::camera_convs, v[k], 4 * i + k);
  }
  for (std::size_t j = 0; j < c.camera_activation_ranges.size(); ++j)
    put_f32(b, hdr::camera_activation_ranges, c.camera_activation_ranges[j], j);
  put_uint(b, hdr::translation_prior, c.translation_prior ? 1u : 0u);
  for (std::size_t i = 0; i < tensors.size(); ++i) {
    const WeightTensor& t = tensors[i];
    const std::size_t e = kWeightHeaderBytes + kTensorEntryBytes * i;
    if (t.name.size() >= ent::name.count) throw std::invalid_argument("tensor name too long: " + t.name);
    if (t.shape.empty() || t.shape.size() > ent::dims.count) throw std::invalid_argument("tensor " + t.name + ": 1..4 dims");
    std::memcpy(b.data() + e + ent::name.offset, t.name.data(), t.name.size());
    put_uint(b, ent::dtype, static_cast<std::uint32_t>(dtype), 0, e);
    put_uint(b, ent::ndim, t.shape.size(), 0, e);
    for (std::size_t d = 0; d < t.shape.size(); ++d) put_uint(b, ent::dims, t.shape[d], d, e);
    put_uint(b, ent::offset, offsets[i], 0, e);
    put_uint(b, ent::nbytes, t.values.size() * elem, 0, e);
    std::uint8_t* out = b.data() + offsets[i];
    for (std::size_t k = 0; k < t.values.size(); ++k) {
      if (dtype == TensorDtype::f32) {
        std::memcpy(out + 4 * k, &t.values[k], 4);  // x86-64 and aarch64 Linux are little-endian, as the file
      } else {
        const std::uint16_t h = float_to_half(t.values[k]);
        out[2 * k] = static_cast<std::uint8_t>(h);
        out[2 * k + 1] = static_cast<std::uint8_t>(h >> 8);
      }
    }
  }
  const std::size_t from = hdr::checksum.end();  // the CRC covers everything after itself
  put_uint(b, hdr::checksum, crc32(b.data() + from, b.size() - from));
  return bytes;
}

void save_weight_file(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  if (!out || !out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size())))
    throw std::runtime_error(path + ": cannot write the weight file");
}

}  // namespace fusion
