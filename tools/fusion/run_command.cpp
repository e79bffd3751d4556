// fusion run WEIGHTS|icp SEQUENCE_DIR --out DIR [--threads N] [--precision f32|bf16] [--decode soft|hard]
//            [--layer N] [--json]
// With `icp` in place of a weight file, the classical baseline (odometry/icp_2d.hpp: point-to-line
// ICP on the same laser layer) produces the motions instead of the network.
// A model over a KITTI-format sequence through the C++ engine, pre-processing included (the same
// code as `fusion prep`): for every frame pair, (delta_d, delta_theta) with both decodings, the
// spec §7 integration, and the latency. Writes DIR/poses.txt (KITTI format, N poses, the first the
// identity), DIR/frames.csv (one row per pair: both decodings, the ground truth where the sequence
// has poses, inference and end-to-end ms) and DIR/summary.json; prints the latency statistics and,
// when the sequence has ground truth, the KITTI metrics of the run.
#include <algorithm>
#include <filesystem>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "commands.hpp"
#include "fusion/data/kitti_sequence.hpp"
#include "fusion/network/network.hpp"
#include "fusion/odometry/icp_2d.hpp"
#include "fusion/odometry/kitti_metrics.hpp"
#include "fusion/odometry/planar_motion.hpp"
#include "fusion/odometry/pose_file.hpp"
#include "fusion/sensors/camera_image.hpp"
#include "fusion/sensors/laser_scan.hpp"
#include "progress_bar.hpp"

