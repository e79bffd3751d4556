// `fusion sim`: writes one synthetic sequence in the KITTI odometry layout,
//
//   OUT/sequences/NN/velodyne/000000.bin   N x 4 float32 (x, y, z, reflectance), laser by laser
//   OUT/sequences/NN/image_2/000000.png    1241 x 376 RGB (camera full), 416 x 128 (camera network:
//                                          the full frame area-resized in memory, the bytes `fusion prep`
//                                          would make of the full PNG), or absent (camera none)
//   OUT/sequences/NN/times.txt             seconds, 10 Hz
//   OUT/sequences/NN/calib.txt             P0..P3, Tr (velodyne -> camera 0)
//   OUT/poses/NN.txt                       3x4 camera-0 poses in the camera-0 frame of frame 0
//
// Deterministic: the bytes depend only on the seed and the arguments, not on the thread count, so
// a sequence may be written in pieces (--first/--count) by several runs. Frames run in parallel
// (OpenMP, one frame per thread); times.txt, calib.txt and the poses are always written whole.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "fusion/sim/trajectory.hpp"
#include "fusion/sim/world.hpp"

namespace fusion::sim {

// What `image_2` holds. Training data only needs the network's input: `network` renders the full
// frame, area-resizes it in memory (the pre-processor's resizer, docs/spec.md §4) and writes 416 x 128, so
// no full-size PNG is encoded, stored or decoded again; `none` writes the laser alone, far faster
// without a camera to render (docs/sim.md).
enum class CameraOutput { full, network, none };

struct SimOptions {
  std::string out_dir;
  int sequence = 0;          // 0..99, written as two digits
  std::uint64_t seed = 1;
  std::size_t frames = 0;    // procedural trajectory of this many frames (when poses_file is empty)
  DriveStyle drive = DriveStyle::mixed;  // what the procedural trajectory is made of
  std::string poses_file;    // or a KITTI poses file, used as the full 6-DoF ground truth
  std::size_t rings = 64;    // lasers kept (1..64), always including the one nearest 0°
  // Of those `rings`, simulate only the laser nearest 0° and the one on each side in elevation: the
  // three that the pre-processing's layer and terrain test read (laser_scan.hpp, steps 3-5), with
  // the same points as the full `rings` gives them (every shot's noise is hashed from its laser and
  // column), at a fraction of the cost. Needs `rings` >= 3.
  bool layer_neighbours_only = false;
  int threads = 2;
  std::size_t first = 0;     // first frame to render
  std::size_t count = 0;     // frames to render from `first`; 0 = to the end
  int png_level = 3;         // zlib level of the PNGs, 0..9
  double noise = 1.0;        // camera sensor noise, standard deviation in 8-bit levels (0..10)
  bool progress = true;      // progress bar on stderr
  CameraOutput camera = CameraOutput::full;
  bool firing_jitter = true;  // the laser's firing azimuths drift from turn to turn (a real HDL-64E)
  bool mark_ground = false;   // ground returns report reflectance 1.0 (LaserModel::mark_ground)
  // Reduced sensors, for tests: image resolution divided by this, shots per laser revolution.
  int image_downscale = 1;
  std::size_t laser_columns = 2000;
};

struct SimReport {
  std::string sequence_dir, poses_path;
  std::size_t frames_total = 0;     // frames in the trajectory
  std::size_t frames_written = 0;   // frames rendered by this run
  std::uint64_t velodyne_bytes = 0, image_bytes = 0, text_bytes = 0, points = 0;
  double trajectory_length_m = 0;
  double world_seconds = 0, render_seconds = 0, frames_per_second = 0;
  double camera_cpu_s = 0, laser_cpu_s = 0, png_cpu_s = 0, write_cpu_s = 0;  // summed over threads
  bool rebased = false;  // the poses file's first pose was not the identity
  WorldStats world;
  int threads = 1;
};

// Throws std::invalid_argument naming the option when one is out of range.
void validate_options(const SimOptions& options);

// Generates the sequence; `log` receives one-line messages (world summary) when set.
SimReport generate_sequence(const SimOptions& options, const std::function<void(const std::string&)>& log = {});

std::string sequence_name(int sequence);  // "07"

// "full" / "network" / "none" and back; parse throws std::invalid_argument naming the value.
const char* camera_output_name(CameraOutput c);
CameraOutput parse_camera_output(const std::string& name);

}  // namespace fusion::sim
