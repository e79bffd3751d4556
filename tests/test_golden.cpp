// Golden parity: the engine's logits against PyTorch's (tools/export_weights.py --golden) for the
// tiny fixtures in tests/golden, on every kernel path this machine can run, within 1e-4 of the
// largest logit; and bit-identical outputs for 1 and 2 threads.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "kernels/kernel_registry.hpp"
#include "kernels/kernel_table.hpp"
#include "fusion/model/network.hpp"
#include "fusion/model/golden_file.hpp"
#include "fusion/model/weight_file.hpp"
#include "fusion/model/weight_writer.hpp"
#include "support/naive_reference.hpp"
#include "support/test_support.hpp"
#include "support/tiny_config.hpp"

using namespace fusion;
using namespace fusion::test;

namespace {

// The layer plan (Network::layers(), what `fusion info` prints): each layer names a runnable kernel of
// the registry whose element type is the layer's; the camera convolutions in `camera`, the rest
// (laser convolutions, every Linear but the bf16 camera.fc and laser.fc) as the precision keeps them.
void check_plan(const Network& net, ElementType camera) {
  for (const LayerInfo& l : net.layers()) {
    INFO(l.name, " ", std::string(element_type_name(l.element)), " ", l.algorithm, " ", l.kernel);
    const bool camera_conv = l.name.rfind("camera.conv", 0) == 0;
    if (camera_conv) CHECK(l.element == camera);
    if (l.name.rfind("laser.conv", 0) == 0 || l.name.rfind("head_", 0) == 0) CHECK(l.element == ElementType::f32);
    const KernelEntry* entry = nullptr;
    for (const KernelEntry& e : kernel_registry())
      if (l.kernel == e.name) entry = &e;
    REQUIRE(entry != nullptr);
    CHECK(entry->runnable);
    CHECK(entry->element == l.element);
    const bool winograd = l.algorithm.rfind("winograd", 0) == 0;
    CHECK(entry->op == (winograd ? KernelOp::winograd_input : camera_conv || l.name.rfind("laser.conv", 0) == 0
                                                                   ? KernelOp::conv_tile
                                                                   : KernelOp::linear_rows));
  }
}
constexpr double kParityTolerance = 1e-4;
}

TEST_CASE("golden parity with PyTorch on every kernel path") {
  const std::string dir = test_data_dir() + "/golden/";
  for (const char* name : {"tiny_fusion", "tiny_laser", "tiny_camera", "tiny_fusion_f16"}) {
    const std::string weights_path = dir + name + ".fwt";
    const std::string golden_path = dir + name + "_golden.bin";
    REQUIRE_MESSAGE(std::filesystem::exists(weights_path), weights_path, " is missing (tests/golden/make_fixtures.sh)");
    const WeightFile wf = WeightFile::load(weights_path);
    const GoldenFile golden = load_golden_file(golden_path);
    REQUIRE(!golden.cases.empty());
    for (Isa isa : runnable_isas()) {
      NetworkOptions options;
      options.force_isa = true;
      options.isa = isa;
      Network net(wf, options);
      const auto results = compare_golden(net, golden);
      for (std::size_t i = 0; i < results.size(); ++i) {
        INFO(name, " on ", isa_name(isa), " case ", i, ": rotation ", results[i].rotation_error, ", translation ",
             results[i].translation_error);
        CHECK(results[i].worst() <= kParityTolerance);
      }
    }
  }
}

TEST_CASE("golden parity with PyTorch with Winograd on every layer it applies to, and with none") {
  const std::string dir = test_data_dir() + "/golden/";
  for (const char* name : {"tiny_fusion", "tiny_camera"}) {
    const WeightFile wf = WeightFile::load(dir + name + ".fwt");
    const GoldenFile golden = load_golden_file(dir + name + "_golden.bin");
    for (Isa isa : runnable_isas())
      for (ConvSelection conv : {ConvSelection::winograd, ConvSelection::direct}) {
        NetworkOptions options;
        options.force_isa = true;
        options.isa = isa;
        options.conv = conv;
        Network net(wf, options);
        std::size_t winograd_layers = 0, three_by_three = 0;  // layers Winograd applies to
        for (const LayerInfo& l : net.layers()) winograd_layers += l.algorithm == "winograd_f4x4";
        check_plan(net, ElementType::f32);
        std::size_t h = wf.config().camera_height, w = wf.config().camera_width;
        for (const CameraConvSpec& s : wf.config().camera_convs) {
          const std::size_t st = s.stride, k = s.kernel, p = s.padding;
          three_by_three += (k == 3 && st == 1 && p == 1) || (k == 5 && st == 2 && p == 2 && h % 2 == 0 && w % 2 == 0);
          h = conv_output_size(h, k, st, p);
          w = conv_output_size(w, k, st, p);
        }
        REQUIRE(three_by_three >= 5);  // conv2, conv3, conv3_1, conv4_1, conv5_1
        CHECK(winograd_layers == (conv == ConvSelection::winograd ? three_by_three : 0u));
        const auto results = compare_golden(net, golden);
        for (std::size_t i = 0; i < results.size(); ++i) {
          INFO(name, " on ", isa_name(isa), " conv ", conv_selection_name(conv), " case ", i, ": rotation ",
               results[i].rotation_error, ", translation ", results[i].translation_error);
          CHECK(results[i].worst() <= kParityTolerance);
        }
      }
  }
}

