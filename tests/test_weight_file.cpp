// The weight-file reader: a valid file round-trips, and every kind of corruption gets its clear
// error — truncation at every header and table offset, single-byte flips anywhere, a missing or
// misshapen tensor, non-finite values, sizes that do not chain, wrong magic, version or checksum.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <fstream>
#include <iterator>
#include <random>

#include "fusion/model/crc32.hpp"
#include "fusion/model/half.hpp"
#include "fusion/model/weight_file.hpp"
#include "fusion/model/weight_writer.hpp"
#include "support/tiny_config.hpp"

using namespace fusion;
using namespace fusion::test;

namespace {

std::vector<std::uint8_t> tiny_file(ModelKind kind = ModelKind::fusion, TensorDtype dtype = TensorDtype::f32) {
  const ModelConfig c = tiny_config(kind);
  return write_weight_file(c, random_weights(c, 5), dtype);
}

std::string error_of(const std::vector<std::uint8_t>& bytes, const ParseOptions& options = {}) {
  try {
    WeightFile::parse(bytes, "w.fwt", options);
  } catch (const WeightFileError& e) {
    return e.what();
  }
  return "";
}

void refresh_checksum(std::vector<std::uint8_t>& b) {
  const std::uint32_t crc = crc32(b.data() + 16, b.size() - 16);
  std::memcpy(b.data() + 12, &crc, 4);
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("crc32 matches zlib's check value") {
  CHECK(crc32("123456789", 9) == 0xCBF43926u);
  CHECK(crc32("", 0) == 0u);
  // Streaming gives the same value as one call.
  const char* text = "The quick brown fox jumps over the lazy dog";
  CHECK(crc32(text + 10, std::strlen(text) - 10, crc32(text, 10)) == crc32(text, std::strlen(text)));
  CHECK(crc32(text, std::strlen(text)) == 0x414FA339u);
}

TEST_CASE("half conversion round-trips every binary16 value") {
  std::size_t bad = 0;
  for (std::uint32_t h = 0; h < 65536; ++h) {
    const float f = half_to_float(std::uint16_t(h));
    if (std::isnan(f)) continue;
    bad += float_to_half(f) != h;
  }
  CHECK(bad == 0);
  CHECK(half_to_float(0x3c00) == 1.0f);
  CHECK(half_to_float(0x0001) == std::ldexp(1.0f, -24));
  CHECK(float_to_half(65520.0f) == 0x7c00);         // rounds to infinity
  CHECK(float_to_half(1.0f + 1.0f / 2048) == 0x3c00);  // tie to even
}

TEST_CASE("a valid file parses to its configuration and values, f32 and f16") {
  for (ModelKind kind : {ModelKind::fusion, ModelKind::laser, ModelKind::camera}) {
    const ModelConfig c = tiny_config(kind);
    const auto tensors = random_weights(c, 3);
    const WeightFile wf = WeightFile::parse(write_weight_file(c, tensors), "w.fwt");
    CHECK(wf.config().kind == kind);
    CHECK(wf.tensors().size() == tensors.size());
    for (const WeightTensor& t : tensors) CHECK(wf.values(t.name) == t.values);
    const WeightFile wh = WeightFile::parse(write_weight_file(c, tensors, TensorDtype::f16), "w.fwt");
    CHECK(wh.dtype_summary() == "f16");
    for (const WeightTensor& t : tensors)
      for (std::size_t i = 0; i < t.values.size(); ++i) CHECK(wh.values(t.name)[i] == half_to_float(float_to_half(t.values[i])));
  }
}

TEST_CASE("truncation at every header and table offset is reported, never a crash") {
  const auto full = tiny_file();
  const std::size_t table_end = kWeightHeaderBytes + 96 * 60;
  for (std::size_t len = 0; len < full.size(); len += len < table_end ? 1 : 97) {
    std::vector<std::uint8_t> cut(full.begin(), full.begin() + long(len));
    const std::string e = error_of(cut);
    INFO("length ", len);
    REQUIRE(!e.empty());
    if (len >= 16) CHECK(contains(e, "truncated"));
  }
}

TEST_CASE("every single-byte flip is detected; without the checksum none crashes") {
  const auto full = tiny_file();
  std::mt19937 rng(42);
  for (int trial = 0; trial < 3000; ++trial) {
    auto b = full;
    const std::size_t pos = trial < 1024 ? std::size_t(trial) : rng() % b.size();
    b[pos] ^= std::uint8_t(1 + rng() % 255);
    INFO("byte ", pos);
    REQUIRE(!error_of(b).empty());
    // With the checksum skipped the deeper checks run; they may accept a flipped weight value,
    // but must never crash or throw anything but WeightFileError.
    try {
      WeightFile::parse(b, "w.fwt", {false});
    } catch (const WeightFileError&) {
    }
  }
}

TEST_CASE("each corruption names its field") {
  const ModelConfig c = tiny_config(ModelKind::fusion);
  const auto tensors = random_weights(c, 5);
  const auto good = write_weight_file(c, tensors);

  SUBCASE("magic") {
    auto b = good;
    b[0] = 'X';
    CHECK(contains(error_of(b), "w.fwt: magic (byte 0): expected \"FUSIONWT\", found \"XUSIONWT\""));
  }
  SUBCASE("version") {
    auto b = good;
    b[8] = 4;
    CHECK(contains(error_of(b), "format_version (byte 8): expected 1..3, found 4"));
    b[8] = 0;
    CHECK(contains(error_of(b), "format_version (byte 8): expected 1..3, found 0"));
  }
  SUBCASE("checksum") {
    auto b = good;
    b[b.size() - 1] ^= 0x40;
    CHECK(contains(error_of(b), "checksum (byte 12)"));
  }
  SUBCASE("trailing bytes") {
    auto b = good;
    b.push_back(0);
    CHECK(contains(error_of(b), "trailing bytes"));
  }
  SUBCASE("missing tensor") {
    auto t = tensors;
    t[1].name = "laser.conv1.bias_renamed";
    CHECK(contains(error_of(write_weight_file(c, t)), "tensor 'laser.conv1.bias': expected present with shape [8], found missing"));
  }
  SUBCASE("wrong shape") {
    auto t = tensors;
    for (auto& x : t)
      if (x.name == "camera.fc.weight") {
        x.shape[1] += 1;
        x.values.resize(x.shape[0] * x.shape[1]);
      }
    CHECK(contains(error_of(write_weight_file(c, t)), "tensor 'camera.fc.weight' shape: expected [32, 120], found [32, 121]"));
  }
  SUBCASE("non-finite weight") {
    auto t = tensors;
    t[4].values[3] = std::numeric_limits<float>::quiet_NaN();
    CHECK(contains(error_of(write_weight_file(c, t)), "element 3: expected a finite value, found NaN"));
    t[4].values[3] = std::numeric_limits<float>::infinity();
    CHECK(contains(error_of(write_weight_file(c, t, TensorDtype::f16)), "found infinity"));
  }
  SUBCASE("sizes that do not chain") {
    ModelConfig bad = c;
    bad.laser_length = 3;  // too short for three stride-2 convs and three pools
    CHECK(contains(error_of(write_weight_file(bad, random_weights(c, 5))), "laser_conv["));
    bad = c;
    bad.camera_convs[3].padding = 3;  // padding must be smaller than the kernel
    CHECK(contains(error_of(write_weight_file(bad, tensors)), "camera_conv[3] (conv3_1).padding: expected 0..2, found 3"));
  }
  SUBCASE("a laser model must not carry camera fields") {
    ModelConfig bad = tiny_config(ModelKind::laser);
    const auto t = random_weights(bad, 1);
    bad.camera_height = 10;
    CHECK(contains(error_of(write_weight_file(bad, t)), "camera_height: expected 0 (laser model), found 10"));
  }
  SUBCASE("wrong model kind") {
    auto b = good;
    b[24] = 7;
    refresh_checksum(b);
    CHECK(contains(error_of(b), "model_kind: expected 1 (fusion), 2 (laser) or 3 (camera), found 7"));
  }
  SUBCASE("misaligned or out-of-file tensor") {
    auto b = good;
    b[kWeightHeaderBytes + 80] += 4;  // first tensor's offset
    refresh_checksum(b);
    CHECK(contains(error_of(b), "offset: expected a multiple of 64"));
  }
  SUBCASE("overlapping tensors") {
    auto b = good;
    std::uint64_t second;
    std::memcpy(&second, b.data() + kWeightHeaderBytes + 96 + 80, 8);
    std::memcpy(b.data() + kWeightHeaderBytes + 80, &second, 8);  // tensor 0 now sits on tensor 1
    refresh_checksum(b);
    CHECK(contains(error_of(b), "expected no overlap"));
  }
  SUBCASE("unreadable file") {
    CHECK_THROWS_WITH_AS(WeightFile::load("/nonexistent/w.fwt"), doctest::Contains("/nonexistent/w.fwt: file"), WeightFileError);
  }
}

TEST_CASE("valid file: the C++ writer and tools/export_weights.py write the same bytes for the same tensors") {
  // The fixtures of tests/golden were written by the Python exporter (make_fixtures.sh); reading one
  // and writing its configuration and tensors (file order, file dtype) again from C++ must give the
  // file byte for byte: both follow weight_layout.def, padding and checksum included.
  for (const char* name : {"tiny_fusion.fwt", "tiny_laser.fwt", "tiny_camera.fwt", "tiny_fusion_f16.fwt"}) {
    CAPTURE(name);
    const std::string path = std::string(FUSION_TEST_DATA_DIR) + "/golden/" + name;
    std::ifstream in(path, std::ios::binary);
    REQUIRE(in);
    const std::vector<std::uint8_t> python((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const WeightFile wf = WeightFile::parse(python, path);
    std::vector<WeightTensor> tensors;
    for (const TensorInfo& t : wf.tensors()) tensors.push_back({t.name, t.shape, wf.values(t.name)});
    const TensorDtype dtype = wf.dtype_summary() == "f16" ? TensorDtype::f16 : TensorDtype::f32;
    const std::vector<std::uint8_t> cpp = write_weight_file(wf.config(), tensors, dtype);
    CHECK(cpp.size() == python.size());
    CHECK(cpp == python);
  }
  // Every header byte is a field of weight_layout.def or reserved, and the reserved ones are zero.
  const auto bytes = tiny_file();
  std::size_t reserved = 0;
  for (std::size_t off = 0; off < weight_layout::header_bytes; ++off)
    if (weight_layout::is_reserved(off)) {
      ++reserved;
      CHECK(bytes[off] == 0);
    }
  CHECK(reserved == 4 + 20);  // [140, 144) and [492, 512)
}

TEST_CASE("valid file: format version 1 reads as not calibrated; version 2 keeps the int8 ranges") {
  const ModelConfig c = tiny_config(ModelKind::fusion);
  const auto tensors = random_weights(c, 5);
  auto v1 = write_weight_file(c, tensors);
  CHECK(v1[8] == 3);
  v1[8] = 1;
  refresh_checksum(v1);
  const WeightFile old = WeightFile::parse(v1, "v1.fwt");
  CHECK(old.format_version() == 1);
  CHECK_FALSE(old.config().int8_calibrated());
  // Bytes 424..487 were reserved in version 1: a value there is refused, naming the version.
  v1[430] = 7;
  refresh_checksum(v1);
  CHECK(contains(error_of(v1), "reserved (byte 430, format_version 1 has no camera_activation_ranges): expected 0, found 7"));

  ModelConfig calibrated = c;
  for (std::size_t i = 0; i + 1 < kCameraConvCount; ++i) {
    calibrated.camera_activation_ranges[2 * i] = -0.25f * float(i + 1);
    calibrated.camera_activation_ranges[2 * i + 1] = 1.5f + float(i);
  }
  auto v2_bytes = write_weight_file(calibrated, tensors);
  v2_bytes[8] = 2;  // a version-2 file is a version-3 file without a translation prior
  refresh_checksum(v2_bytes);
  const WeightFile v2 = WeightFile::parse(v2_bytes, "v2.fwt");
  CHECK(v2.format_version() == 2);
  CHECK(v2.config().int8_calibrated());
  CHECK(v2.config().camera_activation_ranges == calibrated.camera_activation_ranges);
  CHECK_FALSE(v2.config().translation_prior);
}

TEST_CASE("valid file: format version 3, the translation prior (head_translation.log_prior) and its refusals") {
  ModelConfig c = tiny_config(ModelKind::laser);
  c.translation_prior = true;
  const auto tensors = random_weights(c, 5);
  REQUIRE(tensors.back().name == "head_translation.log_prior");
  const auto good = write_weight_file(c, tensors);
  const WeightFile wf = WeightFile::parse(good, "p.fwt");
  CHECK(wf.config().translation_prior);
  CHECK(wf.values("head_translation.log_prior") == tensors.back().values);
  CHECK(good[488] == 1);
  // Without the flag the same tensors are one too many; with it and without the tensor, one missing.
  ModelConfig without = c;
  without.translation_prior = false;
  CHECK(contains(error_of(write_weight_file(without, tensors)), "tensor_count (byte 28): expected 22 for a laser model, found 23"));
  auto no_tensor = tensors;
  no_tensor.pop_back();
  CHECK(contains(error_of(write_weight_file(c, no_tensor)), "tensor_count (byte 28): expected 23 for a laser model, found 22"));

  SUBCASE("the flag is 0 or 1") {
    auto b = good;
    b[488] = 2;
    refresh_checksum(b);
    CHECK(contains(error_of(b), "translation_prior (byte 488): expected 0 (soft decoding) or 1 (the file holds "
                                "head_translation.log_prior), found 2"));
  }
  SUBCASE("versions 1 and 2 reserved its bytes") {
    auto b = good;
    b[8] = 2;
    refresh_checksum(b);
    CHECK(contains(error_of(b), "reserved (byte 488, format_version 2 has no translation_prior): expected 0, found 1"));
  }
  SUBCASE("a log probability is <= 0") {
    auto bad = tensors;
    bad.back().values[7] = 0.25f;
    CHECK(contains(error_of(write_weight_file(c, bad)),
                   "tensor 'head_translation.log_prior' element 7: expected a log probability (<= 0), found 0.25"));
  }
  SUBCASE("the probabilities sum to 1") {
    auto bad = tensors;
    for (float& v : bad.back().values) v -= 0.1f;  // sums to exp(-0.1) = 0.905
    CHECK(contains(error_of(write_weight_file(c, bad)),
                   "tensor 'head_translation.log_prior': expected exponentials summing to 1 (within 0.020000), found a sum of 0.90"));
  }
  SUBCASE("f16 keeps it within the tolerance") {
    const WeightFile f16 = WeightFile::parse(write_weight_file(c, tensors, TensorDtype::f16), "p16.fwt");
    double sum = 0.0;
    for (float v : f16.values("head_translation.log_prior")) sum += std::exp(double(v));
    CHECK(std::fabs(sum - 1.0) < 1e-3);
  }
}

TEST_CASE("corruption of the int8 ranges names the layer") {
  ModelConfig c = tiny_config(ModelKind::fusion);
  const auto tensors = random_weights(c, 5);
  for (std::size_t i = 0; i + 1 < kCameraConvCount; ++i) {
    c.camera_activation_ranges[2 * i] = -0.5f;
    c.camera_activation_ranges[2 * i + 1] = 2.0f;
  }
  SUBCASE("hi <= 0") {
    ModelConfig bad = c;
    bad.camera_activation_ranges[5] = 0.0f;  // conv3's hi
    CHECK(contains(error_of(write_weight_file(bad, tensors)),
                   "camera_activation_ranges[4..5] (conv3 output): expected finite lo <= 0 < hi"));
  }
  SUBCASE("lo > 0") {
    ModelConfig bad = c;
    bad.camera_activation_ranges[0] = 0.1f;
    CHECK(contains(error_of(write_weight_file(bad, tensors)), "camera_activation_ranges[0..1] (conv1 output)"));
  }
  SUBCASE("NaN") {
    ModelConfig bad = c;
    bad.camera_activation_ranges[15] = std::numeric_limits<float>::quiet_NaN();
    CHECK(contains(error_of(write_weight_file(bad, tensors)), "camera_activation_ranges[14..15] (conv5_1 output)"));
  }
  SUBCASE("a laser model has none") {
    ModelConfig laser = tiny_config(ModelKind::laser);
    laser.camera_activation_ranges[3] = 1.0f;
    CHECK(contains(error_of(write_weight_file(laser, random_weights(laser, 5))),
                   "camera_activation_ranges[3]: expected 0 (laser model)"));
  }
}
