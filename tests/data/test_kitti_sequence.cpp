// KittiSequence on small synthetic sequences built in a temporary folder: the odometry layout
// (with and without poses, images or scans) and the raw layout; every validation failure (missing
// folders and files, gaps, badly named files, mismatched counts, misaligned scans) as a DataError
// naming the file.
#include <doctest/doctest.h>

#include <filesystem>

#include "data/data_test_support.hpp"
#include "fusion/data/data_error.hpp"
#include "fusion/data/kitti_sequence.hpp"

using namespace fusion;
using fusion::test::SequenceSpec;
using fusion::test::TempDir;
namespace fs = std::filesystem;

TEST_CASE("data/sequence: an odometry sequence opens, validates and reads frame by frame") {
  TempDir tmp;
  SequenceSpec spec;
  spec.frames = 5;
  const std::string dir = fusion::test::make_odometry_sequence(tmp, spec);
  const KittiSequence seq = KittiSequence::open(dir);
  CHECK(seq.layout() == KittiLayout::odometry);
  CHECK(seq.name() == "07");
  CHECK(seq.size() == 5);
  CHECK(seq.has_scans());
  CHECK(seq.has_images());
  CHECK(seq.has_times());
  CHECK(seq.has_calib());
  REQUIRE(seq.has_poses());
  CHECK(seq.poses().size() == 5);
  CHECK(seq.times()[3] == doctest::Approx(0.3));
  const Frame f = seq.read_frame(2);
  CHECK(f.index == 2);
  CHECK(f.time == doctest::Approx(0.2));
  REQUIRE(f.scan.has_value());
  CHECK(f.scan->count() > 1000);
  REQUIRE(f.image.has_value());
  CHECK(f.image->width == spec.width);
  CHECK(f.image->height == spec.height);
  REQUIRE(f.pose.has_value());
  CHECK(*f.pose == seq.poses()[2]);
  CHECK_THROWS_AS(seq.read_frame(5), std::out_of_range);
  // A trailing slash and an explicit pose file work too.
  const KittiSequence again = KittiSequence::open_odometry(dir + "/", SequenceOptions{true, true, true, tmp / "poses/07.txt"});
  CHECK(again.name() == "07");
  CHECK(again.poses_path() == tmp / "poses/07.txt");
}

TEST_CASE("data/sequence: optional parts") {
  TempDir tmp;
  SequenceSpec spec;
  spec.poses = false;
  spec.images = false;
  spec.calib = false;
  const std::string dir = fusion::test::make_odometry_sequence(tmp, spec);
  const KittiSequence seq = KittiSequence::open(dir);
  CHECK_FALSE(seq.has_poses());
  CHECK_FALSE(seq.has_images());
  CHECK_FALSE(seq.has_calib());
  CHECK(seq.read_frame(0).scan.has_value());
  CHECK_FALSE(seq.read_frame(0).image.has_value());
  CHECK_THROWS_AS(seq.read_image(0), std::out_of_range);
  CHECK_THROWS_WITH_AS(KittiSequence::open(dir, SequenceOptions{false, true, false, ""}),
                       doctest::Contains("image_2: folder: expected the image folder, found no such folder"), DataError);
  CHECK_THROWS_WITH_AS(KittiSequence::open(dir, SequenceOptions{false, false, true, ""}),
                       doctest::Contains("poses/07.txt: file: expected the sequence's pose file, found no such file"), DataError);
}

