// The embedding API (odometer.hpp): per-frame checks, pre-processing into preallocated buffers, the
// choice between the fusion model and a fallback, decoding, confidence and the docs/spec.md §7 integration.
//
// State between frames: the previous frame's timestamp and, per sensor, its pre-processed input
// and whether it was usable. Two buffers per sensor are swapped, never reallocated.
#include "fusion/odometer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "fusion/model/network.hpp"
#include "fusion/model/ordinal.hpp"
#include "fusion/model/weight_file.hpp"
#include "fusion/odometer/area_resize.hpp"
#include "fusion/odometer/icp_2d.hpp"
#include "fusion/odometer/laser_scan.hpp"
#include "fusion/odometer/image_change.hpp"
#include "fusion/odometer/planar_motion.hpp"
#include "fusion/odometer/scan_refinement.hpp"

namespace fusion {

std::string_view frame_status_name(FrameStatus status) {
  switch (status) {
    case FrameStatus::fusion: return "fusion";
    case FrameStatus::laser_only: return "laser_only";
    case FrameStatus::camera_only: return "camera_only";
    case FrameStatus::held: return "held";
  }
  return "unknown";
}

std::string_view motion_origin_name(MotionOrigin origin) {
  switch (origin) {
    case MotionOrigin::none: return "none";
    case MotionOrigin::network: return "network";
    case MotionOrigin::icp: return "icp";
    case MotionOrigin::constant_velocity: return "constant_velocity";
    case MotionOrigin::standstill: return "standstill";
  }
  return "unknown";
}

std::size_t describe_faults(std::uint32_t faults, std::span<char> out) {
  static constexpr const char* kNames[] = {
      "first_frame",   "timestamp_invalid", "timestamp_not_increasing", "timestamp_gap",
      "laser_absent",  "laser_invalid",     "laser_previous_unusable",  "camera_absent",
      "camera_invalid", "camera_previous_unusable", "no_model_for_sensors", "non_finite_output",
      "internal_error", "camera_frozen", "laser_cropped", "motion_out_of_range", "frames_missing",
      "timestamp_rate", "timestamp_restart", "laser_implausible"};
  std::size_t n = 0;
  auto put = [&](const char* s) {
    for (; *s != '\0'; ++s)
      if (n + 1 < out.size()) out[n++] = *s;
  };
  if (faults == fault::none) put("none");
  bool first = true;
  for (std::size_t b = 0; b < std::size(kNames); ++b)
    if (faults & (1u << b)) {
      if (!first) put("|");
      put(kNames[b]);
      first = false;
    }
  if (!out.empty()) out[std::min(n, out.size() - 1)] = '\0';
  return n;
}

namespace {

std::optional<Network> load_network(const std::string& path, std::span<const std::uint8_t> bytes,
                                     const NetworkOptions& options, const char* role) {
  if (!bytes.empty()) return Network(WeightFile::parse(bytes, std::string(role) + " (memory buffer)"), options);
  if (!path.empty()) return Network::load(path, options);
  return std::nullopt;
}

bool all_finite(std::span<const float> v) {
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace

struct Odometer::State {
  OdometerConfig config;
  std::optional<Network> main, laser_fallback, camera_fallback;
  const ModelConfig* main_config = nullptr;
  bool want_laser = false, want_camera = false;
  std::size_t laser_length = 0, image_bytes = 0;
  std::size_t image_width = 0, image_height = 0;  // the models' camera input

  LaserPreprocessor laser_pre;
  std::optional<AreaResizer> resizer;
  std::vector<float> scans[2];
  // The terrain-free layers of scans[] (filled by ingest_laser when `terrain_free`: a refinement or
  // network scan other than the layer, or the terrain check), what ICP matches or the networks read
  // instead of or beside them.
  std::vector<float> match_scans[2];
  double terrain_share[2] = {0.0, 0.0};  // of each frame's layer returns, found to be terrain
  bool terrain_free = false;
  std::vector<std::uint8_t> images[2];
  std::vector<float> range_changes;  // [laser_length] scratch of the frozen-camera check
  int current = 0;  // index of the buffers this frame is written to

  bool have_previous = false;
  double previous_timestamp = 0.0;
  bool previous_laser_ok = false, previous_camera_ok = false;
  bool previous_camera_ingested = false;  // the previous image was read (frozen or not)
  PlanarIntegrator integrator;
  // The velocity of the last estimated frame (m/s, rad/s): the constant-velocity motion of a
  // motion_out_of_range frame. 0 until a frame is estimated.
  double speed_mps = 0.0, yaw_rate_rad_s = 0.0;
  bool previous_gap = false;  // the previous frame came after a timestamp_gap
  std::size_t rejected_run = 0;  // consecutive timestamp_not_increasing frames, each later than the one before
  double last_rejected_timestamp = 0.0;
  bool refine = false;           // Refinement::icp on a 3601-bin laser model
  std::optional<Icp2d> icp;      // its buffers, sized once

  explicit State(const OdometerConfig& c) : config(c), laser_pre(0, 0) {}
};

Odometer::Odometer(const OdometerConfig& config) : state_(std::make_unique<State>(config)) {
  State& s = *state_;
  s.main = load_network(config.model_path, config.model_bytes, config.network, "model");
  if (!s.main) throw std::invalid_argument("OdometerConfig: model_path / model_bytes: expected a weight file, found neither");
  const ModelConfig& m = s.main->config();
  s.main_config = &m;
  s.laser_fallback = load_network(config.laser_fallback_path, config.laser_fallback_bytes, config.network, "laser fallback");
  s.camera_fallback = load_network(config.camera_fallback_path, config.camera_fallback_bytes, config.network, "camera fallback");
  const std::string main_name = config.model_path.empty() ? std::string("model (memory buffer)") : config.model_path;
  auto check_fallback = [&](const std::optional<Network>& n, ModelKind kind, const std::string& name) {
    if (!n) return;
    const ModelConfig& f = n->config();
    if (m.kind != ModelKind::fusion)
      throw std::invalid_argument(name + ": a fallback model needs a fusion main model; " + main_name + " is a " +
                                  std::string(model_kind_name(m.kind)) + " model");
    if (f.kind != kind)
      throw std::invalid_argument(name + ": kind: expected " + std::string(model_kind_name(kind)) + ", found " +
                                  std::string(model_kind_name(f.kind)));
    if (kind == ModelKind::laser && f.laser_length != m.laser_length)
      throw std::invalid_argument(name + ": laser_length: expected " + std::to_string(m.laser_length) + " (the main model's), found " +
                                  std::to_string(f.laser_length));
    if (kind == ModelKind::camera && (f.camera_width != m.camera_width || f.camera_height != m.camera_height))
      throw std::invalid_argument(name + ": camera_width x camera_height: expected " + std::to_string(m.camera_width) + " x " +
                                  std::to_string(m.camera_height) + " (the main model's), found " + std::to_string(f.camera_width) +
                                  " x " + std::to_string(f.camera_height));
  };
  check_fallback(s.laser_fallback, ModelKind::laser,
                 config.laser_fallback_path.empty() ? "laser fallback (memory buffer)" : config.laser_fallback_path);
  check_fallback(s.camera_fallback, ModelKind::camera,
                 config.camera_fallback_path.empty() ? "camera fallback (memory buffer)" : config.camera_fallback_path);

  s.want_laser = m.has_laser();
  s.want_camera = m.has_camera();
  if (s.want_laser) {
    s.laser_pre = LaserPreprocessor(config.max_laser_points);
    s.laser_length = m.laser_length;
    for (auto& b : s.scans) b.assign(s.laser_length, 0.0f);
    s.range_changes.assign(s.laser_length, 0.0f);
    s.refine = config.refinement == Refinement::icp && s.laser_length == kLaserBins;
    if (s.refine) s.icp.emplace(config.icp, s.laser_length);
    s.terrain_free = s.laser_length == kLaserBins && ((s.refine && (config.refinement_scan != LayerScan::layer || config.terrain_check)) ||
                                                      config.network_scan != LayerScan::layer);
    if (s.terrain_free)
      for (auto& b : s.match_scans) b.assign(s.laser_length, 0.0f);
  }
  if (s.want_camera) {
    s.image_width = m.camera_width;
    s.image_height = m.camera_height;
    s.image_bytes = s.image_width * s.image_height * 3;
    for (auto& b : s.images) b.assign(s.image_bytes, 0);
    if (config.camera_width == 0 || config.camera_height == 0)
      throw std::invalid_argument("OdometerConfig: camera_width x camera_height: expected the raw image size, found 0");
    s.resizer.emplace(config.camera_width, config.camera_height, s.image_width, s.image_height);
  }
  if (!(config.frozen_camera_max_difference >= 0.0) || !(config.frozen_camera_min_laser_change_m >= 0.0))
    throw std::invalid_argument("OdometerConfig: frozen_camera_max_difference / frozen_camera_min_laser_change_m: expected >= 0, found " +
                                std::to_string(config.frozen_camera_max_difference) + " / " +
                                std::to_string(config.frozen_camera_min_laser_change_m));
  if (!(config.terrain_free_min_share >= 0.0 && config.terrain_free_min_share <= 1.0))
    throw std::invalid_argument("OdometerConfig: terrain_free_min_share: expected a share in [0, 1], found " +
                                std::to_string(config.terrain_free_min_share));
  if (!(config.standstill_max_image_change >= 0.0) || !std::isfinite(config.standstill_max_image_change) ||
      !(config.standstill_max_laser_m >= 0.0) || !std::isfinite(config.standstill_max_laser_m))
    throw std::invalid_argument("OdometerConfig: standstill_max_image_change / standstill_max_laser_m: expected finite values >= 0, found " +
                                std::to_string(config.standstill_max_image_change) + " / " +
                                std::to_string(config.standstill_max_laser_m));
  if (s.want_laser && (config.min_laser_bins < 1 || config.min_laser_bins > s.laser_length))
    throw std::invalid_argument("OdometerConfig: min_laser_bins: expected 1.." + std::to_string(s.laser_length) +
                                " (the model's laser_length), found " + std::to_string(config.min_laser_bins));
  if (config.max_laser_points < 1 || config.max_laser_points > (std::size_t(1) << 24))
    throw std::invalid_argument("OdometerConfig: max_laser_points: expected 1..16777216, found " +
                                std::to_string(config.max_laser_points));
  if (config.laser.layer < -1 || !(config.laser.min_range_m >= 0.0) || !(config.laser.max_range_m > config.laser.min_range_m) ||
      !std::isfinite(config.laser.max_range_m))
    throw std::invalid_argument("OdometerConfig: laser: expected layer >= -1 and 0 <= min_range_m < max_range_m (finite), found layer " +
                                std::to_string(config.laser.layer) + ", min_range_m " + std::to_string(config.laser.min_range_m) +
                                ", max_range_m " + std::to_string(config.laser.max_range_m));
  if (!(config.frame_period_s > 0.0) || !std::isfinite(config.frame_period_s))
    throw std::invalid_argument("OdometerConfig: frame_period_s: expected a finite period > 0 s, found " +
                                std::to_string(config.frame_period_s));
  if (config.max_missing_frames > 100)
    throw std::invalid_argument("OdometerConfig: max_missing_frames: expected 0..100, found " +
                                std::to_string(config.max_missing_frames));
  if (!(config.max_non_finite_fraction >= 0.0 && config.max_non_finite_fraction <= 1.0))
    throw std::invalid_argument("OdometerConfig: max_non_finite_fraction: expected 0..1, found " +
                                std::to_string(config.max_non_finite_fraction));
  const SpreadCalibration& k = config.spread_calibration;
  for (double v : {k.network_translation, k.network_rotation, k.icp_translation, k.icp_rotation, k.out_of_range_fraction,
                   k.confidence_scale_m, k.confidence_scale_rad})
    if (!(v > 0.0) || !std::isfinite(v))
      throw std::invalid_argument("OdometerConfig: spread_calibration: expected finite factors and scales > 0, found " +
                                  std::to_string(v));
  for (double v : {k.network_translation_per_m, k.network_rotation_per_m, k.icp_translation_per_m, k.icp_rotation_per_m})
    if (!(v >= 0.0) || !std::isfinite(v))
      throw std::invalid_argument("OdometerConfig: spread_calibration: expected finite per-metre terms >= 0, found " +
                                  std::to_string(v));
  if (!(k.contested_share >= 0.0) || !std::isfinite(k.contested_share))
    throw std::invalid_argument("OdometerConfig: spread_calibration.contested_share: expected a finite share >= 0, found " +
                                std::to_string(k.contested_share));
  if (!(k.cross_check_translation_share >= 0.0) || !std::isfinite(k.cross_check_translation_share) ||
      !(k.cross_check_rotation_share >= 0.0) || !std::isfinite(k.cross_check_rotation_share))
    throw std::invalid_argument(
        "OdometerConfig: spread_calibration.cross_check_translation_share / cross_check_rotation_share: expected finite "
        "shares >= 0, found " + std::to_string(k.cross_check_translation_share) + " / " +
        std::to_string(k.cross_check_rotation_share));
  if (!(k.terrain_check_share >= 0.0) || !std::isfinite(k.terrain_check_share))
    throw std::invalid_argument("OdometerConfig: spread_calibration.terrain_check_share: expected a finite share >= 0, found " +
                                std::to_string(k.terrain_check_share));
  if (config.timestamp_restart_after < 1 || config.timestamp_restart_after > 1000)
    throw std::invalid_argument("OdometerConfig: timestamp_restart_after: expected 1..1000, found " +
                                std::to_string(config.timestamp_restart_after));
  if (!(config.edge_probability > 0.0 && config.edge_probability <= 1.0))
    throw std::invalid_argument("OdometerConfig: edge_probability: expected (0, 1], found " +
                                std::to_string(config.edge_probability));
  if (!(config.max_speed_mps > 0.0) || !std::isfinite(config.max_speed_mps) || !(config.max_yaw_rate_rad_s > 0.0) ||
      !std::isfinite(config.max_yaw_rate_rad_s))
    throw std::invalid_argument("OdometerConfig: max_speed_mps / max_yaw_rate_rad_s: expected finite values > 0, found " +
                                std::to_string(config.max_speed_mps) + " / " + std::to_string(config.max_yaw_rate_rad_s));
}

Odometer::~Odometer() = default;

std::unique_ptr<Odometer> Odometer::create(const OdometerConfig& config, std::string& error) noexcept {
  try {
    error.clear();
    return std::make_unique<Odometer>(config);
  } catch (const std::exception& e) {
    try { error = e.what(); } catch (...) {}
  } catch (...) {
    try { error = "unknown error constructing the Odometer"; } catch (...) {}
  }
  return nullptr;
}

const ModelConfig& Odometer::model() const { return *state_->main_config; }
bool Odometer::has_laser_fallback() const { return state_->laser_fallback.has_value(); }
bool Odometer::has_camera_fallback() const { return state_->camera_fallback.has_value(); }
bool Odometer::refines() const { return state_->refine; }

std::size_t Odometer::memory_bytes() const {
  const State& s = *state_;
  return 2 * (s.laser_length * sizeof(float) + s.image_bytes) + s.range_changes.size() * sizeof(float) +
         2 * s.match_scans[0].size() * sizeof(float) +
         s.laser_pre.max_points() * (sizeof(LaserPreprocessor::KeptPoint) + sizeof(double)) +
         (s.icp ? s.icp->memory_bytes() : 0);
}

void Odometer::reset() noexcept {
  State& s = *state_;
  s.have_previous = false;
  s.previous_laser_ok = s.previous_camera_ok = s.previous_camera_ingested = false;
  s.integrator = PlanarIntegrator{};
  s.speed_mps = s.yaw_rate_rad_s = 0.0;
  s.previous_gap = false;
  s.rejected_run = 0;
}

namespace {

// Laser of this frame -> ranges [laser_length], and its terrain-free layer into `terrain_free` when
// that is not empty (pre-processed ranges: a copy); false (and the fault) when unusable.
bool ingest_laser(const LaserScanView& in, LaserPreprocessor& pre, const OdometerConfig& config, std::span<float> ranges,
                  std::span<float> terrain_free, double& terrain_share, std::size_t& filled, std::uint32_t& faults) noexcept {
  const LaserOptions& options = config.laser;
  const std::size_t min_bins = config.min_laser_bins;
  filled = 0;
  terrain_share = 0.0;
  if (in.form == LaserScanView::Form::absent || (in.form == LaserScanView::Form::points && in.values.size() % 4 != 0) ||
      (in.form == LaserScanView::Form::points && in.values.empty())) {  // a trailing partial point: a caller's bug
    faults |= in.form == LaserScanView::Form::absent ? fault::laser_absent : fault::laser_invalid;
    return false;
  }
  if (in.form == LaserScanView::Form::points) {
    if (ranges.size() != kLaserBins || pre.run(in.values, ranges, options, terrain_free) != LaserPreprocessor::Result::ok) {
      faults |= fault::laser_invalid;
      return false;
    }
    filled = pre.stats().bins_filled;
    const LaserStats& st = pre.stats();
    if (st.layer_points > 0) terrain_share = double(st.terrain_points) / double(st.layer_points);
    if (2 * st.dropped_out_of_range > st.points_read ||  // most returns impossible: units, mounting
        double(st.dropped_non_finite) > config.max_non_finite_fraction * double(st.points_read)) {
      faults |= fault::laser_implausible;
      return false;
    }
    if (pre.stats().cropped) {  // and too few bins too, when so: both are said
      faults |= fault::laser_cropped;
      if (filled < std::min(min_bins, ranges.size())) faults |= fault::laser_invalid;
      return false;
    }
  } else {
    if (in.values.size() != ranges.size()) {
      faults |= fault::laser_invalid;
      return false;
    }
    for (std::size_t i = 0; i < ranges.size(); ++i) {
      const float v = in.values[i];
      if (!std::isfinite(v) || v < 0.0f) {
        faults |= fault::laser_invalid;
        return false;
      }
      ranges[i] = v;
      filled += v > 0.0f ? 1 : 0;
    }
    if (terrain_free.size() == ranges.size()) std::copy(ranges.begin(), ranges.end(), terrain_free.begin());
  }
  if (filled < std::min(min_bins, ranges.size())) {
    faults |= fault::laser_invalid;
    return false;
  }
  return true;
}

// Camera of this frame -> [H][W][3]; false (and the fault) when unusable.
bool ingest_camera(const CameraImageView& in, std::optional<AreaResizer>& resizer, std::size_t width, std::size_t height,
                   std::span<std::uint8_t> out, std::uint32_t& faults) noexcept {
  if (in.pixels == nullptr) {
    faults |= fault::camera_absent;
    return false;
  }
  const std::size_t stride = in.stride_bytes == 0 ? in.width * 3 : in.stride_bytes;
  if (in.width == 0 || in.height == 0 || stride < in.width * 3) {
    faults |= fault::camera_invalid;
    return false;
  }
  if (in.width == width && in.height == height) {
    for (std::size_t y = 0; y < height; ++y) std::memcpy(out.data() + y * width * 3, in.pixels + y * stride, width * 3);
  } else if (resizer && in.width == resizer->src_width() && in.height == resizer->src_height()) {
    if (!resizer->resize(in.pixels, stride, out)) {
      faults |= fault::camera_invalid;
      return false;
    }
  } else {
    faults |= fault::camera_invalid;
    return false;
  }
  // A uniform image (all pixels within 2 levels: a blank, black or saturated frame) carries no motion.
  const auto [lo, hi] = std::minmax_element(out.begin(), out.end());
  if (int(*hi) - int(*lo) <= 2) {
    faults |= fault::camera_invalid;
    return false;
  }
  return true;
}

// Mean absolute difference of two images of the same size, in levels.
double mean_abs_difference(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b) noexcept {
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += std::uint64_t(std::abs(int(a[i]) - int(b[i])));
  return a.empty() ? 0.0 : double(sum) / double(a.size());
}

// Median |r_t - r_{t-1}| over the bins both scans filled (m); 0 when none. `scratch` [bins].
double median_range_change(std::span<const float> prev, std::span<const float> cur, std::span<float> scratch) noexcept {
  std::size_t n = 0;
  for (std::size_t i = 0; i < cur.size(); ++i)
    if (prev[i] > 0.0f && cur[i] > 0.0f) scratch[n++] = std::abs(cur[i] - prev[i]);
  if (n == 0) return 0.0;
  const auto mid = scratch.begin() + std::ptrdiff_t(n / 2);
  std::nth_element(scratch.begin(), mid, scratch.begin() + std::ptrdiff_t(n));
  return *mid;
}

// The edge each head of one output sits at: +1 its top class, -1 its bottom class, 0 in range.
struct HeadEdges {
  int translation = 0, rotation = 0;
  bool any() const { return translation != 0 || rotation != 0; }
};

HeadEdges head_edges(const FrameOutput& r, const ModelConfig& c, double threshold) noexcept {
  HeadEdges h;
  const OrdinalEdges t = ordinal_edges(r.translation.probabilities), q = ordinal_edges(r.rotation.probabilities);
  if (t.above >= threshold) h.translation = +1;
  else if (c.translation.lo > 0.0 && t.below >= threshold) h.translation = -1;  // lo <= 0: the stops, in range
  if (q.above >= threshold) h.rotation = +1;
  else if (q.below >= threshold) h.rotation = -1;
  return h;
}

// The end of a head's range on one side: the least motion beyond it.
double edge_value(const OrdinalBins& b, int side) noexcept {
  return side > 0 ? b.lo + double(b.classes) * b.width : b.lo;
}

// The motion of a motion_out_of_range frame when nothing better is found: each coordinate at an
// edge from the last velocity over this pair's time, at least the edge (the head says the motion
// reaches it); the coordinates in range as the network read them.
PlanarMotion constant_velocity_motion(const HeadEdges& edges, const ModelConfig& c, const PlanarMotion& network,
                                      double speed_mps, double yaw_rate_rad_s, double dt) noexcept {
  PlanarMotion m = network;
  const double d = speed_mps * dt, th = yaw_rate_rad_s * dt;
  if (edges.translation > 0) m.delta_d = std::max(d, edge_value(c.translation, +1));
  if (edges.translation < 0) m.delta_d = std::clamp(d, 0.0, std::max(0.0, edge_value(c.translation, -1)));
  if (edges.rotation > 0) m.delta_theta = std::max(th, edge_value(c.rotation, +1));
  if (edges.rotation < 0) m.delta_theta = std::min(th, edge_value(c.rotation, -1));
  return m;
}

// ICP's motion for a motion_out_of_range frame is used when it converged, is a road vehicle's
// motion over dt, reads each coordinate at an edge at or beyond it (to within one bin and three
// refinement floors: the truth may lie in the top class itself), and agrees with the network on
// the coordinates in range (the refinement's gate on that coordinate alone).
bool plausible_beyond_edge(const IcpResult& m, const HeadEdges& edges, const ModelConfig& c, const PlanarMotion& network,
                           double spread_t_m, double spread_r_rad, double dt, const OdometerConfig& o) noexcept {
  const double d = m.motion.delta_d, th = m.motion.delta_theta;
  if (!m.ok || !std::isfinite(d) || !std::isfinite(th)) return false;
  if (d < 0.0 || d > o.max_speed_mps * dt || std::abs(th) > o.max_yaw_rate_rad_s * dt) return false;
  const ScanRefinementOptions& g = o.scan_refinement;
  const double slack_d = c.translation.width + 3.0 * g.translation_floor_m;
  const double slack_r = c.rotation.width + 3.0 * g.rotation_floor_rad;
  if (edges.translation > 0 && d < edge_value(c.translation, +1) - slack_d) return false;
  if (edges.translation < 0 && d > edge_value(c.translation, -1) + slack_d) return false;
  if (edges.rotation > 0 && th < edge_value(c.rotation, +1) - slack_r) return false;
  if (edges.rotation < 0 && th > edge_value(c.rotation, -1) + slack_r) return false;
  if (edges.translation == 0) {
    const double diff = d - network.delta_d;
    if (!(diff * diff < g.gate * refinement_translation_variance(g, spread_t_m, network.delta_d))) return false;
  }
  if (edges.rotation == 0) {
    const double diff = th - network.delta_theta;
    if (!(diff * diff < g.gate * (spread_r_rad * spread_r_rad + g.rotation_floor_rad * g.rotation_floor_rad))) return false;
  }
  return true;
}

// One network's motion in the configured decoding; false when any output is not finite.
bool decoded_motion(const FrameOutput& r, Decoding how, PlanarMotion& out) noexcept {
  out.delta_d = how == Decoding::hard ? r.translation.hard : how == Decoding::soft ? r.translation.soft : r.translation.flat_prior;
  out.delta_theta = how == Decoding::hard ? r.rotation.hard : r.rotation.soft;
  return std::isfinite(out.delta_d) && std::isfinite(out.delta_theta) && std::isfinite(r.translation.spread) &&
         std::isfinite(r.rotation.spread) && all_finite(r.translation.probabilities) && all_finite(r.rotation.probabilities);
}

}  // namespace

Estimate Odometer::push(const SensorFrame& frame) noexcept {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  State& s = *state_;
  Estimate e;
  e.timestamp_s = frame.timestamp_s;
  auto finish = [&](Estimate& r) -> Estimate {
    r.x = s.integrator.x();
    r.z = s.integrator.z();
    r.theta = s.integrator.theta();
    r.pose = s.integrator.pose();
    r.inference_ms = std::chrono::duration<double, std::milli>(clock::now() - t0).count();
    return r;
  };
  if (!std::isfinite(frame.timestamp_s)) {
    e.faults |= fault::timestamp_invalid;
    return finish(e);
  }
  if (s.have_previous && !(frame.timestamp_s > s.previous_timestamp)) {
    // Rejected; but a run of rejected frames whose own timestamps increase is a stream that went on
    // from an earlier time than a frame stamped in the future: after timestamp_restart_after of
    // them, pairs restart from this frame (the pose kept), instead of rejecting every later frame.
    s.rejected_run = s.rejected_run > 0 && frame.timestamp_s > s.last_rejected_timestamp ? s.rejected_run + 1 : 1;
    s.last_rejected_timestamp = frame.timestamp_s;
    if (s.rejected_run < s.config.timestamp_restart_after) {
      e.faults |= fault::timestamp_not_increasing;
      return finish(e);
    }
    e.faults |= fault::timestamp_restart;
    s.have_previous = false;
    s.previous_laser_ok = s.previous_camera_ok = s.previous_camera_ingested = s.previous_gap = false;
  }
  s.rejected_run = 0;
  try {
    const int cur = s.current, prev = 1 - s.current;
    bool laser_ok = false, camera_ok = false;
    if (s.want_laser)
      laser_ok = ingest_laser(frame.laser, s.laser_pre, s.config, s.scans[cur], s.match_scans[cur], s.terrain_share[cur],
                              e.laser_bins_filled, e.faults);
    if (s.want_camera)
      camera_ok = ingest_camera(frame.camera, s.resizer, s.image_width, s.image_height, s.images[cur], e.faults);

    bool pairable = true, gap = false;
    const double dt = s.have_previous ? frame.timestamp_s - s.previous_timestamp : 0.0;
    const double period = s.config.frame_period_s;
    if (!s.have_previous) {
      e.faults |= fault::first_frame;
      pairable = false;
    } else if (dt > (double(s.config.max_missing_frames) + 1.5) * period) {
      e.faults |= fault::timestamp_gap;
      if (s.previous_gap) e.faults |= fault::timestamp_rate;
      pairable = false;
      gap = true;
    } else if (dt > 1.5 * period) {
      e.faults |= fault::frames_missing;
    }
    // A frozen camera: the same image again while the laser pair says the car moved.
    const bool camera_ingested = camera_ok;
    if (pairable && camera_ok && s.previous_camera_ingested && laser_ok && s.previous_laser_ok &&
        mean_abs_difference(s.images[cur], s.images[prev]) <= s.config.frozen_camera_max_difference &&
        median_range_change(s.scans[prev], s.scans[cur], s.range_changes) >= s.config.frozen_camera_min_laser_change_m) {
      e.faults |= fault::camera_frozen;
      camera_ok = false;
    }
    if (pairable && laser_ok && !s.previous_laser_ok) e.faults |= fault::laser_previous_unusable;
    if (pairable && camera_ok && !s.previous_camera_ok) e.faults |= fault::camera_previous_unusable;
    const bool use_laser = pairable && laser_ok && s.previous_laser_ok;
    const bool use_camera = pairable && camera_ok && s.previous_camera_ok;

    // The model for the sensors left.
    Network* net = nullptr;
    FrameStatus status = FrameStatus::held;
    const ModelKind kind = s.main_config->kind;
    if (kind == ModelKind::fusion && use_laser && use_camera) {
      net = &*s.main;
      status = FrameStatus::fusion;
    } else if (kind == ModelKind::laser && use_laser) {  // a single-sensor main model: its sensor's status
      net = &*s.main;
      status = FrameStatus::laser_only;
    } else if (kind == ModelKind::camera && use_camera) {
      net = &*s.main;
      status = FrameStatus::camera_only;
    } else if (kind == ModelKind::fusion && use_laser && s.laser_fallback) {
      net = &*s.laser_fallback;
      status = FrameStatus::laser_only;
    } else if (kind == ModelKind::fusion && use_camera && s.camera_fallback) {
      net = &*s.camera_fallback;
      status = FrameStatus::camera_only;
    } else if (pairable && (use_laser || use_camera)) {
      e.faults |= fault::no_model_for_sensors;
    }

    if (net != nullptr) {
      // Which layers this pair's readers take (LayerScan): one choice per pair, so both frames agree.
      auto reads_terrain_free = [&](LayerScan choice) {
        return s.terrain_free && (choice == LayerScan::terrain_free ||
                                  (choice == LayerScan::terrain_free_where_terrain &&
                                   std::max(s.terrain_share[prev], s.terrain_share[cur]) >= s.config.terrain_free_min_share));
      };
      e.network_terrain_free = reads_terrain_free(s.config.network_scan);
      const std::vector<float>* network_scans = e.network_terrain_free ? s.match_scans : s.scans;
      auto run = [&](Network& n) -> const FrameOutput& {
        FrameInput in;
        if (n.config().has_laser()) in.scan_prev = network_scans[prev], in.scan_curr = network_scans[cur];
        if (n.config().has_camera()) in.image_prev = s.images[prev], in.image_curr = s.images[cur];
        return n.run(in);
      };
      const FrameOutput& r = run(*net);
      PlanarMotion network;
      if (!decoded_motion(r, s.config.decoding, network)) {
        e.faults |= fault::non_finite_output;
      } else {
        const ModelConfig& nc = net->config();
        e.status = status;
        e.origin = MotionOrigin::network;
        e.delta_d_hard = r.translation.hard;
        e.delta_theta_hard = r.rotation.hard;
        e.delta_d_soft = r.translation.soft;
        e.delta_theta_soft = r.rotation.soft;
        e.delta_d_flat_prior = r.translation.flat_prior;
        // The heads' ordinal spreads in their units: the refinement's gate reads them; the Estimate
        // gets them calibrated below.
        const double spread_t = r.translation.spread * nc.translation.width;
        const double spread_r = r.rotation.spread * nc.rotation.width;
        e.delta_d_network = network.delta_d;
        e.delta_theta_network = network.delta_theta;
        PlanarMotion motion = network;
        // ICP on the layers of a frame whose network read the laser.
        const bool can_match = s.refine && use_laser && nc.has_laser();
        // The share of the pair's motion that one laser sweep (one frame period) spans: ICP's de-skewing.
        const double sweep_share = period / dt;
        auto match = [&](const PlanarMotion& start) {
          e.refinement_terrain_free = reads_terrain_free(s.config.refinement_scan);
          const std::vector<float>* scans = e.refinement_terrain_free ? s.match_scans : s.scans;
          const IcpResult guess = refinement_guess(start);
          IcpResult m = s.icp->match(scans[prev], scans[cur], guess, sweep_share);
          if (!m.ok && e.refinement_terrain_free && s.config.refinement_layer_fallback) {
            // Too few terrain-free points to converge: the layers, terrain included, from the same start.
            m = s.icp->match(s.scans[prev], s.scans[cur], guess, sweep_share);
            e.refinement_terrain_free = false;
            e.refinement_fell_back = true;
          }
          e.delta_d_icp = m.motion.delta_d;
          e.delta_theta_icp = m.motion.delta_theta;
          e.sigma_d_icp = std::sqrt(m.variance_d());
          e.sigma_theta_icp = std::sqrt(m.variance_theta());
          return m;
        };
        const HeadEdges edges = head_edges(r, nc, s.config.edge_probability);
        bool contested = false;  // ICP converged elsewhere and the gate kept the network's motion
        if (!edges.any()) {
          if (can_match) {
            const IcpResult m = match(network);
            // The terrain check: the same start on the terrain-free layers, where they differ.
            // (Not after a fallback: the terrain-free layers did not converge from this start.)
            if (s.config.terrain_check && !e.refinement_terrain_free && !e.refinement_fell_back &&
                (s.terrain_share[prev] > 0.0 || s.terrain_share[cur] > 0.0)) {
              const IcpResult t =
                  s.icp->match(s.match_scans[prev], s.match_scans[cur], refinement_guess(network), sweep_share);
              if (t.ok && std::isfinite(t.motion.delta_d) && std::isfinite(t.motion.delta_theta)) {
                e.terrain_checked = true;
                e.delta_d_terrain_check = t.motion.delta_d;
                e.delta_theta_terrain_check = t.motion.delta_theta;
              }
            }
            const RefinedMotion refined = refine_motion(network, spread_t, spread_r, m, s.config.scan_refinement);
            e.refined = refined.refined;
            motion = refined.motion;
            if (e.refined) e.origin = MotionOrigin::icp;
            contested = !refined.refined && m.ok && std::isfinite(m.motion.delta_d) && std::isfinite(m.motion.delta_theta);
          }
        } else {
          // Out of range: the network's value is a clipped one. ICP started from the constant-velocity
          // motion where it lands beyond the edge, else the constant-velocity motion itself. A
          // fallback model that reads the pair in range is not asked: beyond the main model's edge
          // it reads short (docs/embedding.md).
          e.faults |= fault::motion_out_of_range;
          const PlanarMotion cv = constant_velocity_motion(edges, nc, network, s.speed_mps, s.yaw_rate_rad_s, dt);
          motion = cv;
          e.origin = MotionOrigin::constant_velocity;
          if (can_match) {
            const IcpResult m = match(cv);
            if (plausible_beyond_edge(m, edges, nc, network, spread_t, spread_r, dt, s.config)) {
              motion = m.motion;
              e.origin = MotionOrigin::icp;
              e.refined = true;
            }
          }
        }
        e.delta_d = motion.delta_d;
        e.delta_theta = motion.delta_theta;
        // The cross-check: the laser model's reading of the same pair (not integrated). A frame out
        // of range has no spread to widen.
        if (s.config.cross_check && status == FrameStatus::fusion && s.laser_fallback && !edges.any()) {
          PlanarMotion second;
          if (decoded_motion(run(*s.laser_fallback), s.config.decoding, second)) {
            e.cross_checked = true;
            e.delta_d_cross_check = second.delta_d;
            e.delta_theta_cross_check = second.delta_theta;
          }
        }
        // Standstill: the camera saw no change and the laser model no motion. Zero is integrated; the
        // spreads below are the network's at zero distance, widened as on any frame (toward a
        // contested ICP motion, toward the laser model's heading).
        if (s.config.standstill && e.cross_checked && std::abs(e.delta_d_cross_check) <= s.config.standstill_max_laser_m &&
            block_mean_change(s.images[prev], s.images[cur], s.image_width, s.image_height) <=
                s.config.standstill_max_image_change) {
          motion = PlanarMotion{};
          e.delta_d = e.delta_theta = 0.0;
          e.origin = MotionOrigin::standstill;
          e.refined = false;
        }
        const SpreadCalibration& k = s.config.spread_calibration;
        const bool by_icp = e.origin == MotionOrigin::icp;
        const double d = std::abs(motion.delta_d);
        e.translation_ordinal_spread_m = spread_t;
        e.rotation_ordinal_spread_rad = spread_r;
        e.translation_spread_m =
            edges.translation != 0 ? k.out_of_range_fraction * d
            : by_icp ? std::hypot(k.icp_translation * spread_t, k.icp_translation_per_m * d)
                     : std::hypot(k.network_translation * spread_t, k.network_translation_per_m * d);
        e.rotation_spread_rad =
            edges.rotation != 0 ? k.out_of_range_fraction * std::abs(motion.delta_theta)
            : by_icp ? std::hypot(k.icp_rotation * spread_r, k.icp_rotation_per_m * d)
                     : std::hypot(k.network_rotation * spread_r, k.network_rotation_per_m * d);
        if (contested) {
          e.translation_spread_m = std::max(e.translation_spread_m, k.contested_share * std::abs(e.delta_d_icp - motion.delta_d));
          e.rotation_spread_rad =
              std::max(e.rotation_spread_rad, k.contested_share * std::abs(e.delta_theta_icp - motion.delta_theta));
        }
        if (e.cross_checked) {
          e.translation_spread_m =
              std::max(e.translation_spread_m, k.cross_check_translation_share * std::abs(e.delta_d_cross_check - motion.delta_d));
          e.rotation_spread_rad = std::max(
              e.rotation_spread_rad, k.cross_check_rotation_share * std::abs(e.delta_theta_cross_check - motion.delta_theta));
        }
        if (e.terrain_checked) {
          e.translation_spread_m =
              std::max(e.translation_spread_m, k.terrain_check_share * std::abs(e.delta_d_terrain_check - motion.delta_d));
          e.rotation_spread_rad =
              std::max(e.rotation_spread_rad, k.terrain_check_share * std::abs(e.delta_theta_terrain_check - motion.delta_theta));
        }
        e.confidence = edges.any() ? 0.0
                                   : spread_confidence(e.translation_spread_m, e.rotation_spread_rad, k.confidence_scale_m,
                                                       k.confidence_scale_rad);
        s.integrator.step(motion);
        // Bounded as ICP's is: a pair a few microseconds apart must not make the velocity absurd.
        s.speed_mps = std::clamp(motion.delta_d / dt, 0.0, s.config.max_speed_mps);
        s.yaw_rate_rad_s = std::clamp(motion.delta_theta / dt, -s.config.max_yaw_rate_rad_s, s.config.max_yaw_rate_rad_s);
      }
    }

    s.previous_laser_ok = laser_ok;
    s.previous_camera_ok = camera_ok;
    s.previous_camera_ingested = camera_ingested;
    s.previous_timestamp = frame.timestamp_s;
    s.previous_gap = gap;
    s.have_previous = true;
    s.current = prev;
  } catch (...) {
    e = Estimate{};
    e.timestamp_s = frame.timestamp_s;
    e.faults = fault::internal_error;
  }
  return finish(e);
}

}  // namespace fusion
