// `fusion run WEIGHTS`: a weight file as a MotionSource (motion_source.hpp), through the embedding API
// (fusion::Odometer: the same pre-processing as `fusion prep`, the engine, the fallbacks, the docs/spec.md §7
// integration). A frame whose file cannot be read (a scan whose size is not a multiple of 16 bytes,
// a corrupt PNG, an image of neither the sequence's camera size nor the model's, refused from its
// header before decoding) goes in without that sensor, counted, and the Odometer decides; with
// --strict the read error stops the run. The camera's raw size is the size most of the sequence's
// image headers declare, not frame 0's.
#include <algorithm>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

#include "fusion/data/data_error.hpp"
#include "fusion/model/network.hpp"
#include "fusion/odometer.hpp"
#include "fusion/data/camera_image.hpp"
#include "fusion/odometer/laser_scan.hpp"
#include "motion_source.hpp"

namespace fusion::cli {
namespace {

// --refine-scan / --network-scan (the CLI checked the spelling) -> OdometerConfig's choice.
LayerScan layer_scan(const std::string& name) {
  return name == "terrain-free" ? LayerScan::terrain_free : name == "where-terrain" ? LayerScan::terrain_free_where_terrain : LayerScan::layer;
}

class NetworkMotionSource final : public MotionSource {
 public:
  explicit NetworkMotionSource(const RunOptions& o) : sequence_(o.sequence), poses_path_(o.poses), precision_(o.precision),
                                                      decode_(o.decode), refine_scan_(o.refine_scan), network_scan_(o.network_scan),
                                                      threads_(o.threads) {
    oc_.model_path = o.weights;
    oc_.laser_fallback_path = o.laser_fallback;
    oc_.camera_fallback_path = o.camera_fallback;
    oc_.network = NetworkOptions{o.threads, false, Isa::sse2, parse_precision(o.precision), parse_conv_selection(o.conv),
                                  o.amx == "on"};
    oc_.decoding = o.decode == "soft" ? Decoding::soft : o.decode == "hard" ? Decoding::hard : Decoding::flat_prior;
    oc_.laser.layer = o.layer;
    oc_.refinement = o.refine == "none" ? Refinement::none : Refinement::icp;
    oc_.refinement_scan = layer_scan(o.refine_scan);
    oc_.network_scan = layer_scan(o.network_scan);
    oc_.min_laser_bins = std::size_t(o.min_laser_bins);
    oc_.frame_period_s = o.frame_period;
    oc_.spread_calibration.contested_share = o.contested_share;
    oc_.spread_calibration.cross_check_translation_share = o.cross_check_translation_share;
    oc_.spread_calibration.cross_check_rotation_share = o.cross_check_rotation_share;
    oc_.cross_check = o.cross_check == "on";
    oc_.terrain_check = o.terrain_check == "on";
    oc_.refinement_layer_fallback = o.refine_fallback == "on";
    oc_.icp.deskew = o.deskew == "on";
    oc_.standstill = o.standstill == "on";
    oc_.standstill_max_image_change = o.standstill_max_image_change;
    oc_.standstill_max_laser_m = o.standstill_max_laser_m;
    strict_ = o.strict;
    // Only the model's needs are read here; the Odometer is built once the image size is known.
    const Network probe = Network::load(o.weights, oc_.network);
    config_ = probe.config();
    isa_ = std::string(isa_name(kernel_path_isa(probe.kernels())));
    if (config_.has_laser() && config_.laser_length != kLaserBins)
      throw std::invalid_argument(o.weights + ": laser_length: expected " + std::to_string(kLaserBins) +
                                  " (the pre-processing's bins) to run on a sequence, found " +
                                  std::to_string(config_.laser_length));
    need_scans_ = config_.has_laser() || !o.laser_fallback.empty();
    need_images_ = config_.has_camera() || !o.camera_fallback.empty();
  }

