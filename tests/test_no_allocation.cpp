// No heap allocation per frame after warm-up: malloc and friends are interposed (glibc lets an
// executable define them; operator new goes through malloc) and counted over a loop of frames,
// for every model kind and kernel path, with 1 and 2 threads. A separate binary, so the counter
// sees nothing but the engine.
#include <dlfcn.h>
#include <malloc.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <cmath>

#include "fusion/model/network.hpp"
#include "fusion/odometer.hpp"
#include "fusion/model/weight_writer.hpp"
#include "support/tiny_config.hpp"
#include "fusion/model/golden_file.hpp"
#include "fusion/model/weight_file.hpp"

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void* __libc_memalign(std::size_t, std::size_t);

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
inline void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  count();
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  count();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  count();
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  count();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  count();
  *out = __libc_memalign(alignment, n);
  return *out ? 0 : 12;
}
}

// The embedding API's per-frame call with raw inputs (laser pre-processing and resize included),
// through nominal frames, faults and fallbacks.
int odometer_allocations() {
  using namespace fusion;
  auto bytes = [](ModelKind kind, std::uint32_t seed) {
    const ModelConfig c = test::paper_inputs_tiny_config(kind);
    return write_weight_file(c, random_weights(c, seed));
  };
  const auto fusion_model = bytes(ModelKind::fusion, 1), laser = bytes(ModelKind::laser, 2), camera = bytes(ModelKind::camera, 3);
  std::vector<float> scan;
  for (int i = 0; i < 3600; ++i) {
    const double a = (-180.0 + 0.1 * i + 0.05) * 3.14159265358979323846 / 180.0;
    scan.insert(scan.end(), {float(9 * std::cos(a)), float(9 * std::sin(a) + 0.01 * i), 0.0f, 0.5f});
  }
  std::vector<std::uint8_t> image(1241 * 376 * 3);
  for (std::size_t i = 0; i < image.size(); ++i) image[i] = std::uint8_t(i * 7 % 251);
  const std::vector<float> nan_scan(scan.size(), std::nanf(""));
  int failures = 0;
  for (int threads : {1, 2}) {
    OdometerConfig c;
    c.model_bytes = fusion_model;
    c.laser_fallback_bytes = laser;
    c.camera_fallback_bytes = camera;
    c.network.threads = threads;
    Odometer odo(c);
    auto frame = [&](int i) {
      SensorFrame f;
      f.timestamp_s = 0.1 * i;
      const int k = i % 7;
      if (k != 2) f.laser = LaserScanView::points(k == 4 ? std::span<const float>(nan_scan) : std::span<const float>(scan));
      if (k != 3) f.camera = CameraImageView{image.data(), 1241, 376, 0};
      if (k == 5) f.timestamp_s -= 0.5;  // out of order
      return f;
    };
    for (int i = 0; i < 10; ++i) odo.push(frame(i));  // warm-up
    g_allocations = 0;
    g_counting = true;
    double sink = 0;
    for (int i = 10; i < 80; ++i) sink += odo.push(frame(i)).delta_d;
    g_counting = false;
    const long n = g_allocations.load();
    std::printf("%-12s threads %d: %ld heap allocations in 70 Odometer::push calls with faults (sink %.3f)\n", "odometer",
                threads, n, sink);
    failures += n != 0;
  }
  return failures;
}

int main() {
  const std::string dir = FUSION_TEST_DATA_DIR "/golden/";
  int failures = 0;
  for (const char* name : {"tiny_fusion", "tiny_laser", "tiny_camera"}) {
    const fusion::WeightFile plain = fusion::WeightFile::load(dir + name + ".fwt");
    // A copy with int8 ranges (any valid ones: what is counted here is allocations, not accuracy).
    fusion::ModelConfig calibrated = plain.config();
    if (calibrated.has_camera())
      for (std::size_t j = 0; j < calibrated.camera_activation_ranges.size(); ++j)
        calibrated.camera_activation_ranges[j] = j % 2 ? 4.0f : -0.5f;
    std::vector<fusion::WeightTensor> tensors;
    for (const fusion::TensorInfo& t : plain.tensors()) tensors.push_back({t.name, t.shape, plain.values(t.name)});
    const fusion::WeightFile wf = fusion::WeightFile::parse(fusion::write_weight_file(calibrated, tensors), name);
    const fusion::GoldenFile golden = fusion::load_golden_file(dir + name + "_golden.bin");
    for (fusion::Isa isa : fusion::runnable_isas())
      for (int threads : {1, 2})
      for (fusion::Precision precision : {fusion::Precision::f32, fusion::Precision::bf16, fusion::Precision::int8})
      for (fusion::ConvSelection conv : {fusion::ConvSelection::automatic, fusion::ConvSelection::winograd}) {
        const fusion::KernelTable& path = fusion::kernel_table(isa);
        if (precision == fusion::Precision::bf16 &&
            (!fusion::kernel_path_runs(path, fusion::ElementType::bf16) || !wf.config().has_camera()))
          continue;
        if (precision == fusion::Precision::int8 &&
            (!fusion::kernel_path_runs(path, fusion::ElementType::int8) || !wf.config().has_camera()))
          continue;
        if (conv == fusion::ConvSelection::winograd && (precision != fusion::Precision::f32 || !wf.config().has_camera()))
          continue;  // Winograd: fp32 camera layers only
        fusion::Network net(wf, fusion::NetworkOptions{threads, true, isa, precision, conv});
        const auto& gc = golden.cases[0];
        const fusion::FrameInput in{gc.scan_prev, gc.scan_curr, gc.image_prev, gc.image_curr};
        for (int i = 0; i < 3; ++i) net.run(in);  // warm-up: OpenMP creates its team here
        g_allocations = 0;
        g_counting = true;
        double sink = 0;
        for (int i = 0; i < 100; ++i) sink += net.run(in).translation.soft;
        g_counting = false;
        const long n = g_allocations.load();
        std::printf("%-12s %-7s %-4s conv %-8s threads %d: %ld heap allocations in 100 frames (sink %.3f)\n", name,
                    std::string(fusion::isa_name(isa)).c_str(), std::string(fusion::precision_name(precision)).c_str(),
                    std::string(fusion::conv_selection_name(conv)).c_str(), threads, n, sink);
        failures += n != 0;
      }
  }
  failures += odometer_allocations();
  if (failures) std::printf("FAIL: %d configurations allocated per frame\n", failures);
  return failures ? 1 : 0;
}
