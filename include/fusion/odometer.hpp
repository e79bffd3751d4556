// The embedding API (docs/embedding.md): construct once, then push one frame per sensor period and
// get the motion, the integrated pose, a confidence and a status.
//
//   SensorFrame {timestamp, laser (raw points [N][4] or pre-processed ranges [3601]), camera (RGB8,
//   the configured raw size or the model's 416 x 128)}
//     -> checks (timestamp order and gap, each sensor usable?) -> pre-processing into preallocated
//        buffers -> the fusion model, or the single-sensor fallback model for the sensor that is
//        left, or nothing (pose held)
//     -> ICP refinement of the motion where it agrees with the network (frames that use the laser);
//        a head at an edge of its range: ICP beyond the edge or the constant velocity, flagged
//     -> the cross-check: the laser fallback model reads a fusion frame's laser pair too, and the
//        rotation spread widens to reach its heading (nothing of it is integrated)
//     -> Estimate {status, origin, faults, delta_d, delta_theta, spreads, confidence, pose}
//
// `push` is noexcept, allocates nothing, does no I/O and never returns NaN: every buffer (networks,
// pre-processing, resize) is sized at construction, so memory is bounded. A frame that cannot be
// estimated is flagged (status `held`, the reason in `faults`), its motion is zero and the pose is
// held. One Odometer per thread (an instance is not shared between threads; separate instances
// are independent). Construction reads files and may throw (std::runtime_error / WeightFileError,
// naming the file and field); `Odometer::create` reports the same as a string instead.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

// The public surface is these small headers alone, not the network, the kernels or the
// pre-processing behind them (ctest public_surface, tests/public_surface.py, keeps it so).
#include "fusion/model/model_config.hpp"      // ModelConfig (Odometer::model)
#include "fusion/model/network_options.hpp"   // NetworkOptions, Precision, ConvSelection, Isa
#include "fusion/odometer/options.hpp"        // LaserOptions, IcpOptions, ScanRefinementOptions, kLaserBins
#include "fusion/odometer/pose.hpp"           // Pose

namespace fusion {

// One laser scan, in one of two forms (or absent).
struct LaserScanView {
  enum class Form : std::uint8_t { absent, points, ranges };
  Form form = Form::absent;
  std::span<const float> values;  // points: [N][4] x, y, z, reflectance (a velodyne .bin); ranges: [laser_length] m

