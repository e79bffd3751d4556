// fusion sim --out DIR --sequence NN --seed S (--frames N | --poses FILE) [--rings N] [--threads N]
//            [--drive mixed|turns] [--first F --count C] [--png-level L] [--noise SIGMA] [--camera full|network|none]
//            [--no-firing-jitter] [--layer-neighbours-only] [--mark-ground] [--quiet]
// Writes a synthetic sequence in the KITTI odometry layout (include/fusion/sim/sequence.hpp),
// with a progress bar on stderr, then what it wrote: frames per second, bytes per frame, the disk
// use of the sequence, and what the paper's training split would cost at that rate.
#include <cstdio>
#include <filesystem>
#include <string>
#include <memory>

#include "commands.hpp"
#include "fusion/sim/sequence.hpp"

namespace fusion::cli {
namespace {

struct SimCliOptions {
  sim::SimOptions sim;
  std::string sequence;  // "07": parsed in base 10 here (CLI11 would read a leading 0 as octal)
  std::string camera = "full";
  std::string drive = "mixed";
  bool no_firing_jitter = false;
  bool mark_ground = false;
  bool quiet = false;
};

std::uintmax_t directory_bytes(const std::filesystem::path& dir) {
  std::uintmax_t total = 0;
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(dir, ec); !ec && it != std::filesystem::recursive_directory_iterator();
       it.increment(ec))
    if (it->is_regular_file(ec)) total += it->file_size(ec);
  return total;
}

std::string human(double bytes) {
  char buf[32];
  if (bytes >= 1e9) std::snprintf(buf, sizeof buf, "%.2f GB", bytes / 1e9);
  else if (bytes >= 1e6) std::snprintf(buf, sizeof buf, "%.1f MB", bytes / 1e6);
  else std::snprintf(buf, sizeof buf, "%.1f kB", bytes / 1e3);
  return buf;
}

void run_sim(SimCliOptions& c) {
  c.sim.sequence = std::stoi(c.sequence, nullptr, 10);
  c.sim.camera = sim::parse_camera_output(c.camera);
  c.sim.firing_jitter = !c.no_firing_jitter;
  c.sim.mark_ground = c.mark_ground;
  c.sim.drive = sim::parse_drive_style(c.drive);
  const sim::SimOptions& o = c.sim;
  sim::validate_options(o);
  if (!c.quiet)
    std::fprintf(stderr, "fusion sim: sequence %s, seed %llu, %s, %zu rings%s, %d threads\n", sim::sequence_name(o.sequence).c_str(),
                 static_cast<unsigned long long>(o.seed),
                 o.poses_file.empty() ? ("procedural trajectory (" + std::string(sim::drive_style_name(o.drive)) + ") of " + std::to_string(o.frames) + " frames").c_str()
                                      : ("poses " + o.poses_file).c_str(),
                 o.rings, o.layer_neighbours_only ? " (the layer and its two neighbours simulated)" : "", o.threads);
  if (!c.quiet && o.camera != sim::CameraOutput::full)
    std::fprintf(stderr, "fusion sim: camera %s\n", o.camera == sim::CameraOutput::none ? "none (laser only)" : "network size (416x128)");
  sim::SimOptions run = o;
  run.progress = !c.quiet;
  const sim::SimReport r = sim::generate_sequence(run, [&](const std::string& line) {
    if (!c.quiet) std::fprintf(stderr, "%s\n", line.c_str());
  });
  const double n = double(r.frames_written);
  const double per_frame = (double(r.velodyne_bytes) + double(r.image_bytes)) / n;
  std::printf("wrote frames %zu..%zu of %zu (%.0f m of trajectory%s) to %s\n", o.first, o.first + r.frames_written - 1,
              r.frames_total, r.trajectory_length_m, r.rebased ? ", poses re-expressed relative to the first" : "",
              r.sequence_dir.c_str());
  std::printf("  speed: %zu frames in %.1f s = %.2f frames/s on %d threads (world built in %.2f s)\n", r.frames_written,
              r.render_seconds, r.frames_per_second, r.threads, r.world_seconds);
  std::printf("  per frame (thread time): camera %.0f ms, PNG %.0f ms, laser %.0f ms, writing %.0f ms\n", 1e3 * r.camera_cpu_s / n,
              1e3 * r.png_cpu_s / n, 1e3 * r.laser_cpu_s / n, 1e3 * r.write_cpu_s / n);
  std::printf("  velodyne: %s, %.0f kB/frame (%zu rings, %.0f points/frame)\n", human(double(r.velodyne_bytes)).c_str(),
              double(r.velodyne_bytes) / n / 1e3, o.layer_neighbours_only ? std::size_t(3) : o.rings, double(r.points) / n);
  std::printf("  image_2:  %s, %.0f kB/frame (PNG level %d, noise %.1f)\n", human(double(r.image_bytes)).c_str(),
              double(r.image_bytes) / n / 1e3, o.png_level, o.noise);
  std::printf("  total:    %.0f kB/frame; disk use of %s now %s (+ %s)\n", per_frame / 1e3, r.sequence_dir.c_str(),
              human(double(directory_bytes(r.sequence_dir))).c_str(), r.poses_path.c_str());
  const double paper_frames = 19798.0;  // KITTI 00 02 03 04 05 06 08 09
  std::printf("  the paper's training split (00 02 03 04 05 06 08 09, 19798 frames) at this rate: %s, %.1f h\n",
              human(paper_frames * per_frame).c_str(), r.frames_per_second > 0 ? paper_frames / r.frames_per_second / 3600.0 : 0.0);
}

}  // namespace