TEST_CASE("network output is bit-identical for 1 and 2 threads") {
  const std::string dir = test_data_dir() + "/golden/";
  const WeightFile wf = WeightFile::load(dir + "tiny_fusion.fwt");
  const GoldenFile golden = load_golden_file(dir + "tiny_fusion_golden.bin");
  for (Isa isa : runnable_isas()) {
    NetworkOptions options{1, true, isa};
    Network one(wf, options);
    options.threads = 2;
    Network two(wf, options);
    for (const GoldenCase& gc : golden.cases) {
      const FrameInput in{gc.scan_prev, gc.scan_curr, gc.image_prev, gc.image_curr};
      const std::vector<float> a(one.run(in).translation.logits.begin(), one.run(in).translation.logits.end());
      const std::vector<float> b(two.run(in).translation.logits.begin(), two.run(in).translation.logits.end());
      CHECK(std::memcmp(a.data(), b.data(), a.size() * 4) == 0);
    }
  }
}

TEST_CASE("bf16 precision: close to PyTorch where AVX512_BF16 exists, a clear refusal elsewhere") {
  const std::string dir = test_data_dir() + "/golden/";
  const WeightFile wf = WeightFile::load(dir + "tiny_fusion.fwt");
  const GoldenFile golden = load_golden_file(dir + "tiny_fusion_golden.bin");
  if (!kernel_path_runs(kernel_table(Isa::avx512), ElementType::bf16)) {
    CHECK_THROWS_WITH_AS(Network(wf, NetworkOptions{2, true, detect_isa(), Precision::bf16}),
                         doctest::Contains("precision bf16: expected a CPU with AVX512_BF16"), std::invalid_argument);
    return;
  }
  CHECK_THROWS_AS(Network(wf, NetworkOptions{2, true, Isa::avx2, Precision::bf16}), std::invalid_argument);
  // Direct bf16 everywhere, and Winograd F(2x2) bf16 on every layer it applies to (conv2, conv3,
  // conv3_1, conv4_1, conv5_1, and the tiny fixture's stride-1 conv6); automatic picks by tile count.
  std::size_t applicable = 0, h = wf.config().camera_height, w = wf.config().camera_width, cin = wf.config().camera_channels;
  for (const CameraConvSpec& s : wf.config().camera_convs) {
    applicable += Conv2d::winograd_applies({cin, s.out_channels, s.kernel, s.kernel, s.stride, s.stride, s.padding, s.padding},
                                           ElementType::bf16, h, w);
    h = conv_output_size(h, s.kernel, s.stride, s.padding);
    w = conv_output_size(w, s.kernel, s.stride, s.padding);
    cin = s.out_channels;
  }
  REQUIRE(applicable >= 5);
  for (ConvSelection conv : {ConvSelection::direct, ConvSelection::winograd}) {
    Network net(wf, NetworkOptions{2, true, Isa::avx512, Precision::bf16, conv});
    std::size_t winograd_layers = 0;
    for (const LayerInfo& l : net.layers()) winograd_layers += l.algorithm == "winograd_f2x2_bf16";
    check_plan(net, ElementType::bf16);
    CHECK(winograd_layers == (conv == ConvSelection::winograd ? applicable : 0u));
    for (const auto& r : compare_golden(net, golden)) {
      INFO("bf16 parity, conv ", conv_selection_name(conv), ": rotation ", r.rotation_error, ", translation ",
           r.translation_error);
      CHECK(r.worst() <= 5e-2);  // bf16 keeps 8 significant bits; measured 1.3e-2 on this fixture (direct)
      CHECK(r.worst() > 0.0);    // and it really ran in reduced precision
    }
  }
}

