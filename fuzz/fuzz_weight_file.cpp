// libFuzzer target: WeightFile::parse on arbitrary bytes, with the checksum check off so mutations
// reach the header, table and tensor checks. Any input must either parse or throw WeightFileError;
// a parsed file must build a Network (whose sizes were all checked) and run one frame.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fusion/model/network.hpp"
#include "fusion/model/weight_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const fusion::WeightFile wf = fusion::WeightFile::parse({data, size}, "fuzz", {false});
    const fusion::ModelConfig& c = wf.config();
    // Keep each run fast: only small networks are executed.
    std::size_t activations = 0;
    if (c.has_laser()) for (const auto& s : fusion::laser_layer_sizes(c)) activations += s.elements();
    if (c.has_camera()) for (const auto& s : fusion::camera_layer_sizes(c)) activations += s.elements();
    if (activations > (1u << 20)) return 0;
    fusion::Network net(wf, fusion::NetworkOptions{1, false, fusion::Isa::sse2});
    std::vector<float> scan(c.has_laser() ? c.laser_length : 0, 1.0f);
    std::vector<std::uint8_t> image(c.has_camera() ? std::size_t(c.camera_height) * c.camera_width * 3 : 0, 128);
    net.run({scan, scan, image, image});
  } catch (const fusion::WeightFileError&) {
  }
  return 0;
}
