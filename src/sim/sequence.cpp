// Sequence writer (include/fusion/sim/sequence.hpp): trajectory, world, sensors, then frames in
// parallel. Each frame's files are written to a temporary name and renamed, so an interrupted run
// never leaves a truncated frame behind. Errors inside the parallel loop stop the remaining frames
// and are rethrown once, naming the frame.
#include "fusion/sim/sequence.hpp"

#include <omp.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "fusion/odometer/area_resize.hpp"
#include "fusion/sim/png.hpp"
#include "fusion/sim/sensors.hpp"
#include "fusion/sim/trajectory.hpp"

namespace fusion::sim {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

void write_file(const fs::path& path, const void* data, std::size_t size) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(tmp.string() + ": cannot create the file");
    out.write(static_cast<const char*>(data), std::streamsize(size));
    if (!out) throw std::runtime_error(tmp.string() + ": write failed (disk full?)");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw std::runtime_error(path.string() + ": cannot rename from .tmp: " + ec.message());
}

std::string frame_name(std::size_t i) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06zu", i);
  return buf;
}

// A one-line progress bar on stderr: redrawn in place on a terminal, every 10 % otherwise.
class ProgressBar {
 public:
  ProgressBar(std::size_t total, bool enabled, int threads)
      : total_(total), enabled_(enabled && total > 0), tty_(isatty(2) != 0), threads_(threads), start_(Clock::now()) {}
  void update(std::size_t done) {
    if (!enabled_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = Clock::now();
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const int decile = int(10 * done / total_);
    if (tty_) {
      if (done != total_ && std::chrono::duration<double>(now - last_).count() < 0.2) return;
    } else if (decile == last_decile_ && done != total_) {
      return;
    }
    last_ = now;
    last_decile_ = decile;
    const double fps = elapsed > 0 ? double(done) / elapsed : 0.0;
    const double eta = fps > 0 ? double(total_ - done) / fps : 0.0;
    const int width = 30, filled = int(width * done / total_);
    std::string bar(std::size_t(filled), '#');
    bar.append(std::size_t(width - filled), '.');
    std::fprintf(stderr, "%s  sim [%s] %zu/%zu frames  %.2f frames/s (%d threads)  ETA %d:%02d   %s", tty_ ? "\r" : "",
                 bar.c_str(), done, total_, fps, threads_, int(eta) / 60, int(eta) % 60, tty_ ? "" : "\n");
    if (tty_ && done == total_) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  std::size_t total_;
  bool enabled_, tty_;
  int threads_;
  Clock::time_point start_, last_{};
  int last_decile_ = -1;
  std::mutex mutex_;
};

}  // namespace

std::string sequence_name(int sequence) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%02d", sequence);
  return buf;
}

const char* camera_output_name(CameraOutput c) {
  switch (c) {
    case CameraOutput::full: return "full";
    case CameraOutput::network: return "network";
    case CameraOutput::none: return "none";
  }
  return "?";
}

CameraOutput parse_camera_output(const std::string& name) {
  for (CameraOutput c : {CameraOutput::full, CameraOutput::network, CameraOutput::none})
    if (name == camera_output_name(c)) return c;
  throw std::invalid_argument("--camera: expected full, network or none, found '" + name + "'");
}

void validate_options(const SimOptions& o) {
  auto bad = [](const std::string& what) { throw std::invalid_argument(what); };
  if (o.out_dir.empty()) bad("--out: an output directory is required");
  if (o.sequence < 0 || o.sequence > 99) bad("--sequence: expected 0..99, got " + std::to_string(o.sequence));
  if (o.poses_file.empty() && o.frames == 0) bad("give --frames N (procedural trajectory) or --poses FILE");
  if (!o.poses_file.empty() && o.frames != 0) bad("--frames and --poses are exclusive: the poses file sets the frame count");
  if (!o.poses_file.empty() && o.drive != DriveStyle::mixed)
    bad("--drive " + std::string(drive_style_name(o.drive)) + ": applies to a procedural trajectory (--frames), not to --poses");
  if (o.frames > 100000) bad("--frames: at most 100000, got " + std::to_string(o.frames));
  if (o.rings < 1 || o.rings > 64) bad("--rings: expected 1..64, got " + std::to_string(o.rings));
  if (o.layer_neighbours_only && o.rings < 3)
    bad("--layer-neighbours-only: expected --rings of at least 3 (the layer and a ring on each side), got " + std::to_string(o.rings));
  if (o.threads < 1 || o.threads > 256) bad("--threads: expected 1..256, got " + std::to_string(o.threads));
  if (o.png_level < 0 || o.png_level > 9) bad("--png-level: expected 0..9, got " + std::to_string(o.png_level));
  if (!(o.noise >= 0.0 && o.noise <= 10.0)) bad("--noise: expected 0..10 (8-bit levels), got " + std::to_string(o.noise));
  if (o.image_downscale < 1 || o.image_downscale > 64) bad("image downscale: expected 1..64");
  if (o.laser_columns < 16 || o.laser_columns > 20000) bad("laser columns: expected 16..20000");
}

