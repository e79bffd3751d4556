// fusion eval GT.txt EST.txt [GT2 EST2 ...] [--json]: the KITTI odometry metrics (docs/spec.md §8) per
// sequence and pooled over every given pair, in the official (3D ground truth) and planar views,
// the per-frame sigma_r / sigma_t, and the 2D oracle of the same ground truth beside them.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "commands.hpp"
#include "fusion/data/kitti_metrics.hpp"
#include "fusion/data/pose_file.hpp"

namespace fusion::cli {
namespace {

struct EvalOptions {
  std::vector<std::string> files;
  bool json = false;
};

// No 100 m segment: no score (null and a note), never a 0.0 that reads as a perfect run.
nlohmann::json drift_json(const DriftScore& d) {
  if (d.segments == 0)
    return {{"t_rel_percent", nullptr}, {"r_rel_deg_per_100m", nullptr}, {"segments", 0},
            {"note", "not enough frames: the path is shorter than 100 m, no segment to score"}};
  return {{"t_rel_percent", d.t_rel}, {"r_rel_deg_per_100m", d.r_rel}, {"segments", d.segments}};
}

void run_eval(const EvalOptions& o) {
  if (o.files.size() % 2 != 0)
    throw std::invalid_argument("eval: expected pairs GT.txt EST.txt, found an odd count (" + std::to_string(o.files.size()) + ")");
  std::vector<SegmentError> all_official, all_planar, all_oracle;
  double sum_r = 0, sum_t = 0;
  std::size_t frames = 0;
  nlohmann::json j;
  j["sequences"] = nlohmann::json::array();
  if (!o.json)
    std::printf("%-28s %8s %8s | %8s %8s | %8s %8s | %7s %7s\n", "sequence (GT)", "t_rel%", "r_rel", "pl t_rel", "pl r_rel",
                "or t_rel", "or r_rel", "sigma_r", "sigma_t");
  auto print_row = [&](const std::string& name, const DriftScore& off, const DriftScore& pl, const DriftScore& orc,
                       double sr, double st) {
    if (o.json) return;
    auto cell = [](const DriftScore& d, bool rotation) {
      char buf[16];
      if (d.segments == 0) return std::string("-");  // no 100 m segment: no score, not a zero
      std::snprintf(buf, sizeof buf, "%.2f", rotation ? d.r_rel : d.t_rel);
      return std::string(buf);
    };
    std::printf("%-28s %8s %8s | %8s %8s | %8s %8s | %7.4f %7.4f\n", name.c_str(), cell(off, false).c_str(),
                cell(off, true).c_str(), cell(pl, false).c_str(), cell(pl, true).c_str(), cell(orc, false).c_str(),
                cell(orc, true).c_str(), sr, st);
  };
  for (std::size_t i = 0; i < o.files.size(); i += 2) {
    const std::vector<Pose> gt = read_kitti_poses(o.files[i]);
    const std::vector<Pose> est = read_kitti_poses(o.files[i + 1]);
    if (gt.size() != est.size())
      throw std::invalid_argument(o.files[i + 1] + ": expected " + std::to_string(gt.size()) + " poses (as " + o.files[i] +
                                  "), found " + std::to_string(est.size()));
    const auto official = kitti_segment_errors(gt, est);
    const auto planar = kitti_segment_errors(planar_projection(gt), est);
    const auto oracle = kitti_segment_errors(gt, planar_oracle(gt));
    const FrameErrors fe = per_frame_errors(gt, est);
    all_official.insert(all_official.end(), official.begin(), official.end());
    all_planar.insert(all_planar.end(), planar.begin(), planar.end());
    all_oracle.insert(all_oracle.end(), oracle.begin(), oracle.end());
    sum_r += fe.sigma_r * double(fe.frames);
    sum_t += fe.sigma_t * double(fe.frames);
    frames += fe.frames;
    const DriftScore off = mean_drift(official), pl = mean_drift(planar), orc = mean_drift(oracle);
    if (off.segments == 0 && !o.json)
      std::fprintf(stderr, "fusion eval: %s: shorter than 100 m of path, no segment to score\n", o.files[i].c_str());
    j["sequences"].push_back({{"ground_truth", o.files[i]}, {"estimate", o.files[i + 1]}, {"frames", gt.size()},
                              {"official", drift_json(off)}, {"planar", drift_json(pl)}, {"oracle_2d", drift_json(orc)},
                              {"sigma_r_deg", fe.sigma_r}, {"sigma_t_m", fe.sigma_t}});
    print_row(o.files[i], off, pl, orc, fe.sigma_r, fe.sigma_t);
  }
  const DriftScore off = mean_drift(all_official), pl = mean_drift(all_planar), orc = mean_drift(all_oracle);
  const double sr = frames ? sum_r / double(frames) : 0.0, st = frames ? sum_t / double(frames) : 0.0;
  j["pooled"] = {{"official", drift_json(off)}, {"planar", drift_json(pl)}, {"oracle_2d", drift_json(orc)},
                 {"sigma_r_deg", sr}, {"sigma_t_m", st}, {"frames", frames}};
  if (o.json) std::cout << j.dump(2) << "\n";
  else {
    print_row("pooled", off, pl, orc, sr, st);
    std::printf("t_rel in %%, r_rel in deg/100 m; pl = planar view, or = 2D oracle of the same ground truth; sigma_r deg, sigma_t m\n");
  }
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto opts = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand("eval", "KITTI odometry metrics of estimated poses against ground truth");
  cmd->add_option("pairs", opts->files, "GT.txt EST.txt [GT2 EST2 ...]")->required()->expected(2, -1);
  cmd->add_flag("--json", opts->json, "print JSON");
  cmd->callback([opts] { run_eval(*opts); });
}

}  // namespace fusion::cli
