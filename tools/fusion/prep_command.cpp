// fusion prep SEQUENCE_DIR OUT_DIR [--layer N] [--scan layer|terrain-free] [--unusable-frames error|empty] [--threads N]
//            [--poses FILE] [--weights FWT]:
// a KITTI sequence (odometry or raw layout) -> the training cache (docs/data.md, training_cache.hpp),
// pre-processed by the same C++ code inference uses. Progress goes to stderr (a bar on a terminal,
// a line per 10 % otherwise); a summary to stdout.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "progress_bar.hpp"
#include "fusion/data/kitti_sequence.hpp"
#include "fusion/data/training_cache.hpp"
#include "fusion/model/weight_file.hpp"

namespace fusion::cli {
namespace {

struct PrepOptions {
  std::string sequence, out, poses, weights;
  std::string scan = "layer";
  std::string unusable_frames = "error";
  int layer = -1;
  int threads = 2;
};


void run_prep(const PrepOptions& o) {
  SequenceOptions so;
  so.poses_path = o.poses;
  const KittiSequence seq = KittiSequence::open(o.sequence, so);
  CacheOptions co;
  co.laser.layer = o.layer;
  co.terrain_free = o.scan == "terrain-free";
  co.empty_unusable_frames = o.unusable_frames == "empty";
  co.threads = o.threads;
  if (!o.weights.empty()) {
    const WeightFile wf = WeightFile::load(o.weights);
    co.translation = wf.config().translation;
    co.rotation = wf.config().rotation;
    co.bins_source = "weights: " + o.weights;
  }
  std::printf("%s: KITTI %s sequence \"%s\", %zu frames (%s%s%s%s)\n", o.sequence.c_str(),
              std::string(kitti_layout_name(seq.layout())).c_str(), seq.name().c_str(), seq.size(),
              seq.has_scans() ? "scans" : "no scans", seq.has_images() ? ", images" : ", no images",
              seq.has_times() ? ", times" : "", seq.has_poses() ? (", poses " + seq.poses_path()).c_str() : ", no poses");
  std::fflush(stdout);
  ProgressBar bar("prep " + seq.name());
  const auto t0 = std::chrono::steady_clock::now();
  const CacheSummary s = write_training_cache(seq, o.out, co, [&bar](std::size_t d, std::size_t t) { bar(d, t); });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf("%s: %zu frames, %zu pairs in %.1f s (%d threads); files:", o.out.c_str(), s.frames, s.pairs, seconds,
              o.threads);
  for (const std::string& f : s.files) std::printf(" %s", f.c_str());
  std::printf("\n");
  if (s.scans) {
    std::printf("  laser layers used (ring: frames):");
    for (const auto& [layer, n] : s.layers_used) std::printf(" %d: %zu", layer, n);
    std::printf("\n");
    if (co.terrain_free) std::printf("  terrain-free layer: %zu terrain returns left out\n", s.terrain_points);
    if (s.frames_unusable > 0)
      std::printf("  %zu frames written without a layer (rings not recoverable or cropped; --unusable-frames empty)\n",
                  s.frames_unusable);
    if (s.frames_without_layer > 0)
      std::printf("  WARNING: %zu frames have no layer %s (their scans are all zeros)\n", s.frames_without_layer,
                  o.layer >= 0 ? ("(ring " + std::to_string(o.layer) + " absent)").c_str() : "(no usable point)");
  }
  if (s.images) {
    std::printf("  image sources (W x H: frames):");
    for (const auto& [size, n] : s.image_sizes) std::printf(" %s: %zu", size.c_str(), n);
    std::printf("\n");
  }
  if (!s.poses) std::printf("  no poses: pairs.bin and poses.f64 not written\n");
}

}  // namespace

void add_prep_command(CLI::App& app, const CliContext& context) {
  auto opts = std::make_shared<PrepOptions>();
  CLI::App* cmd = app.add_subcommand("prep", "Pre-process a KITTI sequence into the training cache (scans.f32, images.u8, pairs.bin, meta.json)");
  cmd->add_option("sequence", opts->sequence, "sequence folder (sequences/NN, or a raw drive folder)")->required();
  cmd->add_option("out", opts->out, "output folder")->required();
  cmd->add_option("--layer", opts->layer, "ring index in point order (default: median elevation closest to 0 deg)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--scan", opts->scan,
                  "what scans.f32 holds: layer, or terrain-free (the layer without the returns the rings beside it "
                  "show to be terrain; docs/data.md, step 5)")
      ->check(CLI::IsMember({"layer", "terrain-free"}))->capture_default_str();
  cmd->add_option("--unusable-frames", opts->unusable_frames,
                  "a scan whose rings cannot be recovered, or a cropped one: error (stop, naming the file) or empty "
                  "(that frame without a layer: zeros, layer -1, counted in meta.json laser.frames_unusable)")
      ->check(CLI::IsMember({"error", "empty"}))->capture_default_str();
  cmd->add_option("--threads", opts->threads, "threads for the per-frame work")->check(CLI::Range(1, 256))->capture_default_str();
  cmd->add_option("--poses", opts->poses, "pose file (default: <sequence>/../../poses/NN.txt when it exists)");
  cmd->add_option("--weights", opts->weights, "take the class bins from this weight file (default: the paper's)");
  cmd->callback([opts, context] {
    if (!context.parse_only) run_prep(*opts);
  });
}

}  // namespace fusion::cli
