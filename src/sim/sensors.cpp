// Camera and laser simulation (include/fusion/sim/sensors.hpp).
//
// Camera: one ray per pixel through the pinhole, the nearest hit shaded lambertian under a sun
// (with a shadow ray) plus sky and ground ambient, a sky reflection on glass and paint, aerial haze
// with distance, mild vignetting, gamma 2.2 and per-pixel sensor noise (deterministic per pixel).
// Laser: one ray per shot from the beam's own origin, cast from the sensor pose at the shot's
// instant; a return needs enough received power (reflectance x cos(incidence) / range^2), loses
// glass and some foliage, gets Gaussian range noise, and reports reflectance in steps of 0.01.
#include "fusion/sim/sensors.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "fusion/sim/random.hpp"
#include "fusion/sim/trajectory.hpp"
#include "fusion/sim/world.hpp"
#include "shading.hpp"

namespace fusion::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr std::uint64_t kSensorCalibrationSeed = 0x4D4C64ull;  // one physical sensor for every sequence

inline double smoothstep(double a, double b, double x) {
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Linear [0, 1] -> 8-bit sRGB-ish (gamma 2.2) as a float, from a table of 4096 steps.
struct GammaTable {
  float v[4097];
  GammaTable() {
    for (int i = 0; i <= 4096; ++i) v[i] = float(255.0 * std::pow(i / 4096.0, 1.0 / 2.2));
  }
  float operator()(double x) const {
    const double f = std::clamp(x, 0.0, 1.0) * 4096.0;
    const int i = std::min(int(f), 4095);
    const double a = f - i;
    return float(v[i] + (v[i + 1] - v[i]) * a);
  }
};
const GammaTable& gamma_table() {
  static const GammaTable table;
  return table;
}

// An approximately normal deviate from four bytes of a hash (which = 0: bytes 0-3, 1: bytes 4-7),
// the sum of four uniform bytes (Irwin-Hall): cheap, and plenty for sensor noise.
inline double byte_normal(std::uint64_t h, int which) {
  const std::uint64_t b = h >> (32 * which);
  const double sum = double(b & 0xff) + double((b >> 8) & 0xff) + double((b >> 16) & 0xff) + double((b >> 24) & 0xff);
  return (sum - 510.0) / 147.8;
}

// The part of the ego vehicle that the lowest lasers see behind the sensor (velodyne frame).
inline bool hits_ego_vehicle(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const double lo[3] = {-1.9, -0.6, -1.73}, hi[3] = {-1.1, 0.6, -0.55};
  double t0 = 0.0, t1 = 3.0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

Eigen::Isometry3d translation(const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = t;
  return T;
}

}  // namespace

// ---- calibration ----------------------------------------------------------------------------------

Calibration Calibration::kitti_like() {
  Calibration c;
  Eigen::Matrix3d K;
  K << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1;
  // Camera origins in camera 0 (KITTI: gray right 0.54 m right, colour left 6 cm left, colour right).
  const Eigen::Vector3d origins[4] = {{0, 0, 0}, {0.537, 0, 0}, {-0.06, 0, 0}, {0.477, 0, 0}};
  for (int k = 0; k < 4; ++k) {
    c.P[std::size_t(k)].leftCols<3>() = K;
    c.P[std::size_t(k)].col(3) = K * (-origins[k]);
  }
  c.cam2_in_cam0 = origins[2];
  // Velodyne -> camera 0: axes (x fwd, y left, z up) -> (x right, y down, z fwd), a small mounting
  // tilt like KITTI's, and the velodyne origin 1.2 cm left, 8 cm above, 27 cm behind camera 0.
  Eigen::Matrix3d B;
  B << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(0.0072, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(0.0005, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(0.0004, Eigen::Vector3d::UnitZ()))
                                   .toRotationMatrix();
  c.velo_to_cam0 = Eigen::Isometry3d::Identity();
  c.velo_to_cam0.linear() = tilt * B;
  c.velo_to_cam0.translation() = Eigen::Vector3d(-0.012, -0.08, -0.27);
  return c;
}

std::string Calibration::format() const {
  std::string out;
  char buf[40];
  auto row = [&](const char* name, const Eigen::Matrix<double, 3, 4>& M) {
    out += name;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 4; ++k) {
        std::snprintf(buf, sizeof buf, " %.12e", M(r, k));
        out += buf;
      }
    out += '\n';
  };
  row("P0:", P[0]);
  row("P1:", P[1]);
  row("P2:", P[2]);
  row("P3:", P[3]);
  row("Tr:", velo_to_cam0.matrix().topRows<3>());
  return out;
}

CameraModel CameraModel::kitti(const Calibration& calib) {
  CameraModel m;
  m.fx = calib.fx, m.fy = calib.fy, m.cx = calib.cx, m.cy = calib.cy;
  return m;
}

CameraModel CameraModel::downscaled(int k) const {
  if (k < 1) throw std::invalid_argument("CameraModel::downscaled: factor must be >= 1");
  CameraModel m = *this;
  m.width = std::max(1, int(std::lround(width / double(k))));
  m.height = std::max(1, int(std::lround(height / double(k))));
  m.fx = fx / k, m.fy = fy / k, m.cx = (cx + 0.5) / k - 0.5, m.cy = (cy + 0.5) / k - 0.5;
  return m;
}

// ---- laser model ----------------------------------------------------------------------------------

std::vector<std::uint32_t> LaserModel::ring_subset(std::size_t rings, std::uint32_t zero_laser) {
  if (rings < 1 || rings > 64) throw std::invalid_argument("rings must be 1..64, got " + std::to_string(rings));
  const double step = 64.0 / double(rings);
  const double first = std::fmod(double(zero_laser), step);
  std::vector<std::uint32_t> out;
  for (std::size_t k = 0; k < rings; ++k) {
    const auto i = std::uint32_t(std::min(63.0, std::round(first + double(k) * step)));
    if (out.empty() || out.back() != i) out.push_back(i);
  }
  // Rounding at the top can merge two; fill from the largest gaps.
  while (out.size() < rings) {
    std::size_t best = 0;
    std::uint32_t gap = 0;
    for (std::size_t k = 0; k + 1 < out.size(); ++k)
      if (out[k + 1] - out[k] > gap) gap = out[k + 1] - out[k], best = k;
    if (gap >= 2) out.insert(out.begin() + long(best) + 1, out[best] + gap / 2);
    else if (out.front() > 0) out.insert(out.begin(), out.front() - 1);
    else out.push_back(out.back() + 1);
  }
  return out;
}

void LaserModel::keep_layer_neighbours() {
  std::size_t zero = 0;
  for (std::size_t i = 0; i < beams.size(); ++i)
    if (std::abs(beams[i].elevation) < std::abs(beams[zero].elevation)) zero = i;
  if (zero == 0 || zero + 1 >= beams.size())
    throw std::invalid_argument("layer neighbours: the laser nearest 0 deg is laser " + std::to_string(zero) + " of " +
                                std::to_string(beams.size()) + " kept; expected one on each side of it");
  beams = {beams[zero - 1], beams[zero], beams[zero + 1]};
}

LaserModel LaserModel::hdl64e_like(std::size_t rings, std::size_t columns) {
  if (columns < 16 || columns > 20000) throw std::invalid_argument("laser columns must be 16..20000, got " + std::to_string(columns));
  Rng r(kSensorCalibrationSeed);
  std::vector<LaserBeam> all(64);
  for (std::uint32_t i = 0; i < 64; ++i) {
    const bool upper = i < 32;
    const double nominal = upper ? 2.0 - i * (10.333 / 31.0) : -8.833 - (i - 32) * (15.967 / 31.0);
    LaserBeam& b = all[i];
    b.elevation = (nominal + std::clamp(0.05 * r.normal(), -0.12, 0.12)) * kDeg;
    b.azimuth_offset = ((i & 1) ? 1.0 : -1.0) * r.uniform(1.5, 5.0) * kDeg;
    b.vertical_offset = upper ? 0.12 + 0.02 * r.normal() : -0.05 + 0.02 * r.normal();
    b.intensity_gain = std::clamp(1.0 + 0.2 * r.normal(), 0.6, 1.4);
    b.zero_intensity = r.chance(0.1) ? r.uniform(0.4, 0.6) : r.uniform(0.1, 0.3);
  }
  std::stable_sort(all.begin(), all.end(), [](const LaserBeam& a, const LaserBeam& b) { return a.elevation > b.elevation; });
  std::uint32_t zero = 0;
  for (std::uint32_t i = 0; i < 64; ++i) {
    all[i].index = i;
    if (std::abs(all[i].elevation) < std::abs(all[zero].elevation)) zero = i;
  }
  LaserModel m;
  m.columns = columns;
  for (std::uint32_t i : ring_subset(rings, zero)) m.beams.push_back(all[i]);
  return m;
}

// ---- camera ---------------------------------------------------------------------------------------

void render_image(const World& world, const Trajectory& trajectory, std::size_t frame, const Calibration& calib,
                  const CameraModel& cam, std::uint64_t seed, std::uint8_t* rgb, float* depth) {
  const Eigen::Isometry3d T = trajectory.world_pose_at(double(frame)) * translation(calib.cam2_in_cam0);
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d o = T.translation();
  const Environment& env = world.environment();
  const GammaTable& gamma = gamma_table();
  const double pixel_angle = 1.0 / cam.fx;
  const Eigen::Vector3d sun_color = Eigen::Vector3d(1.0, 0.95, 0.86) * env.sun_intensity;
  const double exposure = 0.8;
  const std::uint64_t frame_hash = hash_of(seed, 0xCA3E2Aull, frame);
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector3d dc((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
      const Ray ray{o, (R * dc).normalized()};
      Hit hit;
      Eigen::Vector3d col;
      float z = std::numeric_limits<float>::infinity();
      if (world.trace(ray, 3000.0, hit)) {
        z = float(hit.t);
        Eigen::Vector3d n = hit.n;
        if (n.dot(ray.d) > 0.0) n = -n;
        const double cos_i = std::max(std::abs(n.dot(ray.d)), 0.02);
        const double fp_lat = hit.t * pixel_angle;
        const SurfacePoint sp = shade_surface(world, ray, hit, fp_lat, fp_lat / cos_i);
        const Eigen::Vector3d x = ray.o + ray.d * hit.t;
        double sun = std::max(0.0, n.dot(env.sun));
        if (sun > 0.0 && world.occluded(Ray{x + n * 0.03, env.sun}, 250.0)) sun = 0.0;
        const Eigen::Vector3d ambient =
            Eigen::Vector3d(0.40, 0.47, 0.58) * (0.65 + 0.35 * n.z()) + Eigen::Vector3d(0.1, 0.095, 0.085) * (0.5 - 0.5 * n.z());
        Eigen::Vector3d lit = sp.albedo.cwiseProduct(sun_color * sun + ambient);
        if (sp.glass > 0.0) {
          const Eigen::Vector3d refl = ray.d - 2.0 * ray.d.dot(n) * n;
          const Eigen::Vector3d env_c = refl.z() > 0.0 ? sky_radiance(env, refl, pixel_angle) : Eigen::Vector3d(0.12, 0.12, 0.12);
          const double m = 1.0 - cos_i, m2 = m * m;
          const double F = sp.glass * (0.3 + 0.7 * m2 * m2 * m);
          lit = lit * (1.0 - F) + env_c * F;
        }
        const double haze = 1.0 - std::exp(-hit.t / env.haze_distance);
        col = lit * (1.0 - haze) + haze_color(env, ray.d) * haze;
      } else {
        col = sky_radiance(env, ray.d, pixel_angle);
      }
      const double xr = (u - cam.cx) / (0.5 * cam.width), yr = (v - cam.cy) / (0.5 * cam.width);
      const double vignette = 1.0 - 0.18 * (xr * xr + yr * yr);
      const std::uint64_t h = hash_of(frame_hash, std::uint64_t(v) * 65536u + std::uint64_t(u));
      const std::uint64_t h2 = splitmix64(h);
      std::uint8_t* px = rgb + (std::size_t(v) * std::size_t(cam.width) + std::size_t(u)) * 3;
      for (int c = 0; c < 3; ++c) {
        const double noise = cam.noise_sigma * (c < 2 ? byte_normal(h, c) : byte_normal(h2, 0));
        const double val = gamma(col[c] * exposure * vignette) + noise;
        px[c] = std::uint8_t(std::clamp(int(val + 0.5), 0, 255));
      }
      if (depth) depth[std::size_t(v) * std::size_t(cam.width) + std::size_t(u)] = z;
    }
  }
}

// ---- laser ----------------------------------------------------------------------------------------

std::vector<LaserPoint> simulate_scan(const World& world, const Trajectory& trajectory, std::size_t frame,
                                      const Calibration& calib, const LaserModel& laser, std::uint64_t seed,
                                      std::vector<std::uint16_t>* ring_of) {
  const std::size_t N = laser.columns;
  const double step = 2.0 * kPi / double(N);
  // Sensor poses across the sweep (frame fractions -0.55 .. 0.55), nearest-neighbour lookup.
  const std::size_t M = laser.motion_distortion ? 2 * N + 1 : 1;
  std::vector<Eigen::Isometry3d> poses(M);
  for (std::size_t k = 0; k < M; ++k) {
    const double f = M == 1 ? 0.0 : -0.55 + 1.1 * double(k) / double(M - 1);
    poses[k] = trajectory.world_pose_at(double(frame) + f) * calib.velo_to_cam0;
  }
  std::vector<LaserPoint> points;
  points.reserve(laser.beams.size() * N);
  if (ring_of) ring_of->clear();
  const std::uint64_t frame_hash = hash_of(seed, 0x1A5E2ull, frame);
  const double turn_phase = laser.firing_jitter ? unit_from(hash_of(frame_hash, 0x7E2Bull)) : 0.0;  // in column steps
  for (std::size_t ring = 0; ring < laser.beams.size(); ++ring) {
    const LaserBeam& b = laser.beams[ring];
    const double shifted = b.azimuth_offset / step + turn_phase;
    const double phase = shifted - std::floor(shifted);
    for (std::size_t k = 0; k < N; ++k) {
      const std::uint64_t h = hash_of(frame_hash, b.index, k);
      const double az = -kPi + (double(k) + phase) * step;
      const double encoder = az - b.azimuth_offset;
      const double el = b.elevation + 0.03 * kDeg * byte_normal(h, 1);
      const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Eigen::Vector3d o(0.0, 0.0, b.vertical_offset);
      if (hits_ego_vehicle(o, d)) continue;
      // Clockwise spin: the beam faces forward (encoder 0) at the frame time, the rear-left
      // (+180°) half a revolution earlier.
      const double when = -encoder / (2.0 * kPi);
      std::size_t pk = 0;
      if (M > 1) pk = std::size_t(std::clamp(std::lround((when + 0.55) / 1.1 * double(M - 1)), 0L, long(M - 1)));
      const Eigen::Isometry3d& T = poses[pk];
      const Ray ray{T * o, T.linear() * d};
      Hit hit;
      if (!world.trace(ray, laser.max_range + 1.0, hit)) continue;
      const double r = hit.t;
      if (r < laser.min_range) continue;
      const double beam_fp = 0.002 * r;
      const SurfacePoint sp = shade_surface(world, ray, hit, beam_fp, beam_fp);
      const double cos_i = std::max(std::abs(hit.n.dot(ray.d)), 0.02);
      const double power = sp.reflectance * cos_i * (20.0 / r) * (20.0 / r);
      double keep = smoothstep(0.0004, 0.0016, power) * (1.0 - laser.base_dropout);
      if (sp.glass > 0.5) keep *= 0.4;
      if (sp.foliage) keep *= 0.85;
      const std::uint64_t h2 = splitmix64(h), h3 = splitmix64(h2), h4 = splitmix64(h3);
      if (unit_from(h2) >= keep) continue;
      double range = r + laser.range_noise * byte_normal(h, 0);
      if (sp.foliage) range += 0.15 * std::abs(byte_normal(h3, 0));
      if (range > laser.max_range || range < laser.min_range) continue;
      // Reported intensity: weakly angle dependent, per-laser gain, and often 0 (as in KITTI,
      // where about a quarter of the returns read 0, more at long range).
      double refl = sp.reflectance * b.intensity_gain * (0.7 + 0.3 * cos_i) * (1.0 + 0.25 * byte_normal(h3, 1)) +
                    0.05 * byte_normal(h4, 0) - 0.03;
      if (unit_from(splitmix64(h4)) < b.zero_intensity + 0.3 * smoothstep(20.0, 80.0, r)) refl = 0.0;
      refl = std::clamp(refl, 0.0, 0.99);
      if (laser.mark_ground && hit.prim == kGroundHit) refl = 1.0;
      const Eigen::Vector3d p = o + range * d;
      points.push_back({float(p.x()), float(p.y()), float(p.z()), float(std::round(refl * 100.0) / 100.0)});
      if (ring_of) ring_of->push_back(std::uint16_t(ring));
    }
  }
  return points;
}

}  // namespace fusion::sim
