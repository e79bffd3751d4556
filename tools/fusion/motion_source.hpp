// Where `fusion run` gets each frame pair's motion: one interface, two implementations.
//
//   NetworkMotionSource  a weight file through the embedding API (fusion::Odometer: pre-processing,
//                        the engine, the fallbacks, the docs/spec.md §7 integration)
//   IcpMotionSource      the classical baseline (odometry/icp_2d.hpp: point-to-line ICP on the same
//                        laser layer), integrated the same way
//
// run_command.cpp opens the sequence with what the source needs(), calls start() on frame 0, step(i)
// for each pair (i - 1, i), and writes the rows, poses and summary; a source adds its own fields to
// the summary (describe) and its header line.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "fusion/data/kitti_sequence.hpp"
#include "fusion/odometer.hpp"  // SpreadCalibration: the options' defaults
#include "fusion/odometer/pose.hpp"

namespace fusion::cli {

struct RunOptions {
  std::string weights, sequence, out, precision = "f32", conv = "auto", decode = "flat-prior", refine = "icp", poses, laser_fallback, camera_fallback;
  int threads = 2;
  int layer = -1;
  int min_laser_bins = 30;                      // OdometerConfig::min_laser_bins (its default)
  std::string refine_scan = "where-terrain";    // OdometerConfig::refinement_scan: layer, terrain-free or where-terrain (its default)
  std::string network_scan = "where-terrain";   // OdometerConfig::network_scan: the same choices
  double frame_period = 0.1;                    // OdometerConfig::frame_period_s (its default)
  double contested_share = SpreadCalibration{}.contested_share;
  std::string cross_check = "on";               // OdometerConfig::cross_check: on (its default) or off
  std::string terrain_check = "on";             // OdometerConfig::terrain_check: on (its default) or off
  std::string refine_fallback = "on";           // OdometerConfig::refinement_layer_fallback: on (its default) or off
  std::string deskew = IcpOptions{}.deskew ? "on" : "off";  // IcpOptions::deskew, for the refinement and the baselines
  double cross_check_translation_share = SpreadCalibration{}.cross_check_translation_share;
  double cross_check_rotation_share = SpreadCalibration{}.cross_check_rotation_share;
  std::string standstill = "on";                // OdometerConfig::standstill: on (its default) or off
  double standstill_max_image_change = OdometerConfig{}.standstill_max_image_change;
  double standstill_max_laser_m = OdometerConfig{}.standstill_max_laser_m;
  std::string amx = "on";                                 // NetworkOptions::amx: on (its default) or off
  bool json = false;
  bool strict = false;  // an unreadable scan or image stops the run (default: that frame goes in without it)
  bool icp_gate = false;           // icp: the gated baseline (scan_odometry.hpp)
  std::string icp_scan = "layer";  // icp: layer or all-rings (the obstacle scan)
};

// One frame pair's result, as frames.csv has it.
struct PairResult {
  double d = 0, theta = 0;  // the integrated motion (--decode)
  double d_hard = 0, d_soft = 0, d_flat_prior = 0, theta_hard = 0, theta_soft = 0;
  double spread_t = 0, spread_r = 0, confidence = 1;
  double ordinal_spread_t = 0, ordinal_spread_r = 0;  // a network source: the heads' own, before calibration
  // A network source: its motion before refinement, ICP's started from it, and which one d / theta is.
  bool network = false, refined = false;
  double d_network = 0, theta_network = 0, d_icp = 0, theta_icp = 0, sigma_d_icp = 0, sigma_theta_icp = 0;
  // A network source's cross-check (OdometerConfig::cross_check): the laser model's motion of the pair.
  bool cross_checked = false;
  double d_cross_check = 0, theta_cross_check = 0;
  std::string status = "icp", faults = "none", origin = "icp";
  double push_ms = 0;  // pre-processing + inference (network) or matching (ICP)
  std::size_t laser_bins = 0;  // the frame's layer: bins with a return (a network source; 0 otherwise)
  Pose pose;           // the integrated pose of frame i
};

class MotionSource {
 public:
  virtual ~MotionSource() = default;
  // The sensors the sequence must have (and its poses file), before it is opened.
  virtual SequenceOptions needs() const = 0;
  virtual void start(const KittiSequence& seq) = 0;  // frame 0
  virtual PairResult step(std::size_t i) = 0;        // frames (i - 1, i)
  // model_kind, kernel_path, frames_by_status, unreadable_files.
  virtual void describe(nlohmann::json& summary) const = 0;
  // The first line of the printed report, and any line after the latency.
  virtual std::string header(const KittiSequence& seq) const = 0;
  virtual std::string footer() const { return {}; }
};

std::unique_ptr<MotionSource> make_network_source(const RunOptions& o);
std::unique_ptr<MotionSource> make_icp_source(const RunOptions& o);

}  // namespace fusion::cli
