// `fusion run icp`: the scan-matching baselines as a MotionSource (motion_source.hpp).
//   plain (default)  each pair's laser layers through point-to-line ICP started from the previous
//                    motion; a failed match holds the previous motion
//   --icp-gate       the baseline an engineer would run (scan_odometry.hpp): the constant-velocity
//                    prior over the pair's time, a plausibility gate that falls back to the prior,
//                    re-initialisation after a run of rejected pairs
//   --icp-scan terrain-free  ICP on the layer without its terrain returns (laser_scan.hpp, step 5)
//   --icp-scan all-rings  ICP on the obstacle scan of every ring (obstacle_scan.hpp) instead of the
//                    one layer the networks see
// Integrated with the docs/spec.md §7 integrator. A scan that cannot be read is counted and its pairs take
// the previous motion (plain) or the prior (gated); --strict stops instead.
#include <chrono>
#include <utility>
#include <vector>

#include "fusion/data/data_error.hpp"
#include "fusion/odometer/icp_2d.hpp"
#include "fusion/odometer/laser_scan.hpp"
#include "fusion/odometer/obstacle_scan.hpp"
#include "fusion/odometer/planar_motion.hpp"
#include "fusion/odometer/scan_odometry.hpp"
#include "motion_source.hpp"

namespace fusion::cli {
namespace {

IcpOptions icp_options(const RunOptions& o) {
  IcpOptions io;
  io.deskew = o.deskew == "on";
  return io;
}

ScanOdometryOptions scan_odometry_options(const RunOptions& o) {
  ScanOdometryOptions so;
  so.icp = icp_options(o);
  so.sweep_period_s = o.frame_period;
  return so;
}

class IcpMotionSource final : public MotionSource {
 public:
  explicit IcpMotionSource(const RunOptions& o)
      : sequence_(o.sequence), poses_path_(o.poses), gated_(o.icp_gate), all_rings_(o.icp_scan == "all-rings"), terrain_free_(o.icp_scan == "terrain-free"),
        strict_(o.strict), frame_period_(o.frame_period), icp_(icp_options(o)), odometry_(scan_odometry_options(o)) {
    options_.layer = o.layer;
  }

  SequenceOptions needs() const override {
    SequenceOptions so;
    so.require_scans = true;
    so.poses_path = poses_path_;
    so.check_scan_sizes = strict_;
    return so;
  }
  void start(const KittiSequence& seq) override {
    seq_ = &seq;
    prev_.assign(kLaserBins, 0.0f);
    curr_.assign(kLaserBins, 0.0f);
    prev_ok_ = read(0, prev_);
  }
  PairResult step(std::size_t i) override {
    const bool ok = read(i, curr_);
    const double dt = seq_->has_times() ? seq_->times()[i] - seq_->times()[i - 1] : frame_period_;
    const auto t0 = std::chrono::steady_clock::now();
    PairResult r;
    PlanarMotion motion = last_.motion;
    if (gated_) {
      // An unreadable scan: the prior (the velocity over dt), as for a rejected match.
      if (ok && prev_ok_) {
        const ScanOdometryStep s = odometry_.step(prev_, curr_, dt);
        motion = s.motion;
        if (s.outcome == ScanMatchOutcome::prior) r.origin = "constant_velocity";
        ++outcomes_[int(s.outcome)];
      } else {
        motion = PlanarMotion{last_velocity_.delta_d * dt, last_velocity_.delta_theta * dt};
        r.origin = "constant_velocity";
        ++outcomes_[int(ScanMatchOutcome::prior)];
      }
      if (dt > 0.0) last_velocity_ = PlanarMotion{motion.delta_d / dt, motion.delta_theta / dt};
    } else if (ok && prev_ok_) {
      const IcpResult m = icp_.match(prev_, curr_, last_, frame_period_ / dt);
      if (m.ok) last_ = m;
      motion = last_.motion;
    }
    r.d = r.d_hard = r.d_soft = r.d_flat_prior = motion.delta_d;
    r.theta = r.theta_hard = r.theta_soft = motion.delta_theta;
    r.push_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::swap(prev_, curr_);
    prev_ok_ = ok;
    r.pose = integrator_.step(motion);
    return r;
  }
  void describe(nlohmann::json& j) const override {
    j["model_kind"] = "icp";
    j["kernel_path"] = "none";
    j["icp_gate"] = gated_;
    j["deskew"] = icp_.options().deskew;
    j["icp_scan"] = all_rings_ ? "all-rings" : terrain_free_ ? "terrain-free" : "layer";
    if (gated_)
      j["pairs_by_outcome"] = {{"matched", outcomes_[0]}, {"prior", outcomes_[1]}, {"reinitialised", outcomes_[2]}};
    j["unreadable_files"] = {{"scans", unreadable_}, {"images", 0}, {"first_error", first_error_}};
  }
  std::string header(const KittiSequence& seq) const override {
    return sequence_ + ": " + std::to_string(seq.size()) + " frames, ICP baseline (point-to-line, " +
           (all_rings_ ? "obstacle scan of every ring" : terrain_free_ ? "terrain-free laser layer" : "laser layer") +
           (gated_ ? ", constant-velocity prior, plausibility gate, re-initialisation)" : ", from the previous motion)");
  }
  std::string footer() const override {
    if (!gated_) return {};
    return "pairs matched " + std::to_string(outcomes_[0]) + ", on the prior " + std::to_string(outcomes_[1]) +
           ", re-initialised " + std::to_string(outcomes_[2]);
  }

 private:
  // Frame i's scan -> out (the layer or the obstacle scan); false when it cannot be read.
  bool read(std::size_t i, std::vector<float>& out) {
    try {
      const PointCloud scan = seq_->read_scan(i);
      if (all_rings_)
        obstacle_scan(scan.xyzr, out, ObstacleScanOptions{});
      else if (terrain_free_)
        out = preprocess_scan(scan.xyzr, options_).terrain_free;
      else
        out = preprocess_scan(scan.xyzr, options_).ranges;
      return true;
    } catch (const DataError& e) {
      if (strict_) throw;
      ++unreadable_;
      if (first_error_.empty()) first_error_ = e.what();
      return false;
    }
  }

  std::string sequence_, poses_path_;
  bool gated_, all_rings_, terrain_free_, strict_;
  double frame_period_;
  LaserOptions options_;
  const KittiSequence* seq_ = nullptr;
  std::vector<float> prev_, curr_;  // [kLaserBins]: the layers or the obstacle scans
  bool prev_ok_ = false;
  Icp2d icp_;
  IcpResult last_;
  ScanOdometry odometry_;
  PlanarMotion last_velocity_;  // gated: m/s and rad/s of the last pair
  std::size_t outcomes_[3] = {};
  std::size_t unreadable_ = 0;
  std::string first_error_;
  PlanarIntegrator integrator_;
};

}  // namespace

std::unique_ptr<MotionSource> make_icp_source(const RunOptions& o) { return std::make_unique<IcpMotionSource>(o); }

}  // namespace fusion::cli
