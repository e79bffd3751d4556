// `fusion run icp`: the scan-matching baseline as a MotionSource (motion_source.hpp). Each pair's
// pre-processed laser layers go through point-to-line ICP started from the previous motion; with too
// few points the previous motion is held rather than a jump. Integrated with the spec §7 integrator.
#include <chrono>
#include <utility>
#include <vector>

#include "fusion/odometer/icp_2d.hpp"
#include "fusion/odometer/planar_motion.hpp"
#include "fusion/odometer/laser_scan.hpp"
#include "motion_source.hpp"

namespace fusion::cli {
namespace {

class IcpMotionSource final : public MotionSource {
 public:
  explicit IcpMotionSource(const RunOptions& o) : sequence_(o.sequence), poses_path_(o.poses) { options_.layer = o.layer; }

  SequenceOptions needs() const override {
    SequenceOptions so;
    so.require_scans = true;
    so.poses_path = poses_path_;
    return so;
  }
  void start(const KittiSequence& seq) override {
    seq_ = &seq;
    prev_ = preprocess_scan(seq.read_scan(0).xyzr, options_).ranges;
  }
  PairResult step(std::size_t i) override {
    curr_ = preprocess_scan(seq_->read_scan(i).xyzr, options_).ranges;
    const auto t0 = std::chrono::steady_clock::now();
    const IcpResult m = icp_.match(prev_, curr_, last_);
    if (m.ok) last_ = m;
    PairResult r;
    r.d = r.d_hard = r.d_soft = r.d_flat_prior = last_.motion.delta_d;
    r.theta = r.theta_hard = r.theta_soft = last_.motion.delta_theta;
    r.push_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::swap(prev_, curr_);
    r.pose = integrator_.step(PlanarMotion{r.d_soft, r.theta_soft});
    return r;
  }
  void describe(nlohmann::json& j) const override {
    j["model_kind"] = "icp";
    j["kernel_path"] = "none";
    j["unreadable_files"] = {{"scans", 0}, {"images", 0}, {"first_error", ""}};
  }
  std::string header(const KittiSequence& seq) const override {
    return sequence_ + ": " + std::to_string(seq.size()) + " frames, ICP baseline (point-to-line, laser layer)";
  }

 private:
  std::string sequence_, poses_path_;
  LaserOptions options_;
  const KittiSequence* seq_ = nullptr;
  std::vector<float> prev_, curr_;  // pre-processed layers [kLaserBins]
  Icp2d icp_;
  IcpResult last_;
  PlanarIntegrator integrator_;
};

}  // namespace

std::unique_ptr<MotionSource> make_icp_source(const RunOptions& o) { return std::make_unique<IcpMotionSource>(o); }

}  // namespace fusion::cli
