// ecu_loop MODEL.fwt SEQUENCE_DIR [--rate-hz 10] [--frames N] [--no-wait]
// What an ECU application does with the engine: load the model once, then run a 10 Hz sensor loop
// over a KITTI-format sequence — read the scan and the image as the drivers would hand them over,
// pre-process, infer, integrate the pose — and watch the 100 ms deadline. Prints each overrun and,
// at the end, the latency p50/p99/max and the overrun count. --no-wait runs as fast as it can
// (for tests); the deadline is still checked against the per-frame work.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "fusion/data/kitti_sequence.hpp"
#include "fusion/network/network.hpp"
#include "fusion/odometry/planar_motion.hpp"
#include "fusion/sensors/camera_image.hpp"
#include "fusion/sensors/laser_scan.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s MODEL.fwt SEQUENCE_DIR [--rate-hz 10] [--frames N] [--no-wait]\n", argv[0]);
    return 2;
  }
  double rate_hz = 10.0;
  std::size_t max_frames = 0;
  bool wait = true;
  for (int i = 3; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--rate-hz") && i + 1 < argc) rate_hz = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) max_frames = std::strtoul(argv[++i], nullptr, 10);
    else if (!std::strcmp(argv[i], "--no-wait")) wait = false;
    else {
      std::fprintf(stderr, "ecu_loop: unknown argument \"%s\"\n", argv[i]);
      return 2;
    }
  }
  try {
    using clock = std::chrono::steady_clock;
    const auto budget = std::chrono::duration<double>(1.0 / rate_hz);
    fusion::Network net = fusion::Network::load(argv[1], {/*threads=*/2});
    const fusion::ModelConfig& c = net.config();
    const fusion::KittiSequence seq = fusion::KittiSequence::open(argv[2]);
    const std::size_t frames = max_frames ? std::min(max_frames, seq.size()) : seq.size();
    std::vector<float> scan_prev, scan_curr;
    fusion::RgbImage image_prev, image_curr;
    auto read = [&](std::size_t i, std::vector<float>& scan, fusion::RgbImage& image) {
      if (c.has_laser()) scan = fusion::preprocess_scan(seq.read_scan(i).xyzr).ranges;
      if (c.has_camera()) image = fusion::area_resize(seq.read_image(i), c.camera_width, c.camera_height);
    };
    read(0, scan_prev, image_prev);
    fusion::PlanarIntegrator pose;
    std::vector<double> ms;
    std::size_t overruns = 0;
    auto next_tick = clock::now() + budget;
    for (std::size_t i = 1; i < frames; ++i) {
      const auto start = clock::now();
      read(i, scan_curr, image_curr);
      const fusion::FrameOutput& out = net.run({scan_prev, scan_curr, image_prev.pixels, image_curr.pixels});
      pose.step({out.translation.soft, out.rotation.soft});
      const double took = std::chrono::duration<double, std::milli>(clock::now() - start).count();
      ms.push_back(took);
      if (took > budget.count() * 1e3) {
        ++overruns;
        std::printf("frame %zu: deadline overrun, %.1f ms > %.1f ms\n", i, took, budget.count() * 1e3);
      }
      std::swap(scan_prev, scan_curr);
      std::swap(image_prev, image_curr);
      if (wait) std::this_thread::sleep_until(next_tick);
      next_tick += std::chrono::duration_cast<clock::duration>(budget);
    }
    std::sort(ms.begin(), ms.end());
    if (ms.empty()) {
      std::printf("ecu_loop: fewer than 2 frames, nothing estimated\n");
      return 0;
    }
    std::printf("ecu_loop: %zu frames at %.1f Hz on %s: latency p50 %.1f ms, p99 %.1f ms, max %.1f ms; %zu deadline overruns; "
                "final pose x %.2f m, z %.2f m, heading %.2f deg\n",
                ms.size(), rate_hz, std::string(fusion::isa_name(net.kernels().isa)).c_str(), ms[ms.size() / 2],
                ms[std::min(ms.size() - 1, ms.size() * 99 / 100)], ms.back(), overruns, pose.x(), pose.z(),
                pose.theta() * 180.0 / 3.14159265358979323846);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ecu_loop: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
