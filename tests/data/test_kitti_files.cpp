// The KITTI file readers: times, calib, raw timestamps, poses and .bin scans, valid and malformed.
// Every malformed input must give a DataError naming the file, the line/field or byte offset, what
// was expected and what was found.
#include <doctest/doctest.h>

#include <cstring>
#include <string>

#include "data/data_test_support.hpp"
#include "fusion/data/data_error.hpp"
#include "fusion/data/kitti_files.hpp"
#include "fusion/data/pose_file.hpp"

using namespace fusion;
using fusion::test::TempDir;

TEST_CASE("data/files: times.txt") {
  const auto t = parse_kitti_times("0.000000e+00\n1.036400e-01\r\n2.073e-1\n\n\n", "times.txt");
  REQUIRE(t.size() == 3);
  CHECK(t[1] == doctest::Approx(0.10364));
  CHECK(parse_kitti_times("", "t").empty());
  CHECK(parse_kitti_times("+1.5\n", "t")[0] == 1.5);
  CHECK_THROWS_WITH_AS(parse_kitti_times("0\n0.1\n1.0x3\n", "times.txt"),
                       "times.txt: line 3, field 1: expected a number, found \"1.0x3\"", DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_times("0\n\n0.2\n", "times.txt"),
                       "times.txt: line 2: expected 1 numbers (a time in seconds), found an empty line", DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_times("0 1\n", "t"), doctest::Contains("line 1: expected 1 numbers (a time in seconds), found 2 fields"),
                       DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_times("0\nnan\n", "t"), "t: line 2, field 1: expected a finite number, found \"nan\"", DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_times("0\ninf\n", "t"), doctest::Contains("expected a finite number"), DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_times("0.2\n0.1\n", "t"), "t: line 2: expected a time >= the previous line's 0.2 s, found 0.1 s",
                       DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_times("+-1\n", "t"), doctest::Contains("expected a number"), DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_times(std::string("0\n\x01\xff", 4), "t"), doctest::Contains("found \"\\x01\\xff\""), DataError);
}

TEST_CASE("data/files: calib.txt") {
  const KittiCalib c = parse_kitti_calib(fusion::test::kCalibText, "calib.txt");
  CHECK(c.P[0][0] == doctest::Approx(718.856));
  CHECK(c.P[0][2] == doctest::Approx(607.1928));
  CHECK(c.P[0][6] == doctest::Approx(185.2157));
  CHECK(c.P[2][3] == doctest::Approx(45.38225));
  CHECK(c.Tr.m[11] == doctest::Approx(-0.2921968648686));
  const std::string twelve = " 1 0 0 0 0 1 0 0 0 0 1 0\n";
  // Other keys are ignored, "KEY:value" without a space is fine, blank lines are fine.
  CHECK_NOTHROW(parse_kitti_calib("P0:1 0 0 0 0 1 0 0 0 0 1 0\n\nP1:" + twelve + "P2:" + twelve + "P3:" + twelve +
                                      "R_rect: 1 2 3\nTr:" + twelve,
                                  "c"));
  CHECK_THROWS_WITH_AS(parse_kitti_calib("P0:" + twelve + "P1:" + twelve + "P2:" + twelve + "P3:" + twelve, "calib.txt"),
                       "calib.txt: file: expected a line \"Tr: 12 numbers\", found none in 4 lines", DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_calib("P0: 1 2 3\n", "calib.txt"),
                       doctest::Contains("calib.txt: line 1: expected 12 numbers (P0: a 3x4 row-major matrix), found 3 fields after the key"),
                       DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_calib("P0: 1 0 0 0 0 1 0 0 0 0 nan 0\n", "calib.txt"),
                       "calib.txt: line 1, field 12: expected a finite number, found \"nan\"", DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_calib("P0:" + twelve + "P0:" + twelve, "c"),
                       "c: line 2: expected one line \"P0:\", found a second one (the first on line 1)", DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_calib("718.8 0 0\n", "c"), doctest::Contains("c: line 1: expected \"KEY: 12 numbers\""), DataError);
}