SimReport generate_sequence(const SimOptions& o, const std::function<void(const std::string&)>& log) {
  validate_options(o);
  SimReport rep;
  rep.threads = o.threads;
  const auto t0 = Clock::now();
  const Trajectory traj = o.poses_file.empty() ? procedural_trajectory(o.frames, o.seed, o.drive) : load_kitti_poses(o.poses_file);
  rep.frames_total = traj.size();
  rep.rebased = traj.rebased;
  if (o.first >= traj.size())
    throw std::invalid_argument("--first: " + std::to_string(o.first) + " is past the last frame (" + std::to_string(traj.size() - 1) + ")");
  const std::size_t end = o.count == 0 ? traj.size() : o.first + o.count;
  if (end > traj.size())
    throw std::invalid_argument("--first " + std::to_string(o.first) + " --count " + std::to_string(o.count) + ": past the last frame (" +
                                std::to_string(traj.size() - 1) + ")");
  for (std::size_t i = 1; i < traj.size(); ++i) rep.trajectory_length_m += (traj.poses[i].translation() - traj.poses[i - 1].translation()).norm();

  const World world = World::around(traj, o.seed);
  rep.world = world.stats();
  rep.world_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  if (log) {
    const WorldStats& s = world.stats();
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "world: %.0f m of road (urban %.0f, suburban %.0f, rural %.0f, highway %.0f), %zu primitives "
                  "(%zu buildings, %zu trees, %zu poles, %zu cars, %zu curbs, %zu rail sections), %zu road segments, "
                  "grid %zu x %zu cells, built in %.2f s",
                  s.road_length[0] + s.road_length[1] + s.road_length[2] + s.road_length[3], s.road_length[0], s.road_length[1],
                  s.road_length[2], s.road_length[3], s.primitives, s.buildings, s.trees, s.poles, s.cars, s.curbs, s.rails,
                  s.road_segments, s.cells_x, s.cells_y, rep.world_seconds);
    log(buf);
  }

  const Calibration calib = Calibration::kitti_like();
  CameraModel camera = CameraModel::kitti(calib);
  if (o.image_downscale > 1) camera = camera.downscaled(o.image_downscale);
  camera.noise_sigma = o.noise;
  LaserModel laser = LaserModel::hdl64e_like(o.rings, o.laser_columns);
  if (o.layer_neighbours_only) laser.keep_layer_neighbours();
  laser.firing_jitter = o.firing_jitter;
  laser.mark_ground = o.mark_ground;
  const bool with_camera = o.camera != CameraOutput::none;
  const bool network_size = o.camera == CameraOutput::network;

  const fs::path seq_dir = fs::path(o.out_dir) / "sequences" / sequence_name(o.sequence);
  const fs::path poses_dir = fs::path(o.out_dir) / "poses";
  std::error_code ec;
  std::vector<fs::path> dirs{seq_dir / "velodyne", poses_dir};
  if (with_camera) dirs.push_back(seq_dir / "image_2");
  for (const fs::path& d : dirs) {
    fs::create_directories(d, ec);
    if (ec) throw std::runtime_error(d.string() + ": cannot create the directory: " + ec.message());
  }
  rep.sequence_dir = seq_dir.string();
  rep.poses_path = (poses_dir / (sequence_name(o.sequence) + ".txt")).string();
  {
    const std::string calib_text = calib.format();
    std::string times;
    char buf[32];
    for (std::size_t i = 0; i < traj.size(); ++i) {
      std::snprintf(buf, sizeof buf, "%e\n", double(i) * kFramePeriod);
      times += buf;
    }
    const std::string poses = format_kitti_poses(traj);
    write_file(seq_dir / "calib.txt", calib_text.data(), calib_text.size());
    write_file(seq_dir / "times.txt", times.data(), times.size());
    write_file(rep.poses_path, poses.data(), poses.size());
    rep.text_bytes = calib_text.size() + times.size() + poses.size();
  }

  const std::size_t todo = end - o.first;
  ProgressBar progress(todo, o.progress, o.threads);
  std::atomic<std::size_t> done{0};
  std::atomic<std::uint64_t> velodyne_bytes{0}, image_bytes{0}, points{0};
  std::atomic<std::uint64_t> us_camera{0}, us_laser{0}, us_png{0}, us_write{0};
  auto micros = [](Clock::time_point a, Clock::time_point b) {
    return std::uint64_t(std::chrono::duration_cast<std::chrono::microseconds>(b - a).count());
  };
  std::atomic<bool> failed{false};
  std::string error;
  std::mutex error_mutex;
  const auto t1 = Clock::now();
