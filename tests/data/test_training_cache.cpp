// The training cache (fusion prep): on a small synthetic sequence, every file holds what the
// library's pre-processing gives frame by frame, the bytes do not depend on the thread count,
// meta.json describes the arrays, and a bad frame fails the run without leaving a meta.json.
#include <algorithm>
#include <doctest/doctest.h>

#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "data/data_test_support.hpp"
#include "fusion/data/data_error.hpp"
#include "fusion/data/training_cache.hpp"
#include "fusion/odometer/planar_motion.hpp"
#include "fusion/model/weight_writer.hpp"

using namespace fusion;
using fusion::test::read_bytes;
using fusion::test::TempDir;
namespace fs = std::filesystem;

TEST_CASE("data/cache: files, contents, thread independence and meta.json") {
  TempDir tmp;
  fusion::test::SequenceSpec spec;
  spec.frames = 7;
  const std::string dir = fusion::test::make_odometry_sequence(tmp, spec);
  const KittiSequence seq = KittiSequence::open(dir);
  CacheOptions one;
  one.threads = 1;
  one.chunk_frames = 3;
  std::vector<std::size_t> progress;
  const CacheSummary s1 = write_training_cache(seq, tmp / "c1", one, [&](std::size_t d, std::size_t t) {
    CHECK(t == 7);
    progress.push_back(d);
  });
  CHECK(progress == std::vector<std::size_t>{3, 6, 7});
  CacheOptions two;
  two.threads = 2;
  const CacheSummary s2 = write_training_cache(seq, tmp / "c2", two);
  CHECK(s1.files == s2.files);
  CHECK(s1.files.back() == "meta.json");
  for (const char* f : {"scans.f32", "images.u8", "frames.bin", "times.f64", "poses.f64", "pairs.bin"})
    CHECK(read_bytes(tmp / (std::string("c1/") + f)) == read_bytes(tmp / (std::string("c2/") + f)));

  const std::size_t n = 7;
  const auto scans = read_bytes(tmp / "c1/scans.f32");
  const auto images = read_bytes(tmp / "c1/images.u8");
  const auto pairs = read_bytes(tmp / "c1/pairs.bin");
  const auto frames = read_bytes(tmp / "c1/frames.bin");
  REQUIRE(scans.size() == n * kLaserBins * 4);
  REQUIRE(images.size() == n * 128 * 416 * 3);
  REQUIRE(pairs.size() == (n - 1) * sizeof(PairRecord));
  REQUIRE(frames.size() == n * sizeof(FrameRecord));
  CHECK(read_bytes(tmp / "c1/poses.f64").size() == n * 12 * 8);
  CHECK(read_bytes(tmp / "c1/times.f64").size() == n * 8);
  for (std::size_t i : {0u, 4u, 6u}) {
    const LaserVector v = preprocess_scan(seq.read_scan(i).xyzr);
    CHECK(std::memcmp(scans.data() + i * kLaserBins * 4, v.ranges.data(), kLaserBins * 4) == 0);
    const RgbImage r = area_resize(seq.read_image(i));
    CHECK(std::memcmp(images.data() + i * r.pixels.size(), r.pixels.data(), r.pixels.size()) == 0);
    FrameRecord rec;
    std::memcpy(&rec, frames.data() + i * sizeof rec, sizeof rec);
    CHECK(rec.layer == v.stats.layer);
    CHECK(rec.bins_filled == v.stats.bins_filled);
    CHECK(rec.rings == v.stats.rings.size());
  }
  const std::vector<PlanarMotion> m = ground_truth_motions(seq.poses());
  const ModelConfig c = paper_config(ModelKind::fusion);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    PairRecord p;
    std::memcpy(&p, pairs.data() + i * sizeof p, sizeof p);
    CHECK(p.delta_d == m[i].delta_d);
    CHECK(p.delta_theta == m[i].delta_theta);
    const MotionClasses k = motion_classes(m[i], c.translation, c.rotation);
    CHECK(p.translation_class == k.translation);
    CHECK(p.rotation_class == k.rotation);
  }

  std::ifstream in(tmp / "c1/meta.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  CHECK(j["format"] == kCacheFormatName);
  CHECK(j["version"] == kCacheFormatVersion);
  CHECK(j["frames"] == n);
  CHECK(j["pairs"] == n - 1);
  CHECK(j["arrays"]["scans"]["shape"] == nlohmann::json::array({n, kLaserBins}));
  CHECK(j["arrays"]["images"]["shape"] == nlohmann::json::array({n, 128, 416, 3}));
  CHECK(j["arrays"]["pairs"]["dtype"][0][0] == "delta_d");
  CHECK(j["classes"]["translation"]["classes"] == 270);
  CHECK(j["classes"]["rotation"]["width"].get<double>() == doctest::Approx(0.1 * 3.14159265358979323846 / 180));
  CHECK(j["camera"]["source_sizes"]["120x40"] == n);
  CHECK(j["laser"]["layer"] == "auto");
  CHECK(j["laser"]["scan"] == "layer");
  CHECK_FALSE(fs::exists(tmp / "c1/meta.json.tmp"));

  // --scan terrain-free: the layer without its terrain returns, the rest unchanged.
  CacheOptions free = two;
  free.terrain_free = true;
  const CacheSummary s3 = write_training_cache(seq, tmp / "c3", free);
  const auto free_scans = read_bytes(tmp / "c3/scans.f32");
  REQUIRE(free_scans.size() == scans.size());
  std::size_t terrain = 0, differing = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const LaserVector v = preprocess_scan(seq.read_scan(i).xyzr);
    CHECK(std::memcmp(free_scans.data() + i * kLaserBins * 4, v.terrain_free.data(), kLaserBins * 4) == 0);
    terrain += v.stats.terrain_points;
    differing += v.terrain_free != v.ranges ? 1 : 0;
  }
  CHECK(differing > 0);  // the synthetic rings' random ranges hold terrain-like returns
  CHECK(s3.terrain_points == terrain);
  for (const char* f : {"images.u8", "frames.bin", "times.f64", "poses.f64", "pairs.bin"})
    CHECK(read_bytes(tmp / (std::string("c3/") + f)) == read_bytes(tmp / (std::string("c2/") + f)));
  std::ifstream in3(tmp / "c3/meta.json");
  const nlohmann::json j3 = nlohmann::json::parse(in3);
  CHECK(j3["laser"]["scan"] == "terrain_free");
  CHECK(j3["laser"]["terrain_points"] == terrain);
}