TEST_CASE("data/files: raw timestamps.txt") {
  const auto t = parse_kitti_raw_timestamps(
      "2011-09-26 13:02:25.964389445\n2011-09-26 13:02:26.074468567\n2011-09-26 23:59:59.5\n2011-09-27 00:00:00.25\n", "ts");
  REQUIRE(t.size() == 4);
  CHECK(t[0] == 0.0);
  CHECK(t[1] == doctest::Approx(0.110079122).epsilon(1e-6));
  CHECK(t[3] - t[2] == doctest::Approx(0.75));
  CHECK_THROWS_WITH_AS(parse_kitti_raw_timestamps("2011-09-26 13:02:25.9\n2011-09-26 13:02:2x.0\n", "ts"),
                       "ts: line 2: expected a timestamp \"YYYY-MM-DD HH:MM:SS.fffffffff\", found \"2011-09-26 13:02:2x.0\"",
                       DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_raw_timestamps("2011-09-26 13:02:25.9\n2011-09-26 13:02:25.8\n", "ts"),
                       doctest::Contains("ts: line 2: expected a timestamp not before the previous line's"), DataError);
  CHECK_THROWS_AS(parse_kitti_raw_timestamps("2011-13-26 13:02:25.9\n", "ts"), DataError);
  CHECK_THROWS_AS(parse_kitti_raw_timestamps("2011-09-26 13:02:25.\n", "ts"), DataError);
}

TEST_CASE("data/files: pose files") {
  const auto p = parse_kitti_poses(
      "1.000000e+00 9.043680e-12 2.326809e-11 5.551115e-17 9.043683e-12 1.000000e+00 2.392370e-10 3.330669e-16 "
      "2.326810e-11 2.392370e-10 9.999999e-01 -4.440892e-16\n"
      "9.999978e-01 5.272628e-04 -2.066935e-03 -4.690294e-02 -5.296506e-04 9.999992e-01 -1.154865e-03 -2.839928e-02 "
      "2.066324e-03 1.155958e-03 9.999971e-01 8.586941e-01\n",
      "00.txt");
  REQUIRE(p.size() == 2);
  CHECK(p[1].t(2) == doctest::Approx(0.8586941));
  const std::string id = "1 0 0 0 0 1 0 0 0 0 1 0\n";
  CHECK_THROWS_WITH_AS(parse_kitti_poses(id + "1 0 0 0 0 1 0 0 0 0 1\n", "00.txt"),
                       doctest::Contains("00.txt: line 2: expected 12 numbers (a 3x4 row-major pose"), DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_poses(id + id + "1 0 0 0 0 1 0 0 0 0 1 inf\n", "00.txt"),
                       "00.txt: line 3, field 12: expected a finite number, found \"inf\"", DataError);
  CHECK_THROWS_WITH_AS(parse_kitti_poses("2 0 0 0 0 1 0 0 0 0 1 0\n", "00.txt"),
                       doctest::Contains("00.txt: line 1: expected a rotation in columns 1-3, 5-7, 9-11"), DataError);
  CHECK_THROWS_AS(read_kitti_poses("/nonexistent/poses/00.txt"), DataError);

  TempDir tmp;
  const std::vector<Pose> poses = fusion::test::synthetic_poses(20);
  write_kitti_poses(tmp / "p.txt", poses);
  const std::vector<Pose> back = read_kitti_poses(tmp / "p.txt");
  REQUIRE(back.size() == poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i)
    for (std::size_t k = 0; k < 12; ++k) CHECK(back[i].m[k] == doctest::Approx(poses[i].m[k]).epsilon(1e-9));
  CHECK_THROWS_AS(write_kitti_poses(tmp / "no/such/dir/p.txt", poses), DataError);
}

TEST_CASE("data/files: velodyne .bin scans") {
  TempDir tmp;
  const std::vector<float> pts = {1, 2, 3, 0.5f, -4, 5, -6, 0.25f};
  fusion::test::write_floats(tmp / "000000.bin", pts);
  const PointCloud c = read_velodyne_bin(tmp / "000000.bin");
  CHECK(c.count() == 2);
  CHECK(c.xyzr == pts);
  fusion::test::write_file(tmp / "empty.bin", "", 0);
  CHECK(read_velodyne_bin(tmp / "empty.bin").count() == 0);
  std::vector<std::uint8_t> bytes(16 * 3 + 9, 0);
  CHECK_THROWS_WITH_AS(parse_velodyne_bin(bytes, "x.bin"),
                       "x.bin: byte 48: expected a size that is a multiple of 16 bytes (points of 4 float32: x, y, z, "
                       "reflectance), found 57 bytes: 3 points and 9 trailing bytes",
                       DataError);
  CHECK_THROWS_WITH_AS(read_velodyne_bin(tmp / "none.bin"), doctest::Contains("none.bin: file: expected an existing file, found no such file"),
                       DataError);
}