#pragma omp parallel num_threads(o.threads)
  {
    std::vector<std::uint8_t> rgb(with_camera ? std::size_t(camera.width) * std::size_t(camera.height) * 3 : 0);
    // network: the full frame box-filtered to the CNN-Cam input in memory, exactly what `fusion prep`
    // makes of the full-size PNG (the same AreaResizer; tests/sim/test_sim_sequence.cpp checks it).
    std::vector<std::uint8_t> small(network_size ? kCameraInputWidth * kCameraInputHeight * 3 : 0);
    std::unique_ptr<AreaResizer> resizer;
    if (network_size) resizer = std::make_unique<AreaResizer>(std::size_t(camera.width), std::size_t(camera.height));
#pragma omp for schedule(dynamic, 1)
    for (long fi = long(o.first); fi < long(end); ++fi) {
      if (failed.load()) continue;
      const auto i = std::size_t(fi);
      try {
        const auto a = Clock::now();
        std::vector<std::uint8_t> png;
        if (with_camera) render_image(world, traj, i, calib, camera, o.seed, rgb.data());
        const auto b = Clock::now();
        if (network_size) {
          if (!resizer->resize(rgb.data(), std::size_t(camera.width) * 3, small))
            throw std::logic_error("network-size camera: the resizer refused the frame");
          png = encode_png_rgb(small.data(), int(kCameraInputWidth), int(kCameraInputHeight), o.png_level);
        } else if (with_camera) {
          png = encode_png_rgb(rgb.data(), camera.width, camera.height, o.png_level);
        }
        const auto c = Clock::now();
        const std::vector<LaserPoint> scan = simulate_scan(world, traj, i, calib, laser, o.seed);
        const auto d = Clock::now();
        static_assert(sizeof(LaserPoint) == 16, "KITTI .bin: 4 float32 per point");
        if (with_camera) write_file(seq_dir / "image_2" / (frame_name(i) + ".png"), png.data(), png.size());
        write_file(seq_dir / "velodyne" / (frame_name(i) + ".bin"), scan.data(), scan.size() * sizeof(LaserPoint));
        const auto e = Clock::now();
        us_camera += micros(a, b), us_png += micros(b, c), us_laser += micros(c, d), us_write += micros(d, e);
        image_bytes += png.size();
        velodyne_bytes += scan.size() * sizeof(LaserPoint);
        points += scan.size();
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!failed.exchange(true)) error = "frame " + std::to_string(i) + ": " + e.what();
      }
      progress.update(++done);
    }
  }
  if (failed.load()) throw std::runtime_error(error);
  rep.frames_written = todo;
  rep.render_seconds = std::chrono::duration<double>(Clock::now() - t1).count();
  rep.frames_per_second = rep.render_seconds > 0 ? double(todo) / rep.render_seconds : 0.0;
  rep.velodyne_bytes = velodyne_bytes.load();
  rep.image_bytes = image_bytes.load();
  rep.points = points.load();
  rep.camera_cpu_s = double(us_camera.load()) * 1e-6;
  rep.laser_cpu_s = double(us_laser.load()) * 1e-6;
  rep.png_cpu_s = double(us_png.load()) * 1e-6;
  rep.write_cpu_s = double(us_write.load()) * 1e-6;
  return rep;
}

}  // namespace fusion::sim