  SequenceOptions needs() const override {
    SequenceOptions so;
    so.require_scans = need_scans_;
    so.require_images = need_images_;
    so.poses_path = poses_path_;
    so.check_scan_sizes = strict_;
    return so;
  }
  void start(const KittiSequence& seq) override {
    seq_ = &seq;
    if (need_images_) {
      const ImageSize raw = camera_size(seq);
      oc_.camera_width = raw.width;
      oc_.camera_height = raw.height;
      accepted_sizes_ = {raw, ImageSize{config_.camera_width, config_.camera_height}};
    }
    if (need_scans_ && oc_.laser.layer >= 0) check_layer(seq);
    const bool has_scan = need_scans_ && read_scan(0);
    const bool has_image = need_images_ && read_image(0);
    odometer_ = std::make_unique<Odometer>(oc_);
    odometer_->push(frame(0, has_scan, has_image));
  }
  PairResult step(std::size_t i) override {
    const bool has_scan = need_scans_ && read_scan(i);
    const bool has_image = need_images_ && read_image(i);
    const Estimate e = odometer_->push(frame(i, has_scan, has_image));
    PairResult r;
    r.d = e.delta_d;
    r.theta = e.delta_theta;
    r.d_hard = e.delta_d_hard;
    r.d_flat_prior = e.delta_d_flat_prior;
    r.theta_hard = e.delta_theta_hard;
    r.d_soft = e.delta_d_soft;
    r.theta_soft = e.delta_theta_soft;
    r.network = true;
    r.refined = e.refined;
    r.d_network = e.delta_d_network;
    r.theta_network = e.delta_theta_network;
    r.d_icp = e.delta_d_icp;
    r.theta_icp = e.delta_theta_icp;
    r.sigma_d_icp = e.sigma_d_icp;
    r.sigma_theta_icp = e.sigma_theta_icp;
    r.cross_checked = e.cross_checked;
    r.d_cross_check = e.delta_d_cross_check;
    r.theta_cross_check = e.delta_theta_cross_check;
    r.spread_t = e.translation_spread_m;
    r.spread_r = e.rotation_spread_rad;
    r.ordinal_spread_t = e.translation_ordinal_spread_m;
    r.ordinal_spread_r = e.rotation_ordinal_spread_rad;
    r.confidence = e.confidence;
    r.status = std::string(frame_status_name(e.status));
    r.origin = std::string(motion_origin_name(e.origin));
    r.laser_bins = e.laser_bins_filled;
    char text[1024];  // every fault name fits (describe_faults truncates, never overflows)
    describe_faults(e.faults, text);
    r.faults = text;
    r.push_ms = e.inference_ms;
    r.pose = e.pose;
    ++status_count_[int(e.status)];
    ++origin_count_[int(e.origin)];
    if (e.refined) ++refined_count_;
    if (e.cross_checked) ++cross_checked_count_;
    if (e.terrain_checked) ++terrain_checked_count_;
    if (e.refinement_fell_back) ++fell_back_count_;
    if (e.network_terrain_free) ++network_terrain_free_count_;
    if (e.faults & fault::motion_out_of_range) {
      ++out_of_range_count_;
      if (e.origin == MotionOrigin::icp) ++out_of_range_icp_;
    }
    if (e.faults & fault::frames_missing) ++frames_missing_count_;
    if (e.faults & fault::timestamp_gap) ++gap_count_;
    return r;
  }
  void describe(nlohmann::json& j) const override {
    j["model_kind"] = std::string(model_kind_name(config_.kind));
    j["kernel_path"] = isa_;
    j["frames_by_status"] = {{"fusion", status_count_[0]}, {"laser_only", status_count_[1]},
                             {"camera_only", status_count_[2]}, {"held", status_count_[3]}};
    j["refinement"] = odometer_ && odometer_->refines() ? "icp" : "none";
    j["refinement_scan"] = refine_scan_;
    j["deskew"] = oc_.icp.deskew;
    j["network_scan"] = network_scan_;
    j["frames_network_terrain_free"] = network_terrain_free_count_;
    j["frames_refined"] = refined_count_;
    j["frames_cross_checked"] = cross_checked_count_;
    j["frames_terrain_checked"] = terrain_checked_count_;
    j["frames_refinement_fell_back"] = fell_back_count_;
    j["frames_by_origin"] = {{"none", origin_count_[0]}, {"network", origin_count_[1]}, {"icp", origin_count_[2]},
                             {"constant_velocity", origin_count_[3]}, {"standstill", origin_count_[4]}};
    j["frames_out_of_range"] = out_of_range_count_;
    j["frames_across_missing_frames"] = frames_missing_count_;
    j["frames_after_timestamp_gap"] = gap_count_;
    j["unreadable_files"] = {{"scans", unreadable_scans_}, {"images", unreadable_images_}, {"first_error", first_error_}};
  }
  std::string header(const KittiSequence& seq) const override {
    return sequence_ + ": " + std::to_string(seq.size()) + " frames, " + std::string(model_kind_name(config_.kind)) +
           " model on " + isa_ + " (" + precision_ + ", " + std::to_string(threads_) + " threads), " + decode_ + " decoding" +
           (odometer_ && odometer_->refines() ? ", ICP refinement" : "");
  }
  std::string footer() const override {
    return "frames by status: fusion " + std::to_string(status_count_[0]) + ", laser_only " + std::to_string(status_count_[1]) +
           ", camera_only " + std::to_string(status_count_[2]) + ", held " + std::to_string(status_count_[3]) +
           "; refined by ICP " + std::to_string(refined_count_) + "; cross-checked " + std::to_string(cross_checked_count_) +
           "; terrain-checked " + std::to_string(terrain_checked_count_) + "; out of range " + std::to_string(out_of_range_count_) +
           " (ICP " + std::to_string(out_of_range_icp_) +
           ", constant velocity " + std::to_string(origin_count_[3]) + "); standstill " + std::to_string(origin_count_[4]) +
           "; across a missing frame " +
           std::to_string(frames_missing_count_) + ", after a gap (held) " + std::to_string(gap_count_) +
           (unreadable_scans_ + unreadable_images_ > 0 ? " (unreadable files: see summary.json)" : "");
  }

