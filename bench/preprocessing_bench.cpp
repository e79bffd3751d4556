// Pre-processing and end-to-end tiers of fusion_bench (registered when the data library is built):
//   preprocess/laser        ring recovery + layer extraction + binning of a 64-ring, ~120k-point scan
//   preprocess/resize       area resize of a 1241 x 376 RGB image to 416 x 128
//   preprocess/png_decode   PNG decode (OpenCV imgcodecs) of a 1241 x 376 street-like image
//   end_to_end/<isa>        both frames' PNG decode + resize + laser pre-processing + inference,
//                           2 threads (what a sensor loop pays per frame; the previous frame's
//                           pre-processed inputs are reused in a real loop, so this is an upper bound)
#include <benchmark/benchmark.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <vector>

#include "fusion/model/network.hpp"
#include "fusion/data/camera_image.hpp"
#include "fusion/odometer/laser_scan.hpp"
#include "fusion/model/weight_file.hpp"

namespace fusion::bench {

const WeightFile& bench_weights_for_preprocessing();

namespace {

// A scan stored laser by laser like KITTI's: 64 rings of ~1900 points, azimuth increasing.
std::vector<float> synthetic_scan(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> noise(-0.02f, 0.02f);
  std::vector<float> xyzr;
  for (int ring = 0; ring < 64; ++ring) {
    const double elevation = (2.0 - ring * 26.8 / 63.0) * M_PI / 180.0;
    for (int k = 0; k < 1900; ++k) {
      const double azimuth = -M_PI + 2 * M_PI * k / 1900.0;
      const double range = 8.0 + 4.0 * std::sin(3 * azimuth) + noise(rng);
      xyzr.insert(xyzr.end(), {float(range * std::cos(elevation) * std::cos(azimuth)),
                               float(range * std::cos(elevation) * std::sin(azimuth)), float(range * std::sin(elevation)), 0.5f});
    }
  }
  return xyzr;
}

RgbImage synthetic_image(std::uint32_t seed) {
  std::mt19937 rng(seed);
  RgbImage img{376, 1241, std::vector<std::uint8_t>(376 * 1241 * 3)};
  for (std::size_t y = 0; y < img.height; ++y)
    for (std::size_t x = 0; x < img.width; ++x)
      for (std::size_t c = 0; c < 3; ++c)
        img.pixels[(y * img.width + x) * 3 + c] = std::uint8_t((y < 150 ? 180 + y / 4 : 60 + (x * 7 + y * 3) % 90) + rng() % 8);
  return img;
}

std::vector<std::uint8_t> encode_png(const RgbImage& img) {
  cv::Mat m(int(img.height), int(img.width), CV_8UC3);
  for (std::size_t i = 0; i < img.height * img.width; ++i) {
    m.data[3 * i] = img.pixels[3 * i + 2];
    m.data[3 * i + 1] = img.pixels[3 * i + 1];
    m.data[3 * i + 2] = img.pixels[3 * i];
  }
  std::vector<std::uint8_t> bytes;
  cv::imencode(".png", m, bytes, {cv::IMWRITE_PNG_COMPRESSION, 3});
  return bytes;
}

void bm_laser(benchmark::State& state) {
  const auto scan = synthetic_scan(1);
  for (auto _ : state) benchmark::DoNotOptimize(preprocess_scan(scan).stats.bins_filled);
  state.counters["points"] = double(scan.size() / 4);
}

void bm_resize(benchmark::State& state) {
  const RgbImage img = synthetic_image(2);
  for (auto _ : state) benchmark::DoNotOptimize(area_resize(img).pixels.data());
}

void bm_png_decode(benchmark::State& state) {
  const auto png = encode_png(synthetic_image(3));
  for (auto _ : state) benchmark::DoNotOptimize(decode_png(png, "bench").pixels.data());
  state.counters["png_kB"] = double(png.size()) / 1e3;
}

void bm_end_to_end(benchmark::State& state, Isa isa) {
  Network net(bench_weights_for_preprocessing(), NetworkOptions{2, true, isa});
  const auto png_prev = encode_png(synthetic_image(4)), png_curr = encode_png(synthetic_image(5));
  const auto scan_prev = synthetic_scan(6), scan_curr = synthetic_scan(7);
  const ModelConfig& c = net.config();
  for (auto _ : state) {
    const RgbImage a = area_resize(decode_png(png_prev, "prev"), c.camera_width, c.camera_height);
    const RgbImage b = area_resize(decode_png(png_curr, "curr"), c.camera_width, c.camera_height);
    const LaserVector s0 = preprocess_scan(scan_prev), s1 = preprocess_scan(scan_curr);
    benchmark::DoNotOptimize(net.run({s0.ranges, s1.ranges, a.pixels, b.pixels}).translation.soft);
  }
}

}  // namespace

void register_preprocessing_benchmarks() {
  benchmark::RegisterBenchmark("preprocess/laser", bm_laser)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("preprocess/resize", bm_resize)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("preprocess/png_decode", bm_png_decode)->Unit(benchmark::kMicrosecond);
  const ModelConfig& c = bench_weights_for_preprocessing().config();
  if (c.kind == ModelKind::fusion && c.laser_length == kLaserBins)
    for (Isa isa : runnable_isas()) {
      if (isa == Isa::sse2) continue;
      benchmark::RegisterBenchmark(("end_to_end/" + std::string(isa_name(isa)) + "/threads:2").c_str(), bm_end_to_end, isa)
          ->Unit(benchmark::kMillisecond)->UseRealTime();
    }
}

}  // namespace fusion::bench