  static LaserScanView points(std::span<const float> xyzr) { return {Form::points, xyzr}; }
  static LaserScanView ranges(std::span<const float> bins) { return {Form::ranges, bins}; }
};

// One camera image, 8-bit RGB interleaved; pixels == nullptr: absent. Either the raw size given in
// OdometerConfig (resized by area averaging, docs/spec.md §4) or already the model's input size.
struct CameraImageView {
  const std::uint8_t* pixels = nullptr;
  std::size_t width = 0, height = 0;
  std::size_t stride_bytes = 0;  // 0: 3 * width (rows not padded)
};

struct SensorFrame {
  double timestamp_s = 0.0;  // sensor time of the frame, s; must increase
  LaserScanView laser;
  CameraImageView camera;
};

enum class FrameStatus : std::uint8_t {
  fusion = 0,       // both sensors, the fusion model
  laser_only = 1,   // the laser alone: the laser fallback model, or a laser main model
  camera_only = 2,  // the camera alone: the camera fallback model, or a camera main model
  held = 3,         // not estimated: delta 0, pose held, confidence 0; `faults` says why
};
std::string_view frame_status_name(FrameStatus status);

// Why a sensor, or the frame, was not used; several at once. A sensor is used for a pair only
// when it was usable in both frames of the pair.
namespace fault {
inline constexpr std::uint32_t none = 0;
inline constexpr std::uint32_t first_frame = 1u << 0;         // nothing to pair with yet (start, or after reset())
inline constexpr std::uint32_t timestamp_invalid = 1u << 1;   // NaN / inf: frame rejected, state unchanged
inline constexpr std::uint32_t timestamp_not_increasing = 1u << 2;  // <= previous: rejected, state unchanged (timestamp_restart)
// More than max_missing_frames frames missing since the previous frame (the gap exceeds
// (max_missing_frames + 1.5) x frame_period_s): not estimated; pairs restart here.
inline constexpr std::uint32_t timestamp_gap = 1u << 3;
inline constexpr std::uint32_t laser_absent = 1u << 4;
inline constexpr std::uint32_t laser_invalid = 1u << 5;       // empty, all zero, NaN ranges, too few bins filled, too many points, mixed lasers
inline constexpr std::uint32_t laser_previous_unusable = 1u << 6;  // this scan is fine; the previous frame's was not
inline constexpr std::uint32_t camera_absent = 1u << 7;
inline constexpr std::uint32_t camera_invalid = 1u << 8;      // wrong size or stride, or a blank (uniform) image
inline constexpr std::uint32_t camera_previous_unusable = 1u << 9;
inline constexpr std::uint32_t no_model_for_sensors = 1u << 10;  // the usable sensors have no loaded model
inline constexpr std::uint32_t non_finite_output = 1u << 11;  // the network gave NaN / inf (bad weights): not used
inline constexpr std::uint32_t internal_error = 1u << 12;     // an exception inside the engine (a bug): not used
// The image is (nearly) the previous one while the laser says the car moves: a frozen camera (a
// driver delivering the same buffer again). The camera is unusable for this pair, like camera_invalid.
inline constexpr std::uint32_t camera_frozen = 1u << 13;
// A scan of points whose rings do not turn a full circle (a camera-field-of-view crop, as in KITTI's
// object benchmark; LaserStats::cropped): the models learnt 360° layers. Laser unusable, like laser_invalid.
inline constexpr std::uint32_t laser_cropped = 1u << 14;
// A head's distribution sits at an edge of its range (ordinal_edges >= edge_probability): the motion
// may lie beyond what the head can express, so its value is not integrated. The frame integrates ICP
// where it converged beyond the edge and is plausible, else the constant-velocity motion pushed to
// the edge (Estimate::origin says which); confidence 0.
inline constexpr std::uint32_t motion_out_of_range = 1u << 15;
// The pair spans one or more missing frames (1.5 to max_missing_frames + 1.5 periods): estimated as
// one motion, like a pair of consecutive frames (the models learnt frame strides 1 and 2).
inline constexpr std::uint32_t frames_missing = 1u << 16;
// This frame and the previous one both came after a timestamp_gap: the stream's timestamps are in
// another unit (ms, us) or at another rate than frame_period_s, or the sensor keeps stalling.
inline constexpr std::uint32_t timestamp_rate = 1u << 17;
// timestamp_restart_after frames in a row were not later than the previous accepted frame but later
// than each other: that frame was stamped in the future. Pairs restart from this frame (as
// first_frame; the pose is kept), so one bad timestamp costs a bounded number of frames.
inline constexpr std::uint32_t timestamp_restart = 1u << 18;
// More than half of a scan's points lie beyond the sensor's range or inside the vehicle
// (LaserOptions::max_range_m, min_range_m): a unit error (millimetres, centimetres) or a mounting
// error, not a scene. Laser unusable, like laser_invalid. A few such returns are dropped, not flagged.
inline constexpr std::uint32_t laser_implausible = 1u << 19;
}  // namespace fault
// "first_frame|laser_absent" style; into a caller's buffer (no allocation); returns the length.
std::size_t describe_faults(std::uint32_t faults, std::span<char> out);

// Where the integrated motion of a frame comes from.
enum class MotionOrigin : std::uint8_t {
  none = 0,               // held: nothing integrated
  network = 1,            // the network of `status`, as decoded
  icp = 2,                // ICP: the refinement (refined), or the fallback of a motion_out_of_range frame
  constant_velocity = 3,  // motion_out_of_range with nothing better: the previous frames' velocity, at least the edge
  standstill = 4,         // both sensors saw no motion (OdometerConfig::standstill): zero integrated
};
std::string_view motion_origin_name(MotionOrigin origin);

struct Estimate {
  FrameStatus status = FrameStatus::held;
  MotionOrigin origin = MotionOrigin::none;
  std::uint32_t faults = fault::none;
  double timestamp_s = 0.0;
  double delta_d = 0.0;      // m, this frame against the previous (decoding per OdometerConfig)
  double delta_theta = 0.0;  // rad, positive turns right
  double delta_d_hard = 0.0, delta_theta_hard = 0.0;  // the paper's decoding (bin centre of the rank)
  double delta_d_soft = 0.0, delta_theta_soft = 0.0;  // the expected rank (docs/spec.md §6)
  double delta_d_flat_prior = 0.0;  // the training label prior divided out (= soft without one in the file)
  // The network's motion in the configured decoding, before refinement, and ICP's motion started
  // from it (0 when ICP did not run: refinement off, a camera_only frame, a held frame). `refined`:
  // delta_d / delta_theta are ICP's (scan_refinement.hpp); otherwise they are the network's.
  double delta_d_network = 0.0, delta_theta_network = 0.0;
  double delta_d_icp = 0.0, delta_theta_icp = 0.0;
  double sigma_d_icp = 0.0, sigma_theta_icp = 0.0;  // ICP's Gauss-Newton σ (unscaled; IcpResult::covariance)
  bool refined = false;
  // The cross-check (OdometerConfig::cross_check): on a fusion frame, the laser fallback model's
  // motion of the same pair, in the configured decoding; `cross_checked` says it ran (0 otherwise).
  double delta_d_cross_check = 0.0, delta_theta_cross_check = 0.0;
  bool cross_checked = false;
  // The terrain check (OdometerConfig::terrain_check): ICP's motion on the pair's terrain-free
  // layers, started where the refinement's was; `terrain_checked` says it ran (0 otherwise).
  double delta_d_terrain_check = 0.0, delta_theta_terrain_check = 0.0;
  bool terrain_checked = false;
  // The networks read the pair's terrain-free layers (OdometerConfig::network_scan), and the
  // refinement matched them (refinement_scan): what each chose for this pair.
  bool network_terrain_free = false, refinement_terrain_free = false;
  // ICP did not converge on the terrain-free layers and matched the layers instead
  // (OdometerConfig::refinement_layer_fallback; refinement_terrain_free is then false).
  bool refinement_fell_back = false;
  // Predicted standard deviations of delta_d and delta_theta as integrated (SpreadCalibration);
  // 0 when held.
  double translation_spread_m = 0.0;
  double rotation_spread_rad = 0.0;
  // The heads' ordinal spreads in their units (ordinal_spread x bin width), what the calibration scales.
  double translation_ordinal_spread_m = 0.0, rotation_ordinal_spread_rad = 0.0;
  double confidence = 0.0;   // spread_confidence of the two, (0, 1]; 0 when held or motion_out_of_range
  Pose pose;                 // integrated (docs/spec.md §7) since construction / reset(), KITTI camera frame
  double x = 0.0, z = 0.0, theta = 0.0;  // the planar state of `pose`
  double inference_ms = 0.0; // pre-processing + network (+ ICP) of this call
  std::size_t laser_bins_filled = 0;  // this frame's layer: bins with a return (0 without a scan that pre-processed)
  bool estimated() const { return status != FrameStatus::held; }
};

// soft: docs/spec.md §6; hard: the paper's; flat_prior: Δd with the training label prior divided out when
// the model's file holds one (weight format 3, head_translation.log_prior), Δθ soft (ordinal.hpp).
enum class Decoding : std::uint8_t { soft = 0, hard = 1, flat_prior = 2 };

// none: the network's motion as decoded; icp: each frame that uses the laser (status fusion or
// laser_only) is matched by ICP started from the network's motion, and ICP's motion is used where
// the two agree within the heads' spreads (scan_refinement.hpp; one thread; its cost:
// docs/performance.md).
// Only for models of the spec's 3601-bin layer (laser_length 3601): others run unrefined
// (Odometer::refines() says which).
enum class Refinement : std::uint8_t { none = 0, icp = 1 };

// Which laser layer a reader takes: the refinement's ICP (OdometerConfig::refinement_scan) or the
// networks (OdometerConfig::network_scan). layer: the pre-processed layer (laser_scan.hpp, steps
// 1-4); terrain_free: the same layer without the returns that the rings beside it show to be
// terrain (step 5: where the road climbs or dips against the car the layer hits the ground and the
// banks, which move with the car and read as a shorter motion). A one-ring scan, or ranges given
// pre-processed, has nothing to tell terrain by: its terrain-free layer is the layer.
// terrain_free_where_terrain: the terrain-free layers of a pair where the terrain holds at least
// OdometerConfig::terrain_free_min_share of either frame's layer returns, the layers otherwise (the
// test also takes some real returns for terrain, a loss where there is little terrain to remove).
enum class LayerScan : std::uint8_t { layer = 0, terrain_free = 1, terrain_free_where_terrain = 2 };

// The predicted standard deviations (Estimate::translation_spread_m, rotation_spread_rad), per
// coordinate: sigma = hypot(a * s, b * delta_d), s the head's ordinal spread in its unit
// (ordinal_spread x bin width), delta_d the distance integrated (errors grow with speed), with a
// pair (a, b) for where the motion came from, fitted on the validation and development worlds by
// experiments/calibrate_spreads.py --widened so that +-2 sigma of the spread as reported (the
// widening below included) covers 95 % of all their frames, the b kept being the one whose worst
// world is best covered, with the default's terrain-free layers where there is terrain
// (docs/embedding.md). A coordinate at an edge of its head
// (motion_out_of_range) has no spread to scale: its deviation is out_of_range_fraction of the
// motion integrated.
struct SpreadCalibration {
  // origin network: a (dimensionless), b (m per m of delta_d; rad per m)
  double network_translation = 1.002, network_translation_per_m = 0.04;
  double network_rotation = 0.787, network_rotation_per_m = 0.0006;
  // origin icp: the refinement
  double icp_translation = 0.409, icp_translation_per_m = 0.01;
  double icp_rotation = 0.519, icp_rotation_per_m = 0.0004;
  double out_of_range_fraction = 0.25;
  // A contested frame: ICP converged but the refinement's gate kept the network's motion. Neither
  // motion is known to be the right one, so each spread is at least this share of the distance
  // between the two (0.5: +-2 sigma reaches the other motion; 0: off).
  double contested_share = 0.5;
  // A cross-checked frame (OdometerConfig::cross_check): each spread is at least its share of the
  // distance between the laser model's motion and the one integrated (0.5: +-2 sigma reaches the
  // laser model's reading; 0: off). Rotation only by default: on the validation worlds the laser
  // model's heading made the confidence rank the wrong frames better, its distance made it rank
  // them worse on the fast highway (docs/results.md, "The cross-check").
  double cross_check_translation_share = 0.0, cross_check_rotation_share = 0.5;
  // A terrain-checked frame (OdometerConfig::terrain_check): each spread is at least this share of
  // the distance between the terrain-free layers' ICP motion and the one integrated (0: off).
  double terrain_check_share = 0.5;
  // Estimate::confidence = spread_confidence(sigma_d, sigma_theta, these): 0.5 at these deviations.
  double confidence_scale_m = 0.05, confidence_scale_rad = 0.001;
};

struct OdometerConfig {
  // The main model (any kind), from a file or from a caller's buffer (read at construction, not kept).
  std::string model_path;
  std::span<const std::uint8_t> model_bytes;
  // Optional fallbacks for a fusion main model: used when only their sensor is usable.
  std::string laser_fallback_path, camera_fallback_path;
  std::span<const std::uint8_t> laser_fallback_bytes, camera_fallback_bytes;

