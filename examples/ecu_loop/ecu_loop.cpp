// ecu_loop MODEL.fwt SEQUENCE_DIR [--laser-fallback W.fwt] [--camera-fallback W.fwt] [--rate-hz 10]
//          [--frames N] [--no-wait] [--inject-faults SEED]
// What an ECU application does with the engine: build a fusion::Odometer once, then run a 10 Hz
// sensor loop over a KITTI-format sequence — read the scan and the image file as the drivers would
// hand them over (the PNG is decoded here, outside the per-frame call), push the frame, use the
// estimate — and watch the 100 ms deadline. Prints each overrun and, at the end, the latency
// p50/p99/max, the overrun count and the frames per status.
//
// --inject-faults SEED corrupts the sensor stream on purpose, the faults of docs/embedding.md: a
// missing, empty, all-zero or NaN scan; a missing, truncated or corrupt PNG (which decode_png
// refuses: the frame goes in without a camera) or a blank image; a repeated or out-of-order
// timestamp; a 0.5 s gap. The loop must go on and never see NaN. --no-wait runs as fast as it can
// (for tests); the deadline is still checked against the per-frame work.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "fusion/data/data_error.hpp"
#include "fusion/data/kitti_sequence.hpp"
#include "fusion/odometer.hpp"
#include "fusion/data/camera_image.hpp"