TEST_CASE("data/cache: absent layers, missing sensors and a bad frame") {
  TempDir tmp;
  fusion::test::SequenceSpec spec;
  spec.frames = 5;
  spec.images = false;
  spec.poses = false;
  const std::string dir = fusion::test::make_odometry_sequence(tmp, spec);
  CacheOptions o;
  o.laser.layer = 40;  // the synthetic scans have 7 rings
  const CacheSummary s = write_training_cache(KittiSequence::open(dir), tmp / "c", o);
  CHECK(s.frames_without_layer == 5);
  CHECK_FALSE(s.images);
  CHECK(s.pairs == 0);
  CHECK_FALSE(fs::exists(tmp / "c/images.u8"));
  CHECK_FALSE(fs::exists(tmp / "c/pairs.bin"));
  std::ifstream in(tmp / "c/meta.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  CHECK(j["laser"]["layer"] == 40);
  CHECK(j["laser"]["frames_without_layer"] == 5);
  CHECK_FALSE(j["arrays"].contains("images"));

  // A scan that turns bad after opening: the run fails naming it, and leaves no meta.json.
  const KittiSequence seq = KittiSequence::open(dir);
  fusion::test::write_file(dir + "/velodyne/000003.bin", "abc", 3);
  CHECK_THROWS_WITH_AS(write_training_cache(seq, tmp / "c", o), doctest::Contains("velodyne/000003.bin: byte 0"), DataError);
  CHECK_FALSE(fs::exists(tmp / "c/meta.json"));
  fusion::test::write_file(tmp / "file", "x", 1);
  CHECK_THROWS_AS(write_training_cache(seq, tmp / "file", o), DataError);
}

TEST_CASE("data/cache: a cropped scan stops the cache, or is written without a layer when asked") {
  TempDir tmp;
  fusion::test::SequenceSpec spec;
  spec.frames = 4;
  spec.images = false;
  const std::string dir = fusion::test::make_odometry_sequence(tmp, spec);
  fusion::test::ScanSpec cropped;
  cropped.start_deg = -45.0;
  cropped.sweep_deg = 90.0;  // a camera's field of view
  cropped.per_ring = 300;
  fusion::test::write_floats(dir + "/velodyne/000002.bin", fusion::test::synthetic_scan(cropped));
  const KittiSequence seq = KittiSequence::open(dir);
  CacheOptions o;
  CHECK_THROWS_WITH_AS(write_training_cache(seq, tmp / "c", o),
                       doctest::Contains("velodyne/000002.bin: laser azimuth coverage: expected full 360-degree rings"), DataError);
  o.empty_unusable_frames = true;
  o.terrain_free = true;
  const CacheSummary s = write_training_cache(seq, tmp / "c", o);
  CHECK(s.frames_unusable == 1);
  CHECK(s.frames_without_layer == 1);
  const auto scans = read_bytes(tmp / "c/scans.f32");
  const auto frames = read_bytes(tmp / "c/frames.bin");
  REQUIRE(scans.size() == 4 * kLaserBins * 4);
  for (std::size_t i = 0; i < 4; ++i) {
    FrameRecord rec;
    std::memcpy(&rec, frames.data() + i * sizeof rec, sizeof rec);
    std::vector<float> row(kLaserBins);
    std::memcpy(row.data(), scans.data() + i * kLaserBins * 4, kLaserBins * 4);
    if (i == 2) {
      CHECK(rec.layer == -1);
      CHECK(rec.bins_filled == 0);
      CHECK(std::all_of(row.begin(), row.end(), [](float v) { return v == 0.0f; }));
    } else {
      const LaserVector v = preprocess_scan(seq.read_scan(i).xyzr);
      CHECK(rec.layer == v.stats.layer);
      CHECK(row == v.terrain_free);
    }
  }
  std::ifstream in(tmp / "c/meta.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  CHECK(j["laser"]["frames_unusable"] == 1);
  CHECK(j["laser"]["frames_without_layer"] == 1);
}
