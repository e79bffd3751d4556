// The training cache that `fusion prep` writes from a KITTI sequence, with this library's own
// pre-processing, so that training reads exactly the numbers inference computes (docs/spec.md §4). Every
// file is a raw little-endian C-order array that numpy can np.memmap; meta.json gives each file's
// dtype and shape (docs/data.md):
//
//   scans.f32    [N][3601]         float32  mean horizontal range per azimuth bin, m (0 = empty)
//   images.u8    [N][128][416][3]  uint8    RGB, area-resized
//   frames.bin   [N]    FrameRecord         laser statistics per frame (layer -1: none)
//   times.f64    [N]               float64  s                          (when the sequence has times)
//   poses.f64    [N][3][4]         float64  camera-0 poses             (when it has poses)
//   pairs.bin    [N-1]  PairRecord          frames (i, i+1): delta_d, delta_theta, classes (poses)
//   meta.json    written last: a folder without it is an incomplete cache
//
// Only the sensors the sequence has are written (scans.f32 needs velodyne/, images.u8 image_2/).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "fusion/data/kitti_sequence.hpp"
#include "fusion/model/model_config.hpp"
#include "fusion/odometer/laser_scan.hpp"

namespace fusion {

inline constexpr const char* kCacheFormatName = "fusion-v1 training cache";
inline constexpr int kCacheFormatVersion = 1;

// One record of pairs.bin (24 bytes, numpy dtype
// [("delta_d","<f8"),("delta_theta","<f8"),("translation_class","<u4"),("rotation_class","<u4")]).
struct PairRecord {
  double delta_d;       // m
  double delta_theta;   // rad
  std::uint32_t translation_class;
  std::uint32_t rotation_class;
};
static_assert(sizeof(PairRecord) == 24);

// One record of frames.bin (20 bytes, numpy dtype [("layer","<i4"),("rings","<u4"),("points","<u4"),
// ("bins_filled","<u4"),("layer_elevation_deg","<f4")]). `points` are the points read.
struct FrameRecord {
  std::int32_t layer;
  std::uint32_t rings;
  std::uint32_t points;
  std::uint32_t bins_filled;
  float layer_elevation_deg;
};
static_assert(sizeof(FrameRecord) == 20);

struct CacheOptions {
  LaserOptions laser;
  // scans.f32 holds the terrain-free layer (laser_scan.hpp, step 5) instead of the layer; meta.json
  // says which ("laser": {"scan": "terrain_free" | "layer"}). A scan of one laser has nothing to
  // tell terrain by: its terrain-free layer is its layer.
  bool terrain_free = false;
  // A scan whose rings cannot be recovered (mixed lasers) or that is cropped stops the cache with a
  // DataError naming the file; with this set, the frame is written without a layer instead (zeros,
  // layer -1; counted in frames_unusable), for a caller that fills such frames from elsewhere
  // (tools/terrain_free_fallback.py).
  bool empty_unusable_frames = false;
  int threads = 2;                   // OpenMP threads for the per-frame work
  std::size_t chunk_frames = 32;     // frames processed in parallel between two ordered writes
  OrdinalBins translation, rotation;  // classes of pairs.bin; default: paper_config(ModelKind::fusion)
  std::string bins_source = "paper_config";  // recorded in meta.json
  CacheOptions();
};

struct CacheSummary {
  std::size_t frames = 0, pairs = 0;
  bool scans = false, images = false, times = false, poses = false;
  std::size_t frames_without_layer = 0;            // requested ring absent, or no usable point
  std::size_t terrain_points = 0;                  // layer returns found to be terrain (every frame)
  std::size_t frames_unusable = 0;                 // written without a layer (CacheOptions::empty_unusable_frames)
  std::map<int, std::size_t> layers_used;          // ring index -> frames
  std::map<std::string, std::size_t> image_sizes;  // "WxH" of the sources -> frames
  std::vector<std::string> files;                  // written, meta.json last
};

// Called from the calling thread after each chunk.
using CacheProgress = std::function<void(std::size_t frames_done, std::size_t frames_total)>;

// Writes the cache into out_dir (created if needed; files of an earlier cache are replaced). Throws
// DataError for unreadable frames (naming the file) and for write failures.
CacheSummary write_training_cache(const KittiSequence& sequence, const std::string& out_dir,
                                  const CacheOptions& options = {}, const CacheProgress& progress = {});

}  // namespace fusion