  NetworkOptions network;            // threads, kernel path, precision (shared by every model)
  Decoding decoding = Decoding::flat_prior;  // = soft for a file without a prior
  Refinement refinement = Refinement::icp;
  // What the refinement's ICP matches, and what the networks read (every model and fallback
  // alike). Both default to the terrain-free layers where there is terrain: chosen on the 16-ring
  // validation worlds, where it cut the relief worlds' drift by 40 % and the turns' by 25 %, and
  // cost the city and fast groups at most 1.5 % (docs/results.md, "The networks on the
  // terrain-free layer"). The shipped models were trained on one-ring layers, terrain included.
  LayerScan refinement_scan = LayerScan::terrain_free_where_terrain;
  LayerScan network_scan = LayerScan::terrain_free_where_terrain;
  // Where ICP on the terrain-free layers does not converge (the terrain removed left fewer than 10
  // points or correspondences), the refinement matches the layers from the same start, gated as
  // any match; without it such a frame keeps the network's motion. On the fast highway of the
  // development worlds ICP failed so on up to 15 % of the frames (docs/results.md, "The layers
  // where the terrain-free layers are too sparse").
  bool refinement_layer_fallback = true;
  double terrain_free_min_share = 0.2;  // LayerScan::terrain_free_where_terrain
  ScanRefinementOptions scan_refinement;     // the gate (its defaults are the measured ones)
  IcpOptions icp;
  std::size_t camera_width = 1241, camera_height = 376;  // the raw image size (KITTI's image_2)
  std::size_t max_laser_points = 262144;                // bigger scans are refused (laser_invalid)
  LaserOptions laser;                                   // the layer (default: nearest 0°)
  // Fewer filled bins (of 3601): laser_invalid, the camera fallback runs. Below every clean frame of
  // the validation and development worlds (even an open highway, with few bins filled, which the
  // laser still reads better than the camera) and above a scan of a few dozen points, which the
  // laser path reads far worse than the camera (docs/embedding.md).
  std::size_t min_laser_bins = 30;
  // A scan of points more than this share of which are non-finite is laser_implausible: a sensor
  // delivers a return or nothing, so NaN points are corruption. A driver that marks no-return points
  // with NaN (an organised cloud) should drop them first, or raise this.
  double max_non_finite_fraction = 0.1;
  // The sensors' period. A pair up to 1.5 periods apart is consecutive; up to
  // max_missing_frames + 1.5 periods it spans missing frames and is still estimated (fault
  // frames_missing; the models learnt frame strides 1 and 2); further apart: timestamp_gap.
  double frame_period_s = 0.1;
  std::size_t timestamp_restart_after = 3;  // fault::timestamp_restart
  std::size_t max_missing_frames = 1;
  // Out of range (fault::motion_out_of_range): a head whose mass in its top class, or in its bottom
  // class, is at least this (ordinal_edges). The translation head's bottom class at lo <= 0 holds
  // the stops, which are inside the range: only its top edge counts.
  double edge_probability = 0.5;
  // What ICP may report for a motion_out_of_range frame, per second of the pair: beyond these it
  // is implausible for a road vehicle and not used.
  double max_speed_mps = 70.0;          // 252 km/h
  double max_yaw_rate_rad_s = 3.14159;  // 180 deg/s
  // Frozen camera (fault::camera_frozen): the model-size image differs from the previous one by at
  // most this mean absolute difference (levels of 255; 0 = byte-identical only) while the median
  // range change of the bins both scans filled is at least frozen_camera_min_laser_change_m. A
  // real camera's noise alone differs by more than the default; the simulator's stopped frames
  // differ by more too, and their scans change by less than the default laser change (validation
  // worlds; docs/embedding.md).
  // Without a usable laser pair a frozen camera cannot be told from a still scene: not flagged.
  double frozen_camera_max_difference = 0.005;
  double frozen_camera_min_laser_change_m = 0.06;
  SpreadCalibration spread_calibration;
  // On a fusion frame, the laser fallback model (when one is loaded) reads the same laser pair too:
  // a second opinion from a network that does not see the camera. Its motion is not integrated;
  // where its heading differs from the one integrated, the rotation spread widens to reach it
  // (SpreadCalibration::cross_check_rotation_share) and the confidence drops. Costs the laser model's
  // inference on every fusion frame (docs/embedding.md, "Cross-check").
  bool cross_check = true;
  // Where the refinement matches a pair's layers (not their terrain-free layers) and either frame has
  // terrain returns (laser_scan.hpp, step 5), ICP matches the pair's terrain-free layers too, from
  // the refinement's start. Its motion is not integrated; the spreads widen to reach it
  // (SpreadCalibration::terrain_check_share): on a grade the terrain pulls the layers' match short,
  // and the network's reading with it. Costs a second ICP on such frames (docs/embedding.md). On the
  // 16-ring validation worlds it raised the relief worlds' Δd coverage from 85 % to 92 % and the
  // confidence's ranking of their wrong frames, and moved no motion (docs/results.md).
  bool terrain_check = true;
  // Standstill (MotionOrigin::standstill): on a cross-checked frame whose camera image changed by at
  // most standstill_max_image_change (block_mean_change: levels of 255 over 8 x 8 block means) and
  // whose laser model reads at most standstill_max_laser_m, the car stands: zero motion is integrated
  // whatever the fusion model read, with the network's spreads at zero distance. Both sensors must
  // agree, so a still image from a moving car (a blocked lens) is not a stop. Needs the cross-check.
  // Thresholds chosen on the validation worlds (docs/embedding.md, "Standstill").
  bool standstill = true;
  double standstill_max_image_change = 0.4;
  double standstill_max_laser_m = 0.2;
};

class Odometer {
 public:
  explicit Odometer(const OdometerConfig& config);
  // The same, but a failure is returned in `error` (and nullptr), never thrown.
  static std::unique_ptr<Odometer> create(const OdometerConfig& config, std::string& error) noexcept;
  ~Odometer();
  Odometer(const Odometer&) = delete;
  Odometer& operator=(const Odometer&) = delete;

  // One frame. noexcept, allocation-free, no I/O; see the header comment and docs/embedding.md.
  Estimate push(const SensorFrame& frame) noexcept;
  // Forget the previous frame and restart the pose at the identity.
  void reset() noexcept;

  const ModelConfig& model() const;  // the main model's configuration
  bool has_laser_fallback() const;
  bool has_camera_fallback() const;
  bool refines() const;  // Refinement::icp and a 3601-bin laser model
  std::size_t memory_bytes() const;  // buffers owned (networks excluded)

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace fusion
