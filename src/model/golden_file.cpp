// Golden-file reader and the engine-vs-PyTorch parity measure (see golden_file.hpp).
#include "fusion/model/golden_file.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "fusion/model/network.hpp"

namespace fusion {
namespace {

template <class T>
void read_exact(std::ifstream& in, const std::string& path, const std::string& field, T* dst, std::size_t count) {
  if (!in.read(reinterpret_cast<char*>(dst), static_cast<std::streamsize>(count * sizeof(T))))
    throw std::runtime_error(path + ": " + field + ": expected " + std::to_string(count * sizeof(T)) +
                             " more bytes, found the end of the file (truncated)");
}

double relative_error(std::span<const float> engine, const std::vector<float>& golden) {
  double max_diff = 0.0, max_ref = 0.0;
  for (std::size_t i = 0; i < golden.size(); ++i) {
    max_diff = std::fmax(max_diff, std::fabs(double(engine[i]) - double(golden[i])));
    max_ref = std::fmax(max_ref, std::fabs(double(golden[i])));
  }
  return max_ref > 0.0 ? max_diff / max_ref : max_diff;
}

}  // namespace

GoldenFile load_golden_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": file: expected a readable golden file, found none");
  char magic[8];
  read_exact(in, path, "magic", magic, 8);
  if (std::memcmp(magic, "FUSIONGD", 8) != 0)
    throw std::runtime_error(path + ": magic (byte 0): expected \"FUSIONGD\", found other bytes");
  std::uint32_t h[7];
  read_exact(in, path, "header", h, 7);
  if (h[0] != 1) throw std::runtime_error(path + ": version (byte 8): expected 1, found " + std::to_string(h[0]));
  GoldenFile g;
  const std::uint32_t count = h[1];
  g.laser_length = h[2];
  g.camera_height = h[3];
  g.camera_width = h[4];
  g.rotation_outputs = h[5];
  g.translation_outputs = h[6];
  const std::uint64_t image_bytes = std::uint64_t(g.camera_height) * g.camera_width * 3;
  if (count > 4096 || g.laser_length > (1u << 20) || image_bytes > (1u << 28) || g.rotation_outputs > (1u << 16) ||
      g.translation_outputs > (1u << 16))
    throw std::runtime_error(path + ": header: expected plausible sizes, found case_count " + std::to_string(count) +
                             ", laser_length " + std::to_string(g.laser_length) + ", image " +
                             std::to_string(g.camera_height) + " x " + std::to_string(g.camera_width));
  for (std::uint32_t i = 0; i < count; ++i) {
    GoldenCase c;
    const std::string f = "case " + std::to_string(i);
    c.scan_prev.resize(g.laser_length);
    c.scan_curr.resize(g.laser_length);
    read_exact(in, path, f + " scan_prev", c.scan_prev.data(), g.laser_length);
    read_exact(in, path, f + " scan_curr", c.scan_curr.data(), g.laser_length);
    c.image_prev.resize(image_bytes);
    c.image_curr.resize(image_bytes);
    read_exact(in, path, f + " image_prev", c.image_prev.data(), image_bytes);
    read_exact(in, path, f + " image_curr", c.image_curr.data(), image_bytes);
    c.rotation_logits.resize(g.rotation_outputs);
    c.translation_logits.resize(g.translation_outputs);
    read_exact(in, path, f + " rotation_logits", c.rotation_logits.data(), g.rotation_outputs);
    read_exact(in, path, f + " translation_logits", c.translation_logits.data(), g.translation_outputs);
    g.cases.push_back(std::move(c));
  }
  if (in.peek() != std::char_traits<char>::eof())
    throw std::runtime_error(path + ": end: expected the end of the file after " + std::to_string(count) +
                             " cases, found trailing bytes");
  return g;
}

std::vector<GoldenComparison> compare_golden(Network& network, const GoldenFile& g) {
  const ModelConfig& c = network.config();
  auto mismatch = [](const std::string& field, std::uint64_t want, std::uint64_t found) {
    throw std::runtime_error("golden file: " + field + ": expected " + std::to_string(want) + " (the weight file's), found " +
                             std::to_string(found));
  };
  if ((c.has_laser() ? c.laser_length : 0u) != g.laser_length) mismatch("laser_length", c.laser_length, g.laser_length);
  if ((c.has_camera() ? c.camera_height : 0u) != g.camera_height) mismatch("camera_height", c.camera_height, g.camera_height);
  if ((c.has_camera() ? c.camera_width : 0u) != g.camera_width) mismatch("camera_width", c.camera_width, g.camera_width);
  if (c.rotation.classes - 1 != g.rotation_outputs) mismatch("rotation_outputs", c.rotation.classes - 1, g.rotation_outputs);
  if (c.translation.classes - 1 != g.translation_outputs)
    mismatch("translation_outputs", c.translation.classes - 1, g.translation_outputs);
  std::vector<GoldenComparison> out;
  for (const GoldenCase& gc : g.cases) {
    FrameInput in{gc.scan_prev, gc.scan_curr, gc.image_prev, gc.image_curr};
    const FrameOutput& r = network.run(in);
    out.push_back({relative_error(r.rotation.logits, gc.rotation_logits),
                   relative_error(r.translation.logits, gc.translation_logits)});
  }
  return out;
}

}  // namespace fusion
