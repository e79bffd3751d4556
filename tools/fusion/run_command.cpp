// fusion run WEIGHTS|icp SEQUENCE_DIR --out DIR [--threads N] [--precision f32|bf16] [--decode soft|hard]
//            [--layer N] [--laser-fallback W] [--camera-fallback W] [--json]
// With `icp` in place of a weight file, the classical baseline (odometry/icp_2d.hpp: point-to-line
// ICP on the same laser layer) produces the motions instead of the network.
// A model over a KITTI-format sequence through the embedding API (fusion::Odometer: the same
// pre-processing code as `fusion prep`, the engine, the fallbacks, the spec §7 integration): for every
// frame pair, (delta_d, delta_theta) with both decodings, the status, faults and confidence, and the
// latency. A frame whose file cannot be read goes in without that sensor (the Odometer decides).
// Writes DIR/poses.txt (KITTI format, N poses, the first the identity), DIR/frames.csv (one row per
// pair: both decodings, the ground truth where the sequence has poses, spreads, confidence, status,
// push ms (pre-processing + inference) and end-to-end ms (+ reading the files)) and DIR/summary.json;
// prints the latency statistics and, when the sequence has ground truth, the KITTI metrics of the run.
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
#include "fusion/data/data_error.hpp"
#include "fusion/network/network.hpp"
#include "fusion/odometer.hpp"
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
  std::string weights, sequence, out, precision = "f32", decode = "soft", poses, laser_fallback, camera_fallback;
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
  std::unique_ptr<Odometer> odometer;
  ModelConfig icp_config;  // what the baseline reads: the laser only
  icp_config.kind = ModelKind::laser;
  icp_config.laser_length = kLaserBins;
  OdometerConfig oc;
  oc.model_path = o.weights;
  oc.laser_fallback_path = o.laser_fallback;
  oc.camera_fallback_path = o.camera_fallback;
  oc.network = NetworkOptions{o.threads, false, Isa::sse2, parse_precision(o.precision)};
  oc.decoding = o.decode == "soft" ? Decoding::soft : Decoding::hard;
  oc.laser.layer = o.layer;
  // The first pass only learns the model's needs; the Odometer is built once the image size is known.
  std::optional<Network> probe;
  if (!use_icp) probe.emplace(Network::load(o.weights, oc.network));
  const ModelConfig c = use_icp ? icp_config : probe->config();
  const std::string isa = use_icp ? std::string("none") : std::string(isa_name(probe->kernels().isa));
  probe.reset();
  Icp2d icp;
  IcpResult icp_last;
  if (c.has_laser() && c.laser_length != kLaserBins)
    throw std::invalid_argument(o.weights + ": laser_length: expected " + std::to_string(kLaserBins) +
                                " (the pre-processing's bins) to run on a sequence, found " + std::to_string(c.laser_length));
  const bool fallbacks = !o.laser_fallback.empty() || !o.camera_fallback.empty();
  SequenceOptions so;
  so.require_scans = c.has_laser() || !o.laser_fallback.empty();
  so.require_images = c.has_camera() || !o.camera_fallback.empty();
  so.poses_path = o.poses;
  const KittiSequence seq = KittiSequence::open(o.sequence, so);
  if (seq.size() < 2) throw std::invalid_argument(o.sequence + ": expected at least 2 frames, found " + std::to_string(seq.size()));
  LaserOptions lo;
  lo.layer = o.layer;

  // Reads one frame's files; a file that cannot be read leaves that sensor absent (counted).
  std::size_t unreadable_scans = 0, unreadable_images = 0;
  std::string first_read_error;
  auto read_scan = [&](std::size_t i, std::vector<float>& points) {
    try {
      points = seq.read_scan(i).xyzr;
      return true;
    } catch (const DataError& e) {
      if (!use_icp && (fallbacks || c.kind != ModelKind::laser)) {
        ++unreadable_scans;
        if (first_read_error.empty()) first_read_error = e.what();
        return false;
      }
      throw;
    }
  };
  auto read_image = [&](std::size_t i, RgbImage& image) {
    try {
      image = seq.read_image(i);
      return true;
    } catch (const DataError& e) {
      if (fallbacks || c.kind != ModelKind::camera) {
        ++unreadable_images;
        if (first_read_error.empty()) first_read_error = e.what();
        return false;
      }
      throw;
    }
  };
  std::vector<float> points;
  RgbImage image;
  auto sensor_frame = [&](std::size_t i, bool has_scan, bool has_image) {
    SensorFrame f;
    f.timestamp_s = seq.has_times() ? seq.times()[i] : 0.1 * double(i);
    if (has_scan) f.laser = LaserScanView::points(points);
    if (has_image) f.camera = CameraImageView{image.pixels.data(), image.width, image.height, 0};
    return f;
  };

  std::vector<float> scan_prev, scan_curr;  // the ICP baseline's pre-processed scans
  if (use_icp) {
    scan_prev = preprocess_scan(seq.read_scan(0).xyzr, lo).ranges;
  } else {
    const bool has_scan = so.require_scans && read_scan(0, points);
    const bool has_image = so.require_images && read_image(0, image);
    if (so.require_images) {
      oc.camera_width = has_image ? image.width : 1241;
      oc.camera_height = has_image ? image.height : 376;
    }
    odometer = std::make_unique<Odometer>(oc);
    odometer->push(sensor_frame(0, has_scan, has_image));
  }

  std::vector<Pose> poses{Pose{}};
  PlanarIntegrator integrator;
  std::vector<double> infer_ms, frame_ms;
  std::size_t status_count[4] = {};
  std::ofstream csv(o.out + "/frames.csv");
  if (!csv) throw std::runtime_error(o.out + "/frames.csv: cannot write (does the folder exist?)");
  csv << "frame,delta_d_hard,delta_d_soft,delta_theta_hard,delta_theta_soft,delta_d_gt,delta_theta_gt,"
         "translation_spread_m,rotation_spread_rad,confidence,status,faults,push_ms,frame_ms\n";
  ProgressBar bar("run " + seq.name());
  const std::size_t pairs = seq.size() - 1;
  for (std::size_t i = 1; i < seq.size(); ++i) {
    const auto t0 = clock::now();
    double d_hard, d_soft, theta_hard, theta_soft, spread_t = 0, spread_r = 0, confidence = 1;
    std::string status = "icp", faults = "none";
    double push_ms = 0;
    if (use_icp) {
      scan_curr = preprocess_scan(seq.read_scan(i).xyzr, lo).ranges;
      const auto t1 = clock::now();
      // Starts from the previous frame's motion; too few points: hold that motion rather than jump.
      const IcpResult m = icp.match(scan_prev, scan_curr, icp_last);
      if (m.ok) icp_last = m;
      d_hard = d_soft = icp_last.motion.delta_d;
      theta_hard = theta_soft = icp_last.motion.delta_theta;
      push_ms = std::chrono::duration<double, std::milli>(clock::now() - t1).count();
      std::swap(scan_prev, scan_curr);
      poses.push_back(integrator.step(PlanarMotion{d_soft, theta_soft}));
    } else {
      const bool has_scan = so.require_scans && read_scan(i, points);
      const bool has_image = so.require_images && read_image(i, image);
      const Estimate e = odometer->push(sensor_frame(i, has_scan, has_image));
      d_hard = e.delta_d_hard;
      theta_hard = e.delta_theta_hard;
      d_soft = e.delta_d_soft;
      theta_soft = e.delta_theta_soft;
      spread_t = e.translation_spread_m;
      spread_r = e.rotation_spread_rad;
      confidence = e.confidence;
      status = std::string(frame_status_name(e.status));
      char text[256];
      describe_faults(e.faults, text);
      faults = text;
      push_ms = e.inference_ms;
      ++status_count[int(e.status)];
      poses.push_back(e.pose);
    }
    const auto t2 = clock::now();
    infer_ms.push_back(push_ms);
    frame_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t0).count());
    char line[768];
    std::string gt = ",";
    if (seq.has_poses()) {
      const PlanarMotion g = planar_motion(relative(seq.poses()[i - 1], seq.poses()[i]));
      std::snprintf(line, sizeof line, "%.6f,%.8f", g.delta_d, g.delta_theta);
      gt = line;
    }
    std::snprintf(line, sizeof line, "%zu,%.6f,%.6f,%.8f,%.8f,%s,%.6f,%.8f,%.5f,%s,%s,%.3f,%.3f\n", i, d_hard, d_soft,
                  theta_hard, theta_soft, gt.c_str(), spread_t, spread_r, confidence, status.c_str(), faults.c_str(),
                  infer_ms.back(), frame_ms.back());
    csv << line;
    bar(i, pairs);
  }
  write_kitti_poses(o.out + "/poses.txt", poses);

  const Percentiles inf = percentiles(infer_ms), end = percentiles(frame_ms);
  nlohmann::json j;
  j["weights"] = o.weights;
  j["sequence"] = o.sequence;
  j["model_kind"] = use_icp ? std::string("icp") : std::string(model_kind_name(c.kind));
  j["kernel_path"] = isa;
  j["laser_fallback"] = o.laser_fallback;
  j["camera_fallback"] = o.camera_fallback;
  if (!use_icp)
    j["frames_by_status"] = {{"fusion", status_count[0]}, {"laser_only", status_count[1]}, {"camera_only", status_count[2]},
                             {"held", status_count[3]}};
  j["unreadable_files"] = {{"scans", unreadable_scans}, {"images", unreadable_images}, {"first_error", first_read_error}};
  j["precision"] = o.precision;
  j["threads"] = o.threads;
  j["decode"] = o.decode;
  j["frames"] = seq.size();
  j["latency_ms"] = {{"push", {{"p50", inf.p50}, {"p99", inf.p99}, {"max", inf.max}, {"mean", inf.mean}}},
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
                std::string(model_kind_name(c.kind)).c_str(), isa.c_str(),
                o.precision.c_str(), o.threads, o.decode.c_str());
  std::printf("  push ms (pre-processing + inference): p50 %.2f, p99 %.2f, max %.2f; end to end (+ reading the files): "
              "p50 %.2f, p99 %.2f, max %.2f\n", inf.p50, inf.p99, inf.max, end.p50, end.p99, end.max);
  if (!use_icp)
    std::printf("  frames by status: fusion %zu, laser_only %zu, camera_only %zu, held %zu%s\n", status_count[0], status_count[1],
                status_count[2], status_count[3], unreadable_scans + unreadable_images > 0 ? " (unreadable files: see summary.json)" : "");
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
  cmd->add_option("--laser-fallback", opts->laser_fallback, "laser-only model used when the camera is unusable");
  cmd->add_option("--camera-fallback", opts->camera_fallback, "camera-only model used when the laser is unusable");
  cmd->add_option("--poses", opts->poses, "ground-truth poses file (default: the sequence's own, if any)");
  cmd->add_flag("--json", opts->json, "print the summary as JSON");
  cmd->callback([opts] {
    if (parse_only()) return;
    std::filesystem::create_directories(opts->out);
    run_sequence(*opts);
  });
}

}  // namespace fusion::cli
