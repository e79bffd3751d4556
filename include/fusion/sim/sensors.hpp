// The simulated sensors, with KITTI's geometry (docs/spec.md §2):
//  - camera: 1241 x 376 colour pinhole with sequence 00's intrinsics (fx = fy = 718.856,
//    cx = 607.1928, cy = 185.2157), 1.65 m above the road; image_2 is rendered from camera 2,
//    6 cm left of camera 0 (P2 in calib.txt), like KITTI's left colour camera;
//  - laser: an HDL-64E-like spinning scanner 1.73 m above the road (8 cm above and 27 cm behind
//    camera 0, slightly tilted, `Tr` in calib.txt): 64 lasers from +2° to -24.8°, 2000 shots per
//    laser per revolution, per-laser elevation, azimuth and origin offsets, 2 cm range noise,
//    dropouts, 120 m range, rotating clockwise at 10 Hz and NOT motion-compensated (each point is
//    in the sensor frame of the instant it was measured; the sweep faces forward at the frame time).
//
// A scan is stored laser by laser (top laser first), each laser sweeping azimuth atan2(y, x) once
// upwards from -180° (behind the car, right side) to +180°, as in KITTI's .bin files:
//
//   laser 0 (+2.0°):   az -180 ... +180 | laser 1: az -180 ... +180 | ... | laser 63 (-24.8°) ...
//
// so the ring of a point is recoverable from the azimuth wrap-arounds in point order.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace fusion::sim {

class World;
struct Trajectory;

// Camera intrinsics and calibration in KITTI's calib.txt form.
struct Calibration {
  double fx = 718.856, fy = 718.856, cx = 607.1928, cy = 185.2157;
  std::array<Eigen::Matrix<double, 3, 4>, 4> P;  // P0..P3: K [I | t_k], t_k = -(camera k origin in camera 0)
  Eigen::Isometry3d velo_to_cam0;                // Tr: p_cam0 = Tr * p_velo
  Eigen::Vector3d cam2_in_cam0;                  // camera 2 origin in camera 0 coordinates

  static Calibration kitti_like();
  std::string format() const;  // calib.txt text ("P0: ..." .. "Tr: ...", 12 numbers each)
};

struct CameraModel {
  int width = 1241, height = 376;
  double fx = 718.856, fy = 718.856, cx = 607.1928, cy = 185.2157;
  double noise_sigma = 1.0;  // per-pixel sensor noise, 8-bit levels

  static CameraModel kitti(const Calibration& calib);
  // The same field of view at 1/k of the resolution (tests).
  CameraModel downscaled(int k) const;
};

struct LaserBeam {
  double elevation = 0;          // rad, of the beam direction
  double azimuth_offset = 0;     // rad, firing angle correction (beam az = encoder az + offset)
  double vertical_offset = 0;    // m, beam origin above the sensor origin (smears near points' elevation)
  double intensity_gain = 1;     // reflectance calibration of this laser
  double zero_intensity = 0.2;   // probability that a return reports reflectance 0
  std::uint32_t index = 0;       // laser number in the full 64-laser head, 0 = top
};

struct LaserModel {
  std::vector<LaserBeam> beams;   // the kept lasers in storage order (highest elevation first)
  std::size_t columns = 2000;     // shots per laser per revolution
  double max_range = 120.0, min_range = 0.9;
  double range_noise = 0.02;      // m, standard deviation
  double base_dropout = 0.005;    // probability of losing any return
  bool motion_distortion = true;  // points measured along the 0.1 s sweep, not compensated
  // The shots of one turn start at a random fraction of a column step, new every frame: a real
  // HDL-64E's firing azimuths drift from turn to turn, so which 0.1° bins are hit (and stay empty)
  // changes from scan to scan instead of being a fixed pattern.
  bool firing_jitter = true;
  // Diagnosis: returns from the ground (the height field, roads and terrain) report reflectance
  // 1.0, which no other return reaches (they stay within [0, 0.99]): the share of a layer that is
  // terrain can then be counted (experiments/terrain_share.py).
  bool mark_ground = false;

  // The 64-laser head (fixed calibration, like one physical sensor), keeping `rings` lasers:
  // evenly spaced in laser number and always including the laser nearest 0° elevation.
  static LaserModel hdl64e_like(std::size_t rings = 64, std::size_t columns = 2000);
  // Which of the 64 lasers `rings` keeps (ascending laser numbers).
  static std::vector<std::uint32_t> ring_subset(std::size_t rings, std::uint32_t zero_laser);
  // Keeps only the kept laser nearest 0° elevation and its neighbour on each side (the same beams,
  // so the same shots); throws std::invalid_argument when it has no neighbour on a side.
  void keep_layer_neighbours();
};

struct LaserPoint {
  float x, y, z, reflectance;  // velodyne frame, reflectance quantised to 0.01
};

// Renders camera 2's image for one frame as RGB bytes [height][width][3]. Optionally writes the
// ray depth (m along the ray, +inf for sky) per pixel into `depth` [height][width].
void render_image(const World& world, const Trajectory& trajectory, std::size_t frame, const Calibration& calib,
                  const CameraModel& camera, std::uint64_t seed, std::uint8_t* rgb, float* depth = nullptr);

// One revolution of the laser for a frame, in storage order (laser by laser, azimuth ascending).
// `ring_of`, when given, receives the storage ring index of every point.
std::vector<LaserPoint> simulate_scan(const World& world, const Trajectory& trajectory, std::size_t frame,
                                      const Calibration& calib, const LaserModel& laser, std::uint64_t seed,
                                      std::vector<std::uint16_t>* ring_of = nullptr);

}  // namespace fusion::sim