TEST_CASE("bf16 conversion rounds to nearest even") {
  CHECK(float_to_bf16(1.0f) == 0x3f80);
  CHECK(bf16_to_float(float_to_bf16(1.0f + 1.0f / 256)) == 1.0f);            // tie, even stays
  CHECK(bf16_to_float(float_to_bf16(1.0f + 3.0f / 256)) == 1.0f + 4.0f / 256);  // tie, odd rounds up
  CHECK(bf16_to_float(float_to_bf16(-2.5f)) == -2.5f);
}

namespace {

// The int8 ranges of a camera model measured the way tools/export_weights.py --calibrate does
// (conv1 .. conv5_1 outputs of the double reference forward), here on the golden cases' images and
// as plain [min, max]: the calibration under test is the engine's use of them.
ModelConfig calibrated_on_goldens(const WeightFile& wf, const GoldenFile& golden) {
  ModelConfig c = wf.config();
  std::vector<float> lo(kCameraConvCount - 1, 0.0f), hi(kCameraConvCount - 1, 0.0f);
  for (const GoldenCase& gc : golden.cases) {
    std::size_t h = c.camera_height, w = c.camera_width, cin = c.camera_channels;
    std::vector<float> x(h * w * cin);
    for (std::size_t p = 0; p < h * w; ++p)
      for (std::size_t j = 0; j < 3; ++j) {
        x[p * 6 + j] = (gc.image_prev[p * 3 + j] / 255.0f - c.camera_mean[j]) / c.camera_std[j];
        x[p * 6 + 3 + j] = (gc.image_curr[p * 3 + j] / 255.0f - c.camera_mean[j]) / c.camera_std[j];
      }
    for (std::size_t i = 0; i + 1 < kCameraConvCount; ++i) {
      const CameraConvSpec& s = c.camera_convs[i];
      const std::string n = "camera." + std::string(kCameraConvNames[i]);
      std::size_t ho = 0, wo = 0;
      const auto y = conv2d_reference(x, h, w, cin, wf.values(n + ".weight"), wf.values(n + ".bias"), s.out_channels,
                                      s.kernel, s.kernel, s.stride, s.stride, s.padding, s.padding, Activation::leaky_relu,
                                      0.1, ho, wo);
      x.assign(y.begin(), y.end());
      for (float v : x) {
        lo[i] = std::min(lo[i], v);
        hi[i] = std::max(hi[i], v);
      }
      h = ho, w = wo, cin = s.out_channels;
    }
  }
  for (std::size_t i = 0; i + 1 < kCameraConvCount; ++i) {
    c.camera_activation_ranges[2 * i] = lo[i];
    c.camera_activation_ranges[2 * i + 1] = hi[i];
  }
  return c;
}

}  // namespace