namespace fusion::cli {
namespace {

struct RunOptions {
  std::string weights, sequence, out, precision = "f32", decode = "soft", poses;
  int threads = 2;
  int layer = -1;
  bool json = false;
};

struct Percentiles {
  double p50 = 0, p99 = 0, max = 0, mean = 0;
};
Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  p.p50 = v[v.size() / 2];
  p.p99 = v[std::min(v.size() - 1, v.size() * 99 / 100)];
  p.max = v.back();
  for (double x : v) p.mean += x;
  p.mean /= double(v.size());
  return p;
}

void run_sequence(const RunOptions& o) {
  using clock = std::chrono::steady_clock;
  const bool use_icp = o.weights == "icp";
  std::optional<Network> network;
  ModelConfig icp_config;  // what the baseline reads: the laser only
  icp_config.kind = ModelKind::laser;
  icp_config.laser_length = kLaserBins;
  if (!use_icp) network.emplace(Network::load(o.weights, NetworkOptions{o.threads, false, Isa::sse2, parse_precision(o.precision)}));
  const ModelConfig& c = use_icp ? icp_config : network->config();
  Icp2d icp;
  IcpResult icp_last;
  if (c.has_laser() && c.laser_length != kLaserBins)
    throw std::invalid_argument(o.weights + ": laser_length: expected " + std::to_string(kLaserBins) +
                                " (the pre-processing's bins) to run on a sequence, found " + std::to_string(c.laser_length));
  SequenceOptions so;
  so.require_scans = c.has_laser();
  so.require_images = c.has_camera();
  so.poses_path = o.poses;
  const KittiSequence seq = KittiSequence::open(o.sequence, so);
  if (seq.size() < 2) throw std::invalid_argument(o.sequence + ": expected at least 2 frames, found " + std::to_string(seq.size()));
  const bool soft = o.decode == "soft";
  LaserOptions lo;
  lo.layer = o.layer;

  std::vector<float> scan_prev, scan_curr;
  RgbImage image_prev, image_curr;
  auto read_sensors = [&](std::size_t i, std::vector<float>& scan, RgbImage& image) {
    if (c.has_laser()) scan = preprocess_scan(seq.read_scan(i).xyzr, lo).ranges;
    if (c.has_camera()) image = area_resize(seq.read_image(i), c.camera_width, c.camera_height);
  };
  read_sensors(0, scan_prev, image_prev);

  std::vector<Pose> poses{Pose{}};
  PlanarIntegrator integrator;
  std::vector<double> infer_ms, frame_ms;
  std::ofstream csv(o.out + "/frames.csv");
  if (!csv) throw std::runtime_error(o.out + "/frames.csv: cannot write (does the folder exist?)");
  csv << "frame,delta_d_hard,delta_d_soft,delta_theta_hard,delta_theta_soft,delta_d_gt,delta_theta_gt,infer_ms,frame_ms\n";
  ProgressBar bar("run " + seq.name());
  const std::size_t pairs = seq.size() - 1;
  for (std::size_t i = 1; i < seq.size(); ++i) {
    const auto t0 = clock::now();
    read_sensors(i, scan_curr, image_curr);
    const auto t1 = clock::now();
    double d_hard, d_soft, theta_hard, theta_soft;
    if (use_icp) {
      // Starts from the previous frame's motion; too few points: hold that motion rather than jump.
      const IcpResult m = icp.match(scan_prev, scan_curr, icp_last);
      if (m.ok) icp_last = m;
      d_hard = d_soft = icp_last.motion.delta_d;
      theta_hard = theta_soft = icp_last.motion.delta_theta;
    } else {
      const FrameOutput& r = network->run({scan_prev, scan_curr, image_prev.pixels, image_curr.pixels});
      d_hard = r.translation.hard;
      d_soft = r.translation.soft;
      theta_hard = r.rotation.hard;
      theta_soft = r.rotation.soft;
    }
    const auto t2 = clock::now();
    const PlanarMotion motion{soft ? d_soft : d_hard, soft ? theta_soft : theta_hard};
    poses.push_back(integrator.step(motion));
    infer_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    frame_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t0).count());
    char line[512];
    std::string gt = ",";
    if (seq.has_poses()) {
      const PlanarMotion g = planar_motion(relative(seq.poses()[i - 1], seq.poses()[i]));
      std::snprintf(line, sizeof line, "%.6f,%.8f", g.delta_d, g.delta_theta);
      gt = line;
    }
    std::snprintf(line, sizeof line, "%zu,%.6f,%.6f,%.8f,%.8f,%s,%.3f,%.3f\n", i, d_hard, d_soft, theta_hard, theta_soft,
                  gt.c_str(), infer_ms.back(), frame_ms.back());
    csv << line;
    std::swap(scan_prev, scan_curr);
    std::swap(image_prev, image_curr);
    bar(i, pairs);
  }
  write_kitti_poses(o.out + "/poses.txt", poses);

  const Percentiles inf = percentiles(infer_ms), end = percentiles(frame_ms);
  nlohmann::json j;
  j["weights"] = o.weights;
  j["sequence"] = o.sequence;
  j["model_kind"] = use_icp ? std::string("icp") : std::string(model_kind_name(c.kind));
  j["kernel_path"] = use_icp ? std::string("none") : std::string(isa_name(network->kernels().isa));
  j["precision"] = o.precision;
  j["threads"] = o.threads;
  j["decode"] = o.decode;
  j["frames"] = seq.size();
  j["latency_ms"] = {{"inference", {{"p50", inf.p50}, {"p99", inf.p99}, {"max", inf.max}, {"mean", inf.mean}}},
                     {"end_to_end", {{"p50", end.p50}, {"p99", end.p99}, {"max", end.max}, {"mean", end.mean}}}};
  j["outputs"] = {o.out + "/poses.txt", o.out + "/frames.csv", o.out + "/summary.json"};
  if (seq.has_poses()) {
    const auto& gt = seq.poses();
    const DriftScore off = mean_drift(kitti_segment_errors(gt, poses));
    const DriftScore pl = mean_drift(kitti_segment_errors(planar_projection(gt), poses));
    const FrameErrors fe = per_frame_errors(gt, poses);
    j["metrics"] = {{"official", {{"t_rel_percent", off.t_rel}, {"r_rel_deg_per_100m", off.r_rel}, {"segments", off.segments}}},
                    {"planar", {{"t_rel_percent", pl.t_rel}, {"r_rel_deg_per_100m", pl.r_rel}}},
                    {"sigma_r_deg", fe.sigma_r},
                    {"sigma_t_m", fe.sigma_t},
                    {"ground_truth", seq.poses_path()}};
  }
  std::ofstream(o.out + "/summary.json") << j.dump(2) << "\n";
  if (o.json) {
    std::cout << j.dump(2) << "\n";
    return;
  }
  if (use_icp)
    std::printf("%s: %zu frames, ICP baseline (point-to-line, laser layer)\n", o.sequence.c_str(), seq.size());
  else
    std::printf("%s: %zu frames, %s model on %s (%s, %d threads), %s decoding\n", o.sequence.c_str(), seq.size(),
                std::string(model_kind_name(c.kind)).c_str(), std::string(isa_name(network->kernels().isa)).c_str(),
                o.precision.c_str(), o.threads, o.decode.c_str());
  std::printf("  inference ms: p50 %.2f, p99 %.2f, max %.2f; end to end (read + pre-process + inference): p50 %.2f, p99 %.2f, max %.2f\n",
              inf.p50, inf.p99, inf.max, end.p50, end.p99, end.max);
  if (j.contains("metrics")) {
    const auto& m = j["metrics"];
    if (std::size_t(m["official"]["segments"]) == 0)
      std::printf("  KITTI metrics vs %s: path shorter than 100 m, no t_rel / r_rel; sigma_r %.4f deg, sigma_t %.4f m\n",
                  seq.poses_path().c_str(), double(m["sigma_r_deg"]), double(m["sigma_t_m"]));
    else
      std::printf("  KITTI metrics vs %s: official t_rel %.2f %%, r_rel %.2f deg/100 m (%zu segments); planar %.2f %% / %.2f; "
                  "sigma_r %.4f deg, sigma_t %.4f m\n",
                  seq.poses_path().c_str(), double(m["official"]["t_rel_percent"]), double(m["official"]["r_rel_deg_per_100m"]),
                  std::size_t(m["official"]["segments"]), double(m["planar"]["t_rel_percent"]),
                  double(m["planar"]["r_rel_deg_per_100m"]), double(m["sigma_r_deg"]), double(m["sigma_t_m"]));
  }
  std::printf("  wrote %s/poses.txt, %s/frames.csv, %s/summary.json\n", o.out.c_str(), o.out.c_str(), o.out.c_str());
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto opts = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("run", "Run a model over a KITTI-format sequence: poses, per-frame CSV, latency");
  cmd->add_option("weights", opts->weights, "weight file (.fwt), or `icp` for the scan-matching baseline")->required();
  cmd->add_option("sequence", opts->sequence, "sequence folder (odometry sequences/NN or a raw drive)")->required();
  cmd->add_option("--out", opts->out, "output folder (created)")->required();
  cmd->add_option("--threads", opts->threads, "engine threads")->capture_default_str()->check(CLI::Range(1, 256));
  cmd->add_option("--precision", opts->precision, "f32 or bf16")->check(CLI::IsMember({"f32", "bf16"}))->capture_default_str();
  cmd->add_option("--decode", opts->decode, "ordinal decoding integrated into the poses")
      ->check(CLI::IsMember({"soft", "hard"}))->capture_default_str();
  cmd->add_option("--layer", opts->layer, "laser ring to use (-1: median elevation closest to 0)")->capture_default_str();
  cmd->add_option("--poses", opts->poses, "ground-truth poses file (default: the sequence's own, if any)");
  cmd->add_flag("--json", opts->json, "print the summary as JSON");
  cmd->callback([opts] {
    std::filesystem::create_directories(opts->out);
    run_sequence(*opts);
  });
}

}  // namespace fusion::cli
