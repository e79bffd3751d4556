// Golden vectors (docs/weight-format.md, "Golden file"): fixed inputs and PyTorch's logits, written
// by tools/export_weights.py --golden, and the parity measure the tests and `fusion golden` use.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace fusion {

class Network;

struct GoldenCase {
  std::vector<float> scan_prev, scan_curr;            // [L] or empty
  std::vector<std::uint8_t> image_prev, image_curr;  // [H][W][3] or empty
  std::vector<float> rotation_logits, translation_logits;
};

struct GoldenFile {
  std::uint32_t laser_length = 0, camera_height = 0, camera_width = 0;
  std::uint32_t rotation_outputs = 0, translation_outputs = 0;
  std::vector<GoldenCase> cases;
};

// Throws std::runtime_error naming the file, the field, what was expected and what was found.
GoldenFile load_golden_file(const std::string& path);

// max |engine - golden| / max |golden| over both heads of one case (the parity measure).
struct GoldenComparison {
  double rotation_error = 0.0, translation_error = 0.0;
  double worst() const { return rotation_error > translation_error ? rotation_error : translation_error; }
};
// Runs every case through the network; throws std::runtime_error if the golden file's sizes do not
// match the network's.
std::vector<GoldenComparison> compare_golden(Network& network, const GoldenFile& golden);

}  // namespace fusion
