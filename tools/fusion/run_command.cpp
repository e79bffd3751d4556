// fusion run WEIGHTS|icp SEQUENCE_DIR --out DIR [--threads N] [--precision f32|bf16|int8] [--decode flat-prior|soft|hard]
//            [--refine icp|none] [--refine-scan layer|terrain-free|where-terrain] [--network-scan layer|terrain-free|where-terrain] [--contested-share S] [--cross-check on|off] [--terrain-check on|off] [--refine-fallback on|off] [--deskew on|off] [--cross-check-shares D,THETA] [--standstill on|off] [--standstill-limits IMAGE,LASER_M] [--layer N] [--laser-fallback W] [--camera-fallback W] [--amx on|off] [--json]
// With `icp` in place of a weight file, the classical baseline (odometry/icp_2d.hpp: point-to-line
// ICP on the same laser layer) produces the motions instead of the network.
// A model over a KITTI-format sequence through the embedding API (fusion::Odometer: the same
// pre-processing code as `fusion prep`, the engine, the fallbacks, the docs/spec.md §7 integration): for every
// frame pair, (delta_d, delta_theta) as integrated and in every decoding, the status, faults and confidence, and the
// latency. A frame whose file cannot be read goes in without that sensor (the Odometer decides).
// Writes DIR/poses.txt (KITTI format, N poses, the first the identity), DIR/frames.csv (one row per
// pair: the integrated motion, every decoding, the ground truth where the sequence has poses, spreads, confidence, status,
// push ms (pre-processing + inference + ICP refinement) and end-to-end ms (+ reading the files), and for
// a network the motion before refinement, ICP's and whether it was refined) and DIR/summary.json;
// prints the latency statistics and, when the sequence has ground truth, the KITTI metrics of the run.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>
#include <cmath>

#include "commands.hpp"
#include "fusion/data/kitti_sequence.hpp"
#include "fusion/data/kitti_metrics.hpp"
#include "fusion/odometer/planar_motion.hpp"
#include "fusion/data/pose_file.hpp"
#include "fusion/kernels/cpu_features.hpp"
#include "motion_source.hpp"
#include "progress_bar.hpp"