TEST_CASE("data/sequence: validation failures name the file") {
  TempDir tmp;
  SequenceSpec spec;
  spec.frames = 4;
  const std::string dir = fusion::test::make_odometry_sequence(tmp, spec);
  auto expect_error = [&](const std::string& what) {
    CAPTURE(what);
    CHECK_THROWS_WITH_AS(KittiSequence::open(dir), doctest::Contains(what.c_str()), DataError);
  };
  SUBCASE("no such folder") {
    CHECK_THROWS_WITH_AS(KittiSequence::open(tmp / "sequences/99"), doctest::Contains("99: folder: expected a KITTI sequence folder"),
                         DataError);
  }
  SUBCASE("a gap in the scans") {
    fs::remove(dir + "/velodyne/000001.bin");
    expect_error("velodyne/000001.bin: file: expected frame files numbered 0 to N-1 without a gap, found no such file (the folder "
                 "has 3 .bin files, the last 000003.bin)");
  }
  SUBCASE("an extra image") {
    fs::copy_file(dir + "/image_2/000000.png", dir + "/image_2/000004.png");
    expect_error("image_2: folder: expected 4 .png files (velodyne/ holds 4 .bin files), found 5");
  }
  SUBCASE("a badly named file") {
    fs::copy_file(dir + "/velodyne/000000.bin", dir + "/velodyne/12.bin");
    expect_error("velodyne/12.bin: file name: expected a frame file named with 6 digits, e.g. 000000.bin, found \"12.bin\"");
  }
  SUBCASE("a misaligned scan") {
    fusion::test::write_file(dir + "/velodyne/000002.bin", "0123456789abcdefXYZ", 19);
    expect_error("velodyne/000002.bin: byte 16: expected a size that is a multiple of 16 bytes");
  }
  SUBCASE("one time too many") {
    fusion::test::write_text(dir + "/times.txt", "0\n0.1\n0.2\n0.3\n0.4\n");
    expect_error("times.txt: file: expected 4 lines (one per frame; velodyne/ holds 4 scans), found 5");
  }
  SUBCASE("times.txt missing") {
    fs::remove(dir + "/times.txt");
    expect_error("times.txt: file: expected an existing file, found no such file");
  }
  SUBCASE("a pose too few") {
    fusion::write_kitti_poses(tmp / "poses/07.txt", fusion::test::synthetic_poses(3));
    expect_error("poses/07.txt: file: expected 4 poses (one per frame; velodyne/ holds 4 scans), found 3");
  }
  SUBCASE("a malformed pose line") {
    fusion::test::write_text(tmp / "poses/07.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n");
    expect_error("poses/07.txt: line 2: expected 12 numbers");
  }
  SUBCASE("a malformed calib.txt") {
    fusion::test::write_text(dir + "/calib.txt", "P0: 1 2 3\n");
    expect_error("calib.txt: line 1: expected 12 numbers (P0: a 3x4 row-major matrix), found 3 fields after the key");
  }
  SUBCASE("neither sensor") {
    fs::remove_all(dir + "/velodyne");
    fs::remove_all(dir + "/image_2");
    expect_error("expected a KITTI odometry sequence (velodyne/ and/or image_2/, times.txt), found neither velodyne/ nor image_2/");
  }
  SUBCASE("empty folders") {
    fs::remove_all(dir + "/velodyne");
    fs::remove_all(dir + "/image_2");
    fs::create_directories(dir + "/velodyne");
    expect_error("expected at least one frame, found none");
  }
  SUBCASE("a corrupt image is found when it is read") {
    fusion::test::write_text(dir + "/image_2/000003.png", "not a png");
    const KittiSequence seq = KittiSequence::open(dir);
    CHECK_NOTHROW(seq.read_image(2));
    CHECK_THROWS_WITH_AS(seq.read_image(3), doctest::Contains("image_2/000003.png: byte 0: expected the PNG signature"), DataError);
  }
}

TEST_CASE("data/sequence: the raw layout") {
  TempDir tmp;
  const std::string drive = tmp / "2011_09_26_drive_0001_sync";
  const std::size_t n = 3;
  std::string ts;
  for (std::size_t i = 0; i < n; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%010zu", i);
    fusion::test::ScanSpec s;
    s.per_ring = 300;
    fusion::test::write_floats(drive + "/velodyne_points/data/" + name + ".bin", fusion::test::synthetic_scan(s));
    fusion::test::write_png(drive + "/image_02/data/" + name + ".png", cv::Mat(8, 12, CV_8UC3, cv::Scalar(9, 8, 7)));
    ts += "2011-09-26 13:02:2" + std::to_string(5 + i) + ".500000000\n";
  }
  fusion::test::write_text(drive + "/image_02/timestamps.txt", ts);
  const KittiSequence seq = KittiSequence::open(drive);
  CHECK(seq.layout() == KittiLayout::raw);
  CHECK(seq.name() == "2011_09_26_drive_0001_sync");
  CHECK(seq.size() == n);
  REQUIRE(seq.has_times());
  CHECK(seq.times()[2] == doctest::Approx(2.0));
  CHECK_FALSE(seq.has_poses());
  const Frame f = seq.read_frame(1);
  REQUIRE(f.image.has_value());
  CHECK(f.image->pixels[0] == 7);  // BGR (9, 8, 7) -> R = 7
  fusion::test::write_text(drive + "/velodyne_points/timestamps.txt", ts + "2011-09-26 13:02:29.0\n");
  CHECK_THROWS_WITH_AS(KittiSequence::open(drive),
                       doctest::Contains("velodyne_points/timestamps.txt: file: expected 3 lines (one per frame; "
                                         "velodyne_points/data/ holds 3 scans), found 4"),
                       DataError);
  fs::remove(drive + "/velodyne_points/timestamps.txt");
  fs::rename(drive + "/image_02/data/0000000002.png", drive + "/image_02/data/000002.png");
  CHECK_THROWS_WITH_AS(KittiSequence::open(drive), doctest::Contains("file name: expected a frame file named with 10 digits"), DataError);
}
