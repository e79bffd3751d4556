// Helpers of the data-library tests: a temporary folder removed at the end of the test, file
// writers, PNG fixtures written through OpenCV, a synthetic laser-by-laser Velodyne scan, and a small
// synthetic KITTI odometry sequence (velodyne/, image_2/, times.txt, calib.txt, poses/NN.txt).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fusion/odometer/pose.hpp"
#include "fusion/data/pose_file.hpp"

namespace fusion::test {

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "fusion-data-test-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string operator/(const std::string& rel) const { return (path_ / rel).string(); }

 private:
  std::filesystem::path path_;
};

inline void write_file(const std::string& path, const void* data, std::size_t bytes) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
}
inline void write_text(const std::string& path, const std::string& text) { write_file(path, text.data(), text.size()); }
inline void write_floats(const std::string& path, const std::vector<float>& v) { write_file(path, v.data(), v.size() * 4); }

inline std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A PNG of the given OpenCV matrix (BGR order for 3 channels, as OpenCV stores them).
inline std::vector<std::uint8_t> encode_png(const cv::Mat& m) {
  std::vector<std::uint8_t> bytes;
  cv::imencode(".png", m, bytes);
  return bytes;
}
inline void write_png(const std::string& path, const cv::Mat& m) {
  const auto bytes = encode_png(m);
  write_file(path, bytes.data(), bytes.size());
}

// A scan stored laser by laser: ring r at elevation elevations[r], each ring sweeping azimuth once
// from start_deg in `direction` (+1: atan2 increasing), `per_ring` azimuth steps, each point dropped
// with probability `missing`; ranges uniform in [2, 60) m; reflectance 0.5. [N][4] floats.
struct ScanSpec {
  std::vector<double> elevations_deg = {-8, -6, -4, -2, -0.5, 1.5, 3.5};
  std::size_t per_ring = 2000;
  int direction = 1;
  double start_deg = -180.0;  // each ring's first azimuth
  double sweep_deg = 360.0;   // how far each ring turns (a little more: it overshoots the seam)
  double missing = 0.0;
  std::uint32_t seed = 1;
};
// `ring_of` (optional) receives each point's ring, by construction.
inline std::vector<float> synthetic_scan(const ScanSpec& s, std::vector<int>* ring_of = nullptr) {
  std::mt19937 rng(s.seed);
  std::uniform_real_distribution<double> range(2.0, 60.0), unit(0.0, 1.0);
  const double pi = 3.14159265358979323846;
  std::vector<float> pts;
  for (std::size_t ring = 0; ring < s.elevations_deg.size(); ++ring)
    for (std::size_t k = 0; k < s.per_ring; ++k) {
      const double e = s.elevations_deg[ring];
      const double r = range(rng);
      if (unit(rng) < s.missing) continue;
      const double az = (s.start_deg + s.direction * (double(k) + 0.5) * s.sweep_deg / double(s.per_ring)) * pi / 180.0;
      pts.push_back(static_cast<float>(r * std::cos(az)));
      pts.push_back(static_cast<float>(r * std::sin(az)));
      pts.push_back(static_cast<float>(r * std::tan(e * pi / 180.0)));
      pts.push_back(0.5f);
      if (ring_of) ring_of->push_back(static_cast<int>(ring));
    }
  return pts;
}

// A smooth planar-ish trajectory of n poses (camera 0 frame: x right, y down, z forward).
inline std::vector<Pose> synthetic_poses(std::size_t n) {
  std::vector<Pose> poses;
  double theta = 0, x = 0, z = 0;
  for (std::size_t i = 0; i < n; ++i) {
    poses.push_back(planar_pose(theta, x, 0.0, z));
    const double d = 0.8 + 0.1 * double(i % 3), dth = 0.01 * double(int(i % 5) - 2);
    x += d * std::sin(theta + dth / 2);
    z += d * std::cos(theta + dth / 2);
    theta += dth;
  }
  return poses;
}

inline const char* kCalibText =
    "P0: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 0.000000000000e+00 0.000000000000e+00 "
    "7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 0.000000000000e+00 0.000000000000e+00 "
    "1.000000000000e+00 0.000000000000e+00\n"
    "P1: 7.188560000000e+02 0 6.071928000000e+02 -3.861448000000e+02 0 7.188560000000e+02 1.852157000000e+02 0 0 0 1 0\n"
    "P2: 7.188560000000e+02 0 6.071928000000e+02 4.538225000000e+01 0 7.188560000000e+02 1.852157000000e+02 "
    "-1.130887000000e-01 0 0 1 3.779761000000e-03\n"
    "P3: 7.188560000000e+02 0 6.071928000000e+02 -3.372877000000e+02 0 7.188560000000e+02 1.852157000000e+02 "
    "2.369057000000e+00 0 0 1 4.915215000000e-03\n"
    "Tr: 4.276802385584e-04 -9.999672484946e-01 -8.084491683471e-03 -1.198459927713e-02 -7.210626507497e-03 "
    "8.081198471645e-03 -9.999413164504e-01 -5.403984729748e-02 9.999738645903e-01 4.859485810390e-04 "
    "-7.206933692422e-03 -2.921968648686e-01\n";

// <root>/sequences/<name>/{velodyne,image_2,times.txt,calib.txt} and <root>/poses/<name>.txt, n frames;
// images w x h BGR with a per-frame pattern; scans from synthetic_scan with seed = frame + 1.
struct SequenceSpec {
  std::size_t frames = 4;
  std::size_t width = 120, height = 40;
  bool images = true, scans = true, poses = true, calib = true;
  std::string name = "07";
};
inline std::string make_odometry_sequence(const TempDir& dir, const SequenceSpec& s) {
  const std::string seq = dir / ("sequences/" + s.name);
  std::filesystem::create_directories(seq);
  std::string times;
  for (std::size_t i = 0; i < s.frames; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06zu", i);
    if (s.scans) {
      ScanSpec ss;
      ss.seed = static_cast<std::uint32_t>(i + 1);
      ss.per_ring = 900;
      ss.missing = 0.1;
      write_floats(seq + "/velodyne/" + name + ".bin", synthetic_scan(ss));
    }
    if (s.images) {
      cv::Mat m(static_cast<int>(s.height), static_cast<int>(s.width), CV_8UC3);
      for (int y = 0; y < m.rows; ++y)
        for (int x = 0; x < m.cols; ++x)
          m.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<std::uint8_t>((x * 7 + i * 13) & 255),
                                            static_cast<std::uint8_t>((y * 11 + x) & 255),
                                            static_cast<std::uint8_t>((x * y + i) & 255));
      write_png(seq + "/image_2/" + name + ".png", m);
    }
    char t[32];
    std::snprintf(t, sizeof t, "%.6e\n", 0.1 * double(i));
    times += t;
  }
  write_text(seq + "/times.txt", times);
  if (s.calib) write_text(seq + "/calib.txt", kCalibText);
  if (s.poses) {
    std::filesystem::create_directories(dir.path() / "poses");
    write_kitti_poses(dir / ("poses/" + s.name + ".txt"), synthetic_poses(s.frames));
  }
  return seq;
}

}  // namespace fusion::test