namespace {

enum Fault { none, scan_missing, scan_empty, scan_zero, scan_nan, png_missing, png_truncated, png_corrupt,
             image_blank, time_repeated, time_backwards, time_gap, fault_kinds };
const char* kFaultNames[] = {"none", "scan missing", "scan empty", "scan all zero", "scan NaN", "PNG missing",
                             "PNG truncated", "PNG corrupt", "image blank", "timestamp repeated",
                             "timestamp backwards", "0.5 s gap"};

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(f), {});
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s MODEL.fwt SEQUENCE_DIR [--laser-fallback W] [--camera-fallback W] [--rate-hz 10] "
                 "[--frames N] [--no-wait] [--inject-faults SEED]\n", argv[0]);
    return 2;
  }
  fusion::OdometerConfig config;
  config.model_path = argv[1];
  double rate_hz = 10.0;
  std::size_t max_frames = 0;
  bool wait = true, inject = false;
  unsigned seed = 0;
  for (int i = 3; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--rate-hz") && has_value) rate_hz = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--frames") && has_value) max_frames = std::strtoul(argv[++i], nullptr, 10);
    else if (!std::strcmp(argv[i], "--laser-fallback") && has_value) config.laser_fallback_path = argv[++i];
    else if (!std::strcmp(argv[i], "--camera-fallback") && has_value) config.camera_fallback_path = argv[++i];
    else if (!std::strcmp(argv[i], "--inject-faults") && has_value) inject = true, seed = unsigned(std::strtoul(argv[++i], nullptr, 10));
    else if (!std::strcmp(argv[i], "--no-wait")) wait = false;
    else {
      std::fprintf(stderr, "ecu_loop: unknown argument or missing value: \"%s\"\n", argv[i]);
      return 2;
    }
  }
  if (!(rate_hz > 0.0 && rate_hz <= 1000.0)) {
    std::fprintf(stderr, "ecu_loop: --rate-hz: expected a rate in (0, 1000] Hz, found %g\n", rate_hz);
    return 2;
  }
  using clock = std::chrono::steady_clock;
  const auto budget = std::chrono::duration<double>(1.0 / rate_hz);
  std::optional<fusion::KittiSequence> opened;
  std::unique_ptr<fusion::Odometer> odometer;
  try {
    opened.emplace(fusion::KittiSequence::open(argv[2]));
    const fusion::KittiSequence& seq = *opened;
    if (seq.has_images()) {  // the camera's raw size, from the first frame
      const fusion::RgbImage first = seq.read_image(0);
      config.camera_width = first.width;
      config.camera_height = first.height;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ecu_loop: error: %s\n", e.what());
    return 1;
  }
  std::string error;
  odometer = fusion::Odometer::create(config, error);
  if (!odometer) {
    std::fprintf(stderr, "ecu_loop: error: %s\n", error.c_str());
    return 1;
  }

  const fusion::KittiSequence& seq = *opened;
  const std::size_t frames = max_frames ? std::min(max_frames, seq.size()) : seq.size();
  fusion::Estimate last;
  std::mt19937 rng(seed);
  std::vector<float> points;
  fusion::RgbImage image;
  std::vector<double> ms;
  std::size_t overruns = 0, by_status[4] = {}, injected[fault_kinds] = {}, nan_seen = 0;
  double last_time = -1.0;
  auto next_tick = clock::now() + budget;
  for (std::size_t i = 0; i < frames; ++i) {
    const Fault fault = inject && rng() % 4 == 0 ? Fault(1 + rng() % (fault_kinds - 1)) : none;
    ++injected[fault];
    const auto start = clock::now();
    // What the drivers hand over; a read that fails leaves that sensor out of the frame.
    fusion::SensorFrame frame;
    frame.timestamp_s = seq.has_times() ? seq.times()[i] : 0.1 * double(i);
    if (fault == time_repeated && last_time >= 0) frame.timestamp_s = last_time;
    if (fault == time_backwards && last_time >= 0) frame.timestamp_s = last_time - 0.05;
    if (fault == time_gap) frame.timestamp_s += 0.5;  // and the stream goes on from there
    try {
      if (seq.has_scans() && fault != scan_missing) {
        points = seq.read_scan(i).xyzr;
        if (fault == scan_empty) points.clear();
        if (fault == scan_zero) std::fill(points.begin(), points.end(), 0.0f);
        if (fault == scan_nan) std::fill(points.begin(), points.end(), std::nanf(""));
        frame.laser = fusion::LaserScanView::points(points);
      }
    } catch (const fusion::DataError& e) {
      std::printf("frame %zu: scan unreadable (%s)\n", i, e.what());
    }
    try {
      if (seq.has_images() && fault != png_missing) {
        std::vector<std::uint8_t> png = read_bytes(seq.image_path(i));
        if (fault == png_truncated) png.resize(png.size() / 3);
        if (fault == png_corrupt && png.size() > 100) png[png.size() / 2] ^= 0x40;
        image = fusion::decode_png(png, seq.image_path(i));
        if (fault == image_blank) std::fill(image.pixels.begin(), image.pixels.end(), 0);
        frame.camera = fusion::CameraImageView{image.pixels.data(), image.width, image.height, 0};
      }
    } catch (const fusion::DataError& e) {
      if (!inject) std::printf("frame %zu: image unreadable (%s)\n", i, e.what());
    }
    const fusion::Estimate est = odometer->push(frame);
    last = est;
    if (est.status != fusion::FrameStatus::held || !(est.faults & (fusion::fault::timestamp_not_increasing |
                                                                    fusion::fault::timestamp_invalid)))
      last_time = frame.timestamp_s;
    const double took = std::chrono::duration<double, std::milli>(clock::now() - start).count();
    if (!std::isfinite(est.delta_d) || !std::isfinite(est.delta_theta) || !std::isfinite(est.x) || !std::isfinite(est.z)) ++nan_seen;
    ++by_status[int(est.status)];
    if (i > 0) ms.push_back(took);
    if (took > budget.count() * 1e3) {
      ++overruns;
      std::printf("frame %zu: deadline overrun, %.1f ms > %.1f ms\n", i, took, budget.count() * 1e3);
    }
    if (inject && fault != none) {
      char text[1024];
      fusion::describe_faults(est.faults, text);
      std::printf("frame %zu: injected \"%s\" -> %s (%s)\n", i, kFaultNames[fault],
                  std::string(fusion::frame_status_name(est.status)).c_str(), text);
    }
    if (wait) std::this_thread::sleep_until(next_tick);
    next_tick += std::chrono::duration_cast<clock::duration>(budget);
  }
  if (ms.empty()) {
    std::printf("ecu_loop: fewer than 2 frames, nothing estimated\n");
    return 0;
  }
  std::sort(ms.begin(), ms.end());
  std::printf("ecu_loop: %zu frames at %.1f Hz: latency p50 %.1f ms, p99 %.1f ms, max %.1f ms; %zu deadline overruns; "
              "frames: fusion %zu, laser_only %zu, camera_only %zu, held %zu; non-finite outputs %zu; "
              "final pose x %.2f m, z %.2f m, heading %.2f deg\n",
              frames, rate_hz, ms[ms.size() / 2], ms[std::min(ms.size() - 1, ms.size() * 99 / 100)], ms.back(), overruns,
              by_status[0], by_status[1], by_status[2], by_status[3], nan_seen, last.x, last.z,
              last.theta * 180.0 / 3.14159265358979323846);
  if (inject) {
    std::printf("ecu_loop: injected faults:");
    for (int k = 1; k < fault_kinds; ++k) std::printf(" %s %zu;", kFaultNames[k], injected[k]);
    std::printf(" survived\n");
  }
  return nan_seen == 0 ? 0 : 1;
}