namespace fusion::cli {
namespace {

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

// A sequence whose timestamps are not seconds about --frame-period apart would be held frame after
// frame (timestamp_gap): refused up front, naming the file, the period found and what it may mean.
void check_frame_period(const KittiSequence& seq, double period) {
  std::vector<double> steps;
  const auto& t = seq.times();
  for (std::size_t i = 1; i < t.size(); ++i) steps.push_back(t[i] - t[i - 1]);
  const auto mid = steps.begin() + std::ptrdiff_t(steps.size() / 2);
  std::nth_element(steps.begin(), mid, steps.end());
  const double median = *mid;
  if (median >= 0.5 * period && median <= 1.5 * period) return;
  char found[256], expected[64];
  std::snprintf(found, sizeof found, "%.6g s (%.3g Hz)", median, median > 0.0 ? 1.0 / median : 0.0);
  std::snprintf(expected, sizeof expected, "%g", period);
  std::string hint;
  if (median >= 50.0 * period && median <= 1500.0 * period) hint = "; are the timestamps in milliseconds?";
  else if (median >= 50000.0 * period) hint = "; are the timestamps in microseconds or nanoseconds?";
  else hint = "; give the sensors' period with --frame-period";
  throw std::invalid_argument(seq.times_path() + ": expected timestamps in seconds, " + expected +
                              " s apart (--frame-period), found a median step of " + found + hint);
}

// printf-style formatting into a string of whatever length the values need.
template <class... Args>
std::string format(const char* f, Args... args) {
  const int n = std::snprintf(nullptr, 0, f, args...);
  std::string out(n > 0 ? std::size_t(n) : 0, '\0');
  if (n > 0) std::snprintf(out.data(), out.size() + 1, f, args...);
  return out;
}

// One frames.csv row; the ground truth columns are empty without poses.
void write_row(std::ofstream& csv, const KittiSequence& seq, std::size_t i, const PairResult& r, double frame_ms) {
  std::string gt = ",";
  if (seq.has_poses()) {
    const PlanarMotion g = planar_motion(relative(seq.poses()[i - 1], seq.poses()[i]));
    gt = format("%.6f,%.8f", g.delta_d, g.delta_theta);
  }
  std::string network = ",,,,,,";
  if (r.network)
    network = format("%.6f,%.8f,%.6f,%.8f,%d,%.3e,%.3e", r.d_network, r.theta_network, r.d_icp, r.theta_icp, int(r.refined),
                     r.sigma_d_icp, r.sigma_theta_icp);
  csv << format("%zu,%.6f,%.8f,%.6f,%.6f,%.6f,%.8f,%.8f,", i, r.d, r.theta, r.d_hard, r.d_soft, r.d_flat_prior, r.theta_hard,
                r.theta_soft)
      << gt << format(",%.6f,%.8f,%.5f,", r.spread_t, r.spread_r, r.confidence) << r.status << ',' << r.faults
      << format(",%.3f,%.3f,", r.push_ms, frame_ms) << network << ',' << r.origin << ',' << r.laser_bins << format(",%.6f,%.8f", r.ordinal_spread_t, r.ordinal_spread_r)
      << (r.cross_checked ? format(",1,%.6f,%.8f", r.d_cross_check, r.theta_cross_check) : std::string(",0,,")) << '\n';
}

nlohmann::json summary(const RunOptions& o, const MotionSource& source, const KittiSequence& seq,
                       const std::vector<Pose>& poses, const std::vector<double>& push_ms,
                       const std::vector<double>& frame_ms) {
  const Percentiles inf = percentiles(push_ms), end = percentiles(frame_ms);
  nlohmann::json j;
  j["weights"] = o.weights;
  j["sequence"] = o.sequence;
  source.describe(j);
  j["laser_fallback"] = o.laser_fallback;
  j["camera_fallback"] = o.camera_fallback;
  j["precision"] = o.precision;
  j["conv"] = o.conv;
  j["amx"] = o.amx;
  j["amx_available"] = amx_tiles_usable();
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
    // No 100 m segment: no score (null and a note), never a 0.0 that reads as a perfect run.
    auto score = [](double v, std::size_t segments) { return segments == 0 ? nlohmann::json(nullptr) : nlohmann::json(v); };
    j["metrics"] = {{"official", {{"t_rel_percent", score(off.t_rel, off.segments)},
                                  {"r_rel_deg_per_100m", score(off.r_rel, off.segments)}, {"segments", off.segments}}},
                    {"planar", {{"t_rel_percent", score(pl.t_rel, pl.segments)}, {"r_rel_deg_per_100m", score(pl.r_rel, pl.segments)}}},
                    {"sigma_r_deg", fe.sigma_r},
                    {"sigma_t_m", fe.sigma_t},
                    {"ground_truth", seq.poses_path()}};
    if (off.segments == 0) j["metrics"]["note"] = "not enough frames: the path is shorter than 100 m, no segment to score";
  }
  return j;
}

void print_report(const RunOptions& o, const MotionSource& source, const KittiSequence& seq, const nlohmann::json& j) {
  std::printf("%s\n", source.header(seq).c_str());
  const auto& push = j["latency_ms"]["push"];
  const auto& end = j["latency_ms"]["end_to_end"];
  std::printf("  push ms (pre-processing + inference): p50 %.2f, p99 %.2f, max %.2f; end to end (+ reading the files): "
              "p50 %.2f, p99 %.2f, max %.2f\n", double(push["p50"]), double(push["p99"]), double(push["max"]),
              double(end["p50"]), double(end["p99"]), double(end["max"]));
  if (const std::string footer = source.footer(); !footer.empty()) std::printf("  %s\n", footer.c_str());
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

// An output that is one of the run's inputs (the ground truth, a sequence file, a weight file) would
// be clobbered, and a second run would score the estimate against itself: refused before anything
// is written.
void refuse_overwriting_inputs(const RunOptions& o, const KittiSequence& seq, const std::vector<std::string>& outputs) {
  std::vector<std::string> inputs = {seq.poses_path(), seq.times_path(), o.weights, o.laser_fallback, o.camera_fallback};
  for (std::size_t i = 0; i < seq.size(); ++i) {
    if (seq.has_scans()) inputs.push_back(seq.scan_path(i));
    if (seq.has_images()) inputs.push_back(seq.image_path(i));
  }
  for (const std::string& out : outputs) {
    std::error_code ec;
    if (!std::filesystem::exists(out, ec)) continue;
    for (const std::string& in : inputs)
      if (!in.empty() && std::filesystem::equivalent(out, in, ec))
        throw std::invalid_argument(out + ": --out: expected a folder whose outputs overwrite none of the run's inputs, "
                                    "found this file is the input " + in);
  }
}

// Closes a written file and checks that every byte reached it; a failure names the file.
void close_checked(std::ofstream& f, const std::string& path) {
  f.flush();
  f.close();
  if (!f) throw std::runtime_error(path + ": write failed (disk full, or the file was removed?): expected a complete file");
}

// The frame loop: rows, poses, latency, then the summary and the report.
void run_sequence(const RunOptions& o) {
  using clock = std::chrono::steady_clock;
  const std::unique_ptr<MotionSource> source = o.weights == "icp" ? make_icp_source(o) : make_network_source(o);
  const KittiSequence seq = KittiSequence::open(o.sequence, source->needs());
  if (seq.size() < 2) throw std::invalid_argument(o.sequence + ": expected at least 2 frames, found " + std::to_string(seq.size()));
  if (seq.has_times()) check_frame_period(seq, o.frame_period);
  const std::string poses_out = o.out + "/poses.txt", csv_out = o.out + "/frames.csv", summary_out = o.out + "/summary.json";
  refuse_overwriting_inputs(o, seq, {poses_out, csv_out, summary_out});
  std::ofstream csv(csv_out);
  if (!csv) throw std::runtime_error(csv_out + ": cannot write (does the folder exist, is it writable?)");
  csv << "frame,delta_d,delta_theta,delta_d_hard,delta_d_soft,delta_d_flat_prior,delta_theta_hard,delta_theta_soft,"
         "delta_d_gt,delta_theta_gt,"
         "translation_spread_m,rotation_spread_rad,confidence,status,faults,push_ms,frame_ms,"
         "delta_d_network,delta_theta_network,delta_d_icp,delta_theta_icp,refined,sigma_d_icp,sigma_theta_icp,origin,laser_bins,"
         "translation_ordinal_spread_m,rotation_ordinal_spread_rad,cross_checked,delta_d_cross_check,delta_theta_cross_check\n";
  source->start(seq);
  std::vector<Pose> poses{Pose{}};
  std::vector<double> push_ms, frame_ms;
  ProgressBar bar("run " + seq.name());
  for (std::size_t i = 1; i < seq.size(); ++i) {
    const auto t0 = clock::now();
    const PairResult r = source->step(i);
    frame_ms.push_back(std::chrono::duration<double, std::milli>(clock::now() - t0).count());
    push_ms.push_back(r.push_ms);
    poses.push_back(r.pose);
    write_row(csv, seq, i, r, frame_ms.back());
    bar(i, seq.size() - 1);
  }
  close_checked(csv, csv_out);
  write_kitti_poses(poses_out, poses);
  const nlohmann::json j = summary(o, *source, seq, poses, push_ms, frame_ms);
  std::ofstream summary_file(summary_out);
  if (!summary_file) throw std::runtime_error(summary_out + ": cannot write (is the folder writable?)");
  summary_file << j.dump(2) << "\n";
  close_checked(summary_file, summary_out);
  if (o.json)
    std::cout << j.dump(2) << "\n";
  else
    print_report(o, *source, seq, j);
}

}  // namespace

void add_run_command(CLI::App& app, const CliContext& context) {
  auto opts = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("run", "Run a model over a KITTI-format sequence: poses, per-frame CSV, latency");
  cmd->add_option("weights", opts->weights,
                  "weight file (.fwt) to run; `icp` instead to run the scan-matching baseline it is compared with")
      ->required();
  cmd->add_option("sequence", opts->sequence, "sequence folder to run on (odometry sequences/NN or a raw drive)")->required();
  cmd->add_option("--out", opts->out, "folder (created) that receives poses.txt, frames.csv and summary.json")->required();
  cmd->add_option("--threads", opts->threads,
                  "engine threads: as many as the cores the engine may have to itself (more than the machine's "
                  "hardware threads raises latency)")
      ->capture_default_str()->check(CLI::Range(1, 256));
  cmd->add_option("--precision", opts->precision,
                  "f32 on any CPU; bf16 on a CPU with AVX512_BF16, or int8 on one with AVX512-VNNI and a "
                  "calibrated weight file, when the frame must be faster")
      ->check(CLI::IsMember({"f32", "bf16", "int8"}))->capture_default_str();
  cmd->add_option("--conv", opts->conv,
                  "fp32 3x3 stride-1 layers: leave auto (Winograd where it pays); direct or winograd only to "
                  "compare the kernels")
      ->check(CLI::IsMember({"auto", "direct", "winograd"}))->capture_default_str();
  cmd->add_option("--amx", opts->amx,
                  "on: bf16 and int8 camera convolutions on Intel AMX tiles where the CPU and Linux allow it; "
                  "off only to compare with AVX512_BF16 and AVX512-VNNI (NetworkOptions::amx)")
      ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  cmd->add_option("--decode", opts->decode,
                  "ordinal decoding integrated into the poses: leave flat-prior (Δd with the file's training label "
                  "prior divided out, soft without one; Δθ soft); soft or hard only to compare decodings")
      ->check(CLI::IsMember({"flat-prior", "soft", "hard"}))->capture_default_str();
  cmd->add_option("--refine", opts->refine,
                  "icp: refine each laser frame's motion by ICP started from the network's, where they agree "
                  "(OdometerConfig::refinement); none when the network's own motion is to be measured")
      ->check(CLI::IsMember({"icp", "none"}))->capture_default_str();
  cmd->add_option("--refine-scan", opts->refine_scan,
                  "what the refinement's ICP matches: layer (the pre-processed layer), terrain-free (the layer "
                  "without the returns that the rings beside it show to be terrain), or where-terrain (the "
                  "terrain-free layers where terrain holds 20 % of a frame's layer; OdometerConfig::refinement_scan)")
      ->check(CLI::IsMember({"layer", "terrain-free", "where-terrain"}))->capture_default_str();
  cmd->add_option("--network-scan", opts->network_scan,
                  "what the networks read, the same choices as --refine-scan (OdometerConfig::network_scan; the "
                  "shipped models were trained on one-ring layers, terrain returns included)")
      ->check(CLI::IsMember({"layer", "terrain-free", "where-terrain"}))->capture_default_str();
  const CLI::Validator finite_positive(
      [](std::string& v) {
        const double x = std::strtod(v.c_str(), nullptr);
        return std::isfinite(x) && x > 0.0 ? std::string() : "expected a finite number > 0, found " + v;
      },
      "FINITE > 0");
  cmd->add_option("--layer", opts->layer,
                  "laser ring to use, when another than the default's is wanted (-1: the ring whose median "
                  "elevation is closest to 0)")
      ->capture_default_str();
  cmd->add_option("--min-laser-bins", opts->min_laser_bins,
                  "a layer with fewer filled bins (of 3601) is unusable: laser_invalid, the camera fallback runs; "
                  "change it only for a laser whose clean scans fill far more or fewer bins "
                  "(OdometerConfig::min_laser_bins)")
      ->check(CLI::Range(1, 3601))->capture_default_str();
  cmd->add_option("--frame-period", opts->frame_period,
                  "the sensors' period in s, when they do not run at 10 Hz (OdometerConfig::frame_period_s); a "
                  "sequence whose median timestamp step is not within 0.5-1.5 periods is refused")
      ->check(finite_positive & CLI::Range(1e-3, 10.0))->capture_default_str();
  cmd->add_option("--contested-share", opts->contested_share,
                  "a frame whose ICP motion the refinement's gate refused has spreads of at least this share of the "
                  "distance between the two motions (SpreadCalibration::contested_share); 0 to see the calibrated "
                  "spreads alone")
      ->check(CLI::Range(0.0, 10.0))->capture_default_str();
  cmd->add_option("--cross-check", opts->cross_check,
                  "with a fusion model and --laser-fallback: on, the laser model reads every fusion frame's laser "
                  "pair too and the spreads widen toward its motion by --cross-check-shares "
                  "(OdometerConfig::cross_check); off, it runs only where the camera is unusable, and the standstill "
                  "is off too")
      ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  cmd->add_option("--refine-fallback", opts->refine_fallback,
                  "on: where ICP on the terrain-free layers does not converge, the refinement matches the layers "
                  "from the same start (OdometerConfig::refinement_layer_fallback); off: such a frame keeps the "
                  "network's motion")
      ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  cmd->add_option("--deskew", opts->deskew,
                  "on: ICP moves each scan point to the frame-time sensor pose along its starting motion before "
                  "matching (IcpOptions::deskew: raw scans are measured along the laser's sweep), for the "
                  "refinement and for the `icp` baselines")
      ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  cmd->add_option("--terrain-check", opts->terrain_check,
                  "on: where the refinement matches the layers and a frame has terrain returns, ICP matches the "
                  "terrain-free layers too and the spreads widen toward its motion (OdometerConfig::terrain_check)")
      ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  cmd->add_option_function<std::vector<double>>(
         "--cross-check-shares",
         [opts](const std::vector<double>& v) {
           opts->cross_check_translation_share = v[0];
           opts->cross_check_rotation_share = v[1];
         },
         "D,THETA: a cross-checked frame's translation and rotation spreads are at least these shares of the "
         "distance between the laser model's motion and the one integrated "
         "(SpreadCalibration::cross_check_translation_share, cross_check_rotation_share; default " +
             format("%g,%g", opts->cross_check_translation_share, opts->cross_check_rotation_share) + ")")
      ->delimiter(',')->expected(2)->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--standstill", opts->standstill,
                  "with --cross-check on: on, a frame whose camera image did not change and whose laser model "
                  "reads no motion integrates zero (origin standstill; OdometerConfig::standstill)")
      ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  cmd->add_option_function<std::vector<double>>(
         "--standstill-limits",
         [opts](const std::vector<double>& v) {
           opts->standstill_max_image_change = v[0];
           opts->standstill_max_laser_m = v[1];
         },
         "IMAGE,LASER_M: the largest change of the image's 8 x 8 block means (levels of 255) and the largest "
         "laser-model distance (m) of a standstill (OdometerConfig::standstill_max_image_change, "
         "standstill_max_laser_m; default " +
             format("%g,%g", opts->standstill_max_image_change, opts->standstill_max_laser_m) + ")")
      ->delimiter(',')->expected(2)->check(CLI::Range(0.0, 1000.0));
  cmd->add_option("--laser-fallback", opts->laser_fallback,
                  "with a fusion model: the laser-only model to run on frames whose camera is unusable");
  cmd->add_option("--camera-fallback", opts->camera_fallback,
                  "with a fusion model: the camera-only model to run on frames whose laser is unusable");
  cmd->add_option("--poses", opts->poses,
                  "ground-truth poses to score against, when not the sequence's own (default: the sequence's, if any)");
  cmd->add_flag("--json", opts->json, "print the summary as JSON instead of the report, for scripts");
  cmd->add_flag("--icp-gate", opts->icp_gate,
                "with `icp`: to compare with the baseline an engineer would run: a constant-velocity prior, a "
                "plausibility gate that falls back to it, re-initialisation after rejected pairs (scan_odometry.hpp)");
  cmd->add_option("--icp-scan", opts->icp_scan,
                  "with `icp`: what ICP matches: layer (the one ring the networks see), terrain-free (that layer "
                  "without the returns the rings beside it show to be terrain), or all-rings (every ring's "
                  "returns above the road, projected) to compare with a matcher that reads the whole scan")
      ->check(CLI::IsMember({"layer", "terrain-free", "all-rings"}))->capture_default_str();
  cmd->add_flag("--strict", opts->strict,
                "stop at the first scan or image that cannot be read, when a damaged file must fail the run "
                "(default: that frame goes in without the sensor, the Odometer falls back or holds it, and "
                "summary.json counts the unreadable files)");
  cmd->callback([opts, context] {
    if (context.parse_only) return;
    if (unsigned hw = std::thread::hardware_concurrency(); hw != 0 && unsigned(opts->threads) > hw)
      std::fprintf(stderr, "fusion run: warning: --threads %d is more than this machine's %u hardware threads: the "
                           "engine's team will wait for CPUs (latency up, not down)\n", opts->threads, hw);
    std::filesystem::create_directories(opts->out);
    run_sequence(*opts);
  });
}

}  // namespace fusion::cli
