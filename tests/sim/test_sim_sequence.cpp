// `fusion sim` end to end at reduced size (1/8 image, 16 lasers x 400 shots): the KITTI layout,
// byte-identical output for 1 and 2 threads and for a partial (--first/--count) run, poses equal
// to the requested trajectory, a realistic procedural drive, clear errors on bad arguments, and the
// layer's three rings alone (--layer-neighbours-only) as the full layout has them.
#include <doctest/doctest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fusion/odometer/area_resize.hpp"
#include "fusion/odometer/laser_scan.hpp"
#include "fusion/data/camera_image.hpp"
#include "fusion/sim/png.hpp"
#include "fusion/sim/sequence.hpp"
#include "fusion/sim/trajectory.hpp"

using namespace fusion::sim;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag)
      : path(fs::temp_directory_path() / ("fusion_sim_test_" + tag + "_" + std::to_string(getpid()))) {
    fs::remove_all(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

SimOptions small_options(const fs::path& out) {
  SimOptions o;
  o.out_dir = out.string();
  o.sequence = 3;
  o.seed = 11;
  o.frames = 6;
  o.rings = 16;
  o.threads = 1;
  o.progress = false;
  o.image_downscale = 8;
  o.laser_columns = 400;
  o.png_level = 1;
  return o;
}

std::string error_of(const SimOptions& o) {
  try {
    generate_sequence(o);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("sim: sequences have the KITTI layout and the same bytes for 1 and 2 threads") {
  TempDir a("a"), b("b"), c("c"), d("d");
  SimOptions o = small_options(a.path);
  const SimReport ra = generate_sequence(o);
  CHECK(ra.frames_total == 6);
  CHECK(ra.frames_written == 6);
  o.out_dir = b.path.string();
  o.threads = 2;
  generate_sequence(o);

  const fs::path seq = a.path / "sequences" / "03";
  for (int i = 0; i < 6; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "%06d", i);
    const fs::path bin = seq / "velodyne" / (std::string(name) + ".bin"), png = seq / "image_2" / (std::string(name) + ".png");
    REQUIRE(fs::exists(bin));
    REQUIRE(fs::exists(png));
    CHECK(fs::file_size(bin) % 16 == 0);
    CHECK(fs::file_size(bin) > 16 * 1000);
    const RgbImage img = read_png_rgb(png.string());
    CHECK(img.width == 155);
    CHECK(img.height == 47);
    CHECK(slurp(bin) == slurp(b.path / "sequences" / "03" / "velodyne" / (std::string(name) + ".bin")));
    CHECK(slurp(png) == slurp(b.path / "sequences" / "03" / "image_2" / (std::string(name) + ".png")));
  }
  CHECK_FALSE(fs::exists(seq / "velodyne" / "000006.bin"));
  const std::string times = slurp(seq / "times.txt");
  CHECK(times.substr(0, 26) == "0.000000e+00\n1.000000e-01\n");
  CHECK(std::count(times.begin(), times.end(), '\n') == 6);
  const std::string calib = slurp(seq / "calib.txt");
  CHECK(calib.rfind("P0: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 ", 0) == 0);
  for (const char* key : {"\nP1: ", "\nP2: ", "\nP3: ", "\nTr: "}) CHECK(calib.find(key) != std::string::npos);
  CHECK(std::count(calib.begin(), calib.end(), '\n') == 5);
  const Trajectory poses = load_kitti_poses((a.path / "poses" / "03.txt").string());
  CHECK(poses.size() == 6);
  CHECK((poses.poses[0].matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff() < 1e-6);
  CHECK(slurp(a.path / "poses" / "03.txt") == format_kitti_poses(procedural_trajectory(6, 11)));

  // A partial run writes exactly the same frames and the same text files.
  o.out_dir = c.path.string();
  o.first = 2;
  o.count = 2;
  const SimReport rc = generate_sequence(o);
  CHECK(rc.frames_written == 2);
  const fs::path seq_c = c.path / "sequences" / "03";
  CHECK_FALSE(fs::exists(seq_c / "velodyne" / "000001.bin"));
  CHECK_FALSE(fs::exists(seq_c / "velodyne" / "000004.bin"));
  CHECK(slurp(seq_c / "velodyne" / "000003.bin") == slurp(seq / "velodyne" / "000003.bin"));
  CHECK(slurp(seq_c / "image_2" / "000002.png") == slurp(seq / "image_2" / "000002.png"));
  CHECK(slurp(seq_c / "times.txt") == times);
  CHECK(slurp(c.path / "poses" / "03.txt") == slurp(a.path / "poses" / "03.txt"));

  // Another seed, another world.
  o.out_dir = d.path.string();
  o.first = 0;
  o.count = 1;
  o.seed = 12;
  generate_sequence(o);
  CHECK(slurp(d.path / "sequences" / "03" / "velodyne" / "000000.bin") != slurp(seq / "velodyne" / "000000.bin"));
}

TEST_CASE("sim: the written poses are the requested trajectory") {
  TempDir dir("poses");
  fs::create_directories(dir.path);
  // A drive over a crest with a left bend, pitching and rolling: camera 0 poses, KITTI convention.
  Trajectory req;
  for (int i = 0; i < 8; ++i) {
    const double yaw = 0.02 * i, pitch = 0.01 * std::sin(i * 0.5), roll = 0.005 * i;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
                  Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.3 * i * i * 0.02, -0.05 * i, 1.2 * i);
    req.poses.push_back(T);
  }
  req.poses[0] = Eigen::Isometry3d::Identity();
  const std::string text = format_kitti_poses(req);
  {
    std::ofstream(dir.path / "in.txt") << text;
  }
  SimOptions o = small_options(dir.path / "out");
  o.frames = 0;
  o.poses_file = (dir.path / "in.txt").string();
  o.count = 1;
  const SimReport r = generate_sequence(o);
  CHECK(r.frames_total == 8);
  CHECK_FALSE(r.rebased);
  CHECK(slurp(dir.path / "out" / "poses" / "03.txt") == text);
  const Trajectory back = load_kitti_poses((dir.path / "out" / "poses" / "03.txt").string());
  for (std::size_t i = 0; i < req.size(); ++i) CHECK((back.poses[i].matrix() - req.poses[i].matrix()).cwiseAbs().maxCoeff() < 1e-6);

  // A file whose first pose is not the identity is re-expressed relative to it.
  Trajectory moved;
  Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
  M.translation() = Eigen::Vector3d(5, 0, 100);
  for (const auto& p : req.poses) moved.poses.push_back(M * p);
  {
    std::ofstream(dir.path / "moved.txt") << format_kitti_poses(moved);
  }
  const Trajectory rebased = load_kitti_poses((dir.path / "moved.txt").string());
  CHECK(rebased.rebased);
  for (std::size_t i = 0; i < req.size(); ++i) CHECK((rebased.poses[i].matrix() - req.poses[i].matrix()).cwiseAbs().maxCoeff() < 1e-5);
}

TEST_CASE("sim: the procedural drive is deterministic and realistic") {
  const Trajectory t = procedural_trajectory(3000, 3);
  CHECK(format_kitti_poses(t) == format_kitti_poses(procedural_trajectory(3000, 3)));
  CHECK(format_kitti_poses(t) != format_kitti_poses(procedural_trajectory(3000, 4)));
  CHECK((t.poses[0].matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff() < 1e-6);
  double turned = 0, length = 0, max_dtheta = 0, max_speed = 0, max_acc = 0;
  int stopped = 0;
  double prev_v = -1;
  for (std::size_t i = 1; i < t.size(); ++i) {
    const FrameMotion m = frame_motion(t.poses[i - 1], t.poses[i]);
    const double v = m.delta_d / kFramePeriod;
    turned += std::abs(m.delta_theta);
    length += m.delta_d;
    max_dtheta = std::max(max_dtheta, std::abs(m.delta_theta));
    max_speed = std::max(max_speed, v);
    if (prev_v >= 0) max_acc = std::max(max_acc, std::abs(v - prev_v) / kFramePeriod);
    prev_v = v;
    stopped += v < 0.05;
  }
  CHECK(max_speed <= kMaxProceduralSpeed + 0.01);
  CHECK(max_speed > 10.0);
  CHECK(max_dtheta < 5.6 * 3.14159265358979 / 180);  // within the rotation bins (KITTI's largest is 4.78°)
  CHECK(max_acc < 4.5);
  CHECK(turned > 3.14159265358979);  // at least a couple of turns
  CHECK(length > 1000.0);
  CHECK(stopped > 10);  // it stops sometimes
}

TEST_CASE("sim: bad arguments are rejected with clear errors") {
  TempDir dir("bad");
  SimOptions o = small_options(dir.path);
  auto with = [&](auto change) {
    SimOptions x = o;
    change(x);
    return error_of(x);
  };
  CHECK(with([](SimOptions& x) { x.frames = 0; }).find("--frames") != std::string::npos);
  CHECK(with([](SimOptions& x) { x.poses_file = "p.txt"; }).find("exclusive") != std::string::npos);
  CHECK(with([](SimOptions& x) { x.rings = 0; }).find("--rings") != std::string::npos);
  CHECK(with([](SimOptions& x) { x.rings = 65; }).find("--rings") != std::string::npos);
  CHECK(with([](SimOptions& x) { x.threads = 0; }).find("--threads") != std::string::npos);
  CHECK(with([](SimOptions& x) { x.png_level = 10; }).find("--png-level") != std::string::npos);
  CHECK(with([](SimOptions& x) { x.noise = -1; }).find("--noise") != std::string::npos);
  CHECK(with([](SimOptions& x) { x.sequence = 100; }).find("--sequence") != std::string::npos);
  CHECK(with([](SimOptions& x) { x.out_dir.clear(); }).find("--out") != std::string::npos);
  CHECK(with([](SimOptions& x) { x.first = 6; }).find("--first") != std::string::npos);
  CHECK(with([](SimOptions& x) { x.first = 4, x.count = 3; }).find("past the last frame") != std::string::npos);
  const std::string missing = (dir.path / "nope.txt").string();
  CHECK(with([&](SimOptions& x) { x.frames = 0, x.poses_file = missing; }).find(missing) != std::string::npos);
  CHECK(with([&](SimOptions& x) { x.frames = 0, x.poses_file = missing, x.drive = DriveStyle::turns; }) ==
        "--drive turns: applies to a procedural trajectory (--frames), not to --poses");
  fs::create_directories(dir.path);
  {
    std::ofstream(dir.path / "short.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n";
    std::ofstream(dir.path / "word.txt") << "1 0 0 0 0 1 0 0 0 0 1 zero\n";
    std::ofstream(dir.path / "shear.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n1 0.5 0 0 0 1 0 0 0 0 1 1\n";
  }
  const std::string e1 = with([&](SimOptions& x) { x.frames = 0, x.poses_file = (dir.path / "short.txt").string(); });
  CHECK(e1.find("short.txt:2:") != std::string::npos);
  CHECK(e1.find("expected 12 numbers") != std::string::npos);
  CHECK(e1.find("found 11") != std::string::npos);
  CHECK(with([&](SimOptions& x) { x.frames = 0, x.poses_file = (dir.path / "word.txt").string(); }).find("word.txt:1: expected a number") !=
        std::string::npos);
  CHECK(with([&](SimOptions& x) { x.frames = 0, x.poses_file = (dir.path / "shear.txt").string(); }).find("not a rotation") !=
        std::string::npos);
  // An output path that cannot be a directory.
  { std::ofstream(dir.path / "file") << "x"; }
  CHECK(with([&](SimOptions& x) { x.out_dir = (dir.path / "file").string(); }).find("cannot create") != std::string::npos);
}

TEST_CASE("sim: --camera network writes what fusion prep makes of the full frame; --camera none the laser alone") {
  TempDir full("cam_full"), net("cam_net"), none("cam_none");
  SimOptions o = small_options(full.path);
  o.frames = 3;
  generate_sequence(o);
  o.out_dir = net.path.string();
  o.camera = CameraOutput::network;
  generate_sequence(o);
  o.out_dir = none.path.string();
  o.camera = CameraOutput::none;
  generate_sequence(o);
  for (const char* name : {"000000", "000001", "000002"}) {
    const fs::path rel_png = fs::path("sequences") / "03" / "image_2" / (std::string(name) + ".png");
    const fs::path rel_bin = fs::path("sequences") / "03" / "velodyne" / (std::string(name) + ".bin");
    const fusion::RgbImage resized = fusion::area_resize(fusion::read_png((full.path / rel_png).string()));
    const fusion::RgbImage small = fusion::read_png((net.path / rel_png).string());
    REQUIRE(small.width == fusion::kCameraInputWidth);
    REQUIRE(small.height == fusion::kCameraInputHeight);
    CHECK(small.pixels == resized.pixels);  // byte for byte
    CHECK(slurp(net.path / rel_bin) == slurp(full.path / rel_bin));
    CHECK(slurp(none.path / rel_bin) == slurp(full.path / rel_bin));
  }
  CHECK_FALSE(fs::exists(none.path / "sequences" / "03" / "image_2"));
  CHECK(parse_camera_output("network") == CameraOutput::network);
  CHECK_THROWS_WITH_AS(parse_camera_output("half"), "--camera: expected full, network or none, found 'half'",
                       std::invalid_argument);
}

TEST_CASE("sim: --layer-neighbours-only writes the layer and its two neighbours as the full ring layout has them") {
  TempDir all("rings_all"), three("rings_three");
  SimOptions o = small_options(all.path);
  o.frames = 3;
  o.camera = CameraOutput::none;
  o.laser_columns = 2000;  // the pre-processing's bins: what its ring and terrain tests read
  generate_sequence(o);
  o.out_dir = three.path.string();
  o.layer_neighbours_only = true;
  generate_sequence(o);
  auto read_bin = [](const fs::path& p) {
    const std::string bytes = slurp(p);
    std::vector<float> v(bytes.size() / sizeof(float));
    std::memcpy(v.data(), bytes.data(), v.size() * sizeof(float));
    return v;
  };
  for (const char* name : {"000000", "000001", "000002"}) {
    const fs::path rel = fs::path("sequences") / "03" / "velodyne" / (std::string(name) + ".bin");
    const std::vector<float> a = read_bin(all.path / rel), b = read_bin(three.path / rel);
    const fusion::LaserVector va = fusion::preprocess_scan(a), vb = fusion::preprocess_scan(b);
    REQUIRE(va.stats.rings.size() == 16);
    REQUIRE(vb.stats.rings.size() == 3);
    CHECK(vb.stats.layer == 1);  // the middle one
    CHECK(va.ranges == vb.ranges);
    CHECK(va.terrain_free == vb.terrain_free);
    CHECK(va.stats.terrain_points == vb.stats.terrain_points);
    // Every point of the three rings is one of the full layout's, in the same order.
    const std::size_t first = [&] {
      const auto it = std::search(a.begin(), a.end(), b.begin(), b.begin() + 4);
      return std::size_t(it - a.begin());
    }();
    REQUIRE(first < a.size());
    CHECK(std::equal(b.begin(), b.end(), a.begin() + long(first)));
  }
  o.rings = 2;
  CHECK(error_of(o).find("--layer-neighbours-only: expected --rings of at least 3") != std::string::npos);
  o.rings = 1;
  CHECK(error_of(o).find("--layer-neighbours-only") != std::string::npos);
}