TEST_CASE("int8 precision: close to PyTorch on the avx512 and avx2 paths, clear refusals") {
  const std::string dir = test_data_dir() + "/golden/";
  for (const char* name : {"tiny_fusion", "tiny_camera"}) {
    CAPTURE(name);
    const WeightFile plain = WeightFile::load(dir + name + ".fwt");
    const GoldenFile golden = load_golden_file(dir + name + "_golden.bin");
    std::vector<WeightTensor> tensors;
    for (const TensorInfo& t : plain.tensors()) tensors.push_back({t.name, t.shape, plain.values(t.name)});
    const WeightFile calibrated =
        WeightFile::parse(write_weight_file(calibrated_on_goldens(plain, golden), tensors), "calibrated.fwt");
#if defined(__aarch64__)
    // No int8 kernels on aarch64: the one path refuses the precision.
    CHECK_THROWS_WITH_AS(Network(calibrated, NetworkOptions{2, true, Isa::neon64, Precision::int8}),
                         doctest::Contains("precision int8: expected the avx512 or avx2 kernel path, found the neon64 path"),
                         std::invalid_argument);
    continue;
#endif
    CHECK_THROWS_WITH_AS(Network(calibrated, NetworkOptions{2, true, Isa::sse2, Precision::int8}),
                         doctest::Contains("precision int8: expected the avx512 or avx2 kernel path, found the sse2 path"),
                         std::invalid_argument);
    for (Isa isa : runnable_isas()) {
      if (isa == Isa::sse2) continue;
      CAPTURE(isa_name(isa));
      CHECK_THROWS_WITH_AS(Network(plain, NetworkOptions{2, true, isa, Precision::int8}),
                           doctest::Contains("camera_activation_ranges: expected the calibrated ranges"),
                           std::invalid_argument);
      Network net(calibrated, NetworkOptions{2, true, isa, Precision::int8});
      std::size_t int8_layers = 0;
      for (const LayerInfo& l : net.layers()) int8_layers += l.algorithm == "int8";
      check_plan(net, ElementType::int8);
      CHECK(int8_layers == kCameraConvCount);
      for (const auto& r : compare_golden(net, golden)) {
        INFO("int8 parity: rotation ", r.rotation_error, ", translation ", r.translation_error);
        CHECK(r.worst() <= 0.2);  // measured 0.02-0.12 of the largest logit: 8-bit activations and weights
                                  // through nine layers of 8-20 channels (random tiny weights, random images)
        CHECK(r.worst() > 0.0);   // and it really ran in reduced precision
      }
      // 1 and 2 threads: the same bytes.
      Network one(calibrated, NetworkOptions{1, true, isa, Precision::int8});
      const GoldenCase& gc = golden.cases.front();
      const FrameInput in{gc.scan_prev, gc.scan_curr, gc.image_prev, gc.image_curr};
      const std::vector<float> a(one.run(in).translation.logits.begin(), one.run(in).translation.logits.end());
      CHECK(std::memcmp(a.data(), net.run(in).translation.logits.data(), a.size() * 4) == 0);
    }
  }
#if !defined(__aarch64__)  // (there, the precision itself is refused first)
  // A camera conv past conv1 whose input is not whole quads is refused, naming the layer.
  ModelConfig odd = tiny_config(ModelKind::camera);
  odd.camera_convs[2].out_channels = 10;  // conv3 -> conv3_1's input
  for (std::size_t j = 0; j < odd.camera_activation_ranges.size(); ++j) odd.camera_activation_ranges[j] = j % 2 ? 4.0f : -0.5f;
  const WeightFile odd_file = WeightFile::parse(write_weight_file(odd, random_weights(odd, 3)), "odd.fwt");
  CHECK_THROWS_WITH_AS(Network(odd_file, NetworkOptions{2, true, selected_isa(), Precision::int8}),
                       doctest::Contains("precision int8: camera.conv3_1 has 10 input channels; expected a multiple of 4"),
                       std::invalid_argument);
#endif
  // A laser model has no camera: int8 changes nothing and needs no calibration.
  const WeightFile laser = WeightFile::load(dir + "tiny_laser.fwt");
  Network net(laser, NetworkOptions{2, true, selected_isa(), Precision::int8});
  const GoldenFile golden = load_golden_file(dir + "tiny_laser_golden.bin");
  for (const auto& r : compare_golden(net, golden)) CHECK(r.worst() <= kParityTolerance);
}

TEST_CASE("golden fixture tiny_laser.fwt: flat-prior decoding on its Python-written prior: the naive reference on its outputs") {
  const std::string dir = test_data_dir() + "/golden/";
  const WeightFile wf = WeightFile::load(dir + "tiny_laser.fwt");
  REQUIRE(wf.config().translation_prior);
  const std::vector<float>& log_prior = wf.values("head_translation.log_prior");
  REQUIRE(log_prior.size() == wf.config().translation.classes);
  const GoldenFile golden = load_golden_file(dir + "tiny_laser_golden.bin");
  Network net(wf);
  for (const GoldenCase& g : golden.cases) {
    const FrameOutput& out = net.run(FrameInput{g.scan_prev, g.scan_curr, {}, {}});
    // The class distribution from the sigmoids, over exp(log prior), its mean: in double.
    const std::span<const float> p = out.translation.probabilities;
    const std::size_t k = p.size() + 1;
    double weight = 0.0, moment = 0.0;
    for (std::size_t c = 0; c < k; ++c) {
      const double mass = (c == 0 ? 1.0 : double(p[c - 1])) - (c + 1 < k ? double(p[c]) : 0.0);
      const double w = std::max(mass, 0.0) / std::exp(double(log_prior[c]));
      weight += w;
      moment += double(c) * w;
    }
    const OrdinalBins& b = wf.config().translation;
    CHECK(out.translation.flat_prior == doctest::Approx(b.lo + (moment / weight + 0.5) * b.width).epsilon(1e-9));
    CHECK(out.rotation.flat_prior == out.rotation.soft);
  }
  // A file without a prior: flat_prior is the soft value.
  Network plain(WeightFile::load(dir + "tiny_fusion.fwt"));
  const GoldenFile fusion_golden = load_golden_file(dir + "tiny_fusion_golden.bin");
  const GoldenCase& g = fusion_golden.cases.front();
  const FrameOutput& out = plain.run(FrameInput{g.scan_prev, g.scan_curr, g.image_prev, g.image_curr});
  CHECK(out.translation.flat_prior == out.translation.soft);
}