void add_sim_command(CLI::App& app, const CliContext& context) {
  auto opts = std::make_shared<SimCliOptions>();
  sim::SimOptions& o = opts->sim;
  CLI::App* cmd = app.add_subcommand("sim", "Write a synthetic sequence in the KITTI odometry layout (velodyne, image_2, poses)");
  cmd->add_option("--out", o.out_dir, "output root (gets sequences/NN/ and poses/NN.txt)")->required();
  cmd->add_option("--sequence", opts->sequence, "sequence number, 0..99 (written as two digits)")
      ->required()
      ->check(CLI::Validator(
          [](std::string& v) {
            const bool digits = !v.empty() && v.size() <= 2 && v.find_first_not_of("0123456789") == std::string::npos;
            return digits ? std::string() : "expected a sequence number 0..99, got '" + v + "'";
          },
          "0..99"));
  cmd->add_option("--seed", o.seed, "world and noise seed (a non-negative integer)")->required()->check(CLI::NonNegativeNumber);
  CLI::Option* frames = cmd->add_option("--frames", o.frames, "procedural trajectory of N frames (10 Hz)")->check(CLI::Range(1, 100000));
  CLI::Option* poses = cmd->add_option("--poses", o.poses_file, "KITTI poses file to drive along (full 6-DoF ground truth)")
                           ->check(CLI::ExistingFile);
  frames->excludes(poses);
  cmd->add_option("--drive", opts->drive,
                  "with --frames: mixed (city and highway, every manoeuvre) or turns (short city blocks, mostly "
                  "turns: training data for sharp turns)")
      ->capture_default_str()
      ->check(CLI::IsMember({"mixed", "turns"}));
  cmd->add_option("--rings", o.rings, "lasers kept, 1..64 (always the one nearest 0 deg)")->capture_default_str()->check(CLI::Range(1, 64));
  cmd->add_option("--threads", o.threads, "OpenMP threads (frames in parallel)")->capture_default_str()->check(CLI::Range(1, 256));
  cmd->add_option("--first", o.first, "first frame to render")->capture_default_str();
  cmd->add_option("--count", o.count, "frames to render from --first (default: to the end)")->check(CLI::Range(1, 100000));
  cmd->add_option("--png-level", o.png_level, "PNG zlib level 0..9")->capture_default_str()->check(CLI::Range(0, 9));
  cmd->add_option("--noise", o.noise, "camera sensor noise, std. dev. in 8-bit levels (0 halves the PNGs)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--camera", opts->camera,
                  "image_2: full (1241x376), network (416x128: the full frame area-resized in memory, as fusion prep would), "
                  "none (laser only)")
      ->capture_default_str()
      ->check(CLI::IsMember({"full", "network", "none"}));
  cmd->add_flag("--no-firing-jitter", opts->no_firing_jitter,
                "fire the laser at the same azimuths every turn (default: a random phase per turn, as a real HDL-64E drifts)");
  cmd->add_flag("--layer-neighbours-only", o.layer_neighbours_only,
                "of the --rings layout, simulate only the laser nearest 0 deg and the one on each side: the rings "
                "the pre-processing's layer and terrain-free layer read, the same points at a fraction of the cost");
  cmd->add_flag("--mark-ground", opts->mark_ground,
                "diagnosis: ground returns report reflectance 1.0 (no other return does), to count the terrain "
                "in a laser layer (experiments/terrain_share.py)");
  cmd->add_flag("--quiet", opts->quiet, "no progress bar or world summary");
  cmd->callback([opts, context] {
    if (!context.parse_only) run_sim(*opts);
  });
}

}  // namespace fusion::cli