 private:
  // The raw camera size: the one most image headers declare (1241 x 376, KITTI's, when none can be
  // read), so that one bad image, frame 0's included, cannot set it.
  static ImageSize camera_size(const KittiSequence& seq) {
    std::map<std::pair<std::size_t, std::size_t>, std::size_t> votes;
    for (std::size_t i = 0; i < seq.size(); ++i) {
      try {
        const ImageSize s = read_png_size(seq.image_path(i));
        ++votes[{s.width, s.height}];
      } catch (const DataError&) {
      }
    }
    if (votes.empty()) return {1241, 376};
    const auto best = std::max_element(votes.begin(), votes.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
    return {best->first.first, best->first.second};
  }

  // --layer N beyond the rings of the first readable scan would hold every frame (laser_invalid):
  // refused before the run.
  void check_layer(const KittiSequence& seq) const {
    for (std::size_t i = 0; i < seq.size() && i < 10; ++i) {
      PointCloud scan;
      try {
        scan = seq.read_scan(i);
      } catch (const DataError&) {
        continue;
      }
      const std::size_t rings = preprocess_scan(scan.xyzr, LaserOptions{}).stats.rings.size();
      if (std::size_t(oc_.laser.layer) >= rings)
        throw std::invalid_argument("--layer " + std::to_string(oc_.laser.layer) + ": expected a ring of the scans (0.." +
                                    std::to_string(rings == 0 ? 0 : rings - 1) + "), found " + seq.scan_path(i) + " has " +
                                    std::to_string(rings) + " rings");
      return;
    }
  }

  // A file that cannot be read leaves that sensor absent for the frame (counted); --strict stops.
  template <class Read>
  bool read_or_count(Read read, std::size_t& unreadable) {
    try {
      read();
      return true;
    } catch (const DataError& e) {
      if (strict_) throw;
      ++unreadable;
      if (first_error_.empty()) first_error_ = e.what();
      return false;
    }
  }
  bool read_scan(std::size_t i) {
    return read_or_count([&] { points_ = seq_->read_scan(i).xyzr; }, unreadable_scans_);
  }
  bool read_image(std::size_t i) {
    return read_or_count([&] { image_ = read_png(seq_->image_path(i), nullptr, accepted_sizes_); }, unreadable_images_);
  }
  SensorFrame frame(std::size_t i, bool has_scan, bool has_image) const {
    SensorFrame f;
    f.timestamp_s = seq_->has_times() ? seq_->times()[i] : 0.1 * double(i);
    if (has_scan) f.laser = LaserScanView::points(points_);
    if (has_image) f.camera = CameraImageView{image_.pixels.data(), image_.width, image_.height, 0};
    return f;
  }

  std::string sequence_, poses_path_, precision_, decode_, refine_scan_, network_scan_;
  std::size_t refined_count_ = 0;
  std::size_t cross_checked_count_ = 0;
  std::size_t terrain_checked_count_ = 0;
  std::size_t fell_back_count_ = 0;
  std::size_t network_terrain_free_count_ = 0;  // pairs whose networks read the terrain-free layers
  int threads_;
  OdometerConfig oc_;
  ModelConfig config_;
  std::string isa_;
  bool strict_ = false, need_scans_ = false, need_images_ = false;
  std::vector<ImageSize> accepted_sizes_;
  const KittiSequence* seq_ = nullptr;
  std::unique_ptr<Odometer> odometer_;
  std::vector<float> points_;
  RgbImage image_;
  std::size_t status_count_[4] = {};
  std::size_t origin_count_[5] = {};
  std::size_t out_of_range_count_ = 0, out_of_range_icp_ = 0, frames_missing_count_ = 0, gap_count_ = 0;
  std::size_t unreadable_scans_ = 0, unreadable_images_ = 0;
  std::string first_error_;
};

}  // namespace

std::unique_ptr<MotionSource> make_network_source(const RunOptions& o) { return std::make_unique<NetworkMotionSource>(o); }

}  // namespace fusion::cli
