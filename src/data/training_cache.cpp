// The training cache writer (see training_cache.hpp). Frames are processed in chunks: the frames of
// a chunk are read and pre-processed in parallel (OpenMP, one frame per iteration), then appended to
// the output files in frame order by the calling thread, so the files are the same for any thread
// count. meta.json is written to a temporary name and renamed last.
#include "fusion/data/training_cache.hpp"

#include <algorithm>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <system_error>

#include "fusion/data/data_error.hpp"
#include "fusion/odometer/planar_motion.hpp"
#include "fusion/data/camera_image.hpp"
#include "fusion/model/weight_writer.hpp"

namespace fusion {

namespace fs = std::filesystem;

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

class OutFile {
 public:
  OutFile(const fs::path& path) : path_(path.string()), out_(path, std::ios::binary | std::ios::trunc) {
    if (!out_) throw DataError(path_, "file", "a writable file", std::string("cannot open (") + std::strerror(errno) + ")");
  }
  void write(const void* data, std::size_t bytes) {
    out_.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
    if (!out_) throw DataError(path_, "byte " + std::to_string(written_), "a successful write", "a write error (disk full?)");
    written_ += bytes;
  }
  void close() {
    out_.close();
    if (!out_) throw DataError(path_, "file", "a successful close", "a write error");
  }

 private:
  std::string path_;
  std::ofstream out_;
  std::size_t written_ = 0;
};

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

// The shortest text that reads back as the same double (0.1, not 0.10000000000000001).
std::string json_number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string absolute_path(const std::string& p) {
  std::error_code ec;
  const fs::path a = fs::absolute(p, ec);
  return ec ? p : a.lexically_normal().string();
}

struct Slot {
  LaserVector scan;
  RgbImage image;
  std::string source_size;
  std::exception_ptr error;
  bool unusable = false;  // written without a layer (CacheOptions::empty_unusable_frames)
};

void process_frame(const KittiSequence& seq, std::size_t i, const CacheOptions& o, Slot& slot) {
  if (seq.has_scans()) {
    const PointCloud cloud = seq.read_scan(i);
    slot.scan = preprocess_scan(cloud.xyzr, o.laser);
    LaserStats& st = slot.scan.stats;
    slot.unusable = false;
    if (o.empty_unusable_frames && (st.mixed_lasers || st.cropped)) {
      std::fill(slot.scan.ranges.begin(), slot.scan.ranges.end(), 0.0f);
      std::fill(slot.scan.terrain_free.begin(), slot.scan.terrain_free.end(), 0.0f);
      st.layer = -1;
      st.bins_filled = 0;
      st.terrain_points = 0;
      slot.unusable = true;
    }
    char found[200];
    if (!slot.unusable && st.mixed_lasers) {
      std::snprintf(found, sizeof found, "%zu rings, azimuth coverage %.1f deg, layer %d with elevations spread over %.1f deg",
                    st.rings.size(), st.coverage_deg, st.layer, st.layer_elevation_spread_deg);
      throw DataError(seq.scan_path(i), "laser rings",
                      "one ring per laser (elevations of the layer within " + std::to_string(int(kMaxLayerElevationSpreadDeg)) +
                          " deg; points stored laser by laser, docs/data.md)",
                      found);
    }
    if (!slot.unusable && st.cropped) {
      std::snprintf(found, sizeof found, "a cropped scan: %zu rings, azimuth coverage %.1f deg", st.rings.size(), st.coverage_deg);
      throw DataError(seq.scan_path(i), "laser azimuth coverage",
                      "full 360-degree rings (a ring turning >= " + std::to_string(int(kFullTurnSweepDeg)) +
                          " deg; the models learn full layers)",
                      found);
    }
  }
  if (seq.has_images()) {
    const RgbImage src = seq.read_image(i);
    slot.source_size = std::to_string(src.width) + "x" + std::to_string(src.height);
    slot.image = area_resize(src, kCameraInputWidth, kCameraInputHeight);
  }
}

}  // namespace

CacheOptions::CacheOptions() {
  const ModelConfig c = paper_config(ModelKind::fusion);
  translation = c.translation;
  rotation = c.rotation;
}

namespace {

// The output folder, created; an old meta.json (what marks a complete cache) and the old arrays removed.
fs::path prepare_folder(const std::string& out_dir) {
  const fs::path dir(out_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec)) throw DataError(out_dir, "folder", "a folder that can be created", ec ? ec.message() : "not a folder");
  const fs::path meta_path = dir / "meta.json";
  fs::remove(meta_path, ec);  // an interrupted run must not leave a valid-looking cache behind
  if (fs::exists(meta_path, ec)) throw DataError(meta_path.string(), "file", "a removable old meta.json", "cannot remove it");

  for (const fs::path& stale : {dir / "scans.f32", dir / "images.u8", dir / "frames.bin", dir / "times.f64",
                                 dir / "poses.f64", dir / "pairs.bin"})
    fs::remove(stale, ec);
  return dir;
}

// scans.f32, frames.bin and images.u8: frames pre-processed in parallel, a chunk at a time, written in
// order; the first frame that fails stops the cache with its error.
void write_frame_arrays(const KittiSequence& seq, const fs::path& dir, const CacheOptions& o,
                        const CacheProgress& progress, CacheSummary& sum) {
  const std::size_t n = seq.size();
  const std::size_t chunk = std::max<std::size_t>(1, o.chunk_frames);
  const int threads = std::max(1, o.threads);
  std::optional<OutFile> scans, images, frames;
  if (sum.scans) {
    scans.emplace(dir / "scans.f32");
    frames.emplace(dir / "frames.bin");
  }
  if (sum.images) images.emplace(dir / "images.u8");

  std::vector<Slot> slots(chunk);
  for (std::size_t start = 0; start < n; start += chunk) {
    const std::size_t count = std::min(chunk, n - start);
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
    for (std::ptrdiff_t k = 0; k < static_cast<std::ptrdiff_t>(count); ++k) {
      Slot& slot = slots[static_cast<std::size_t>(k)];
      slot.error = nullptr;
      try {
        process_frame(seq, start + static_cast<std::size_t>(k), o, slot);
      } catch (...) {
        slot.error = std::current_exception();
      }
    }
    for (std::size_t k = 0; k < count; ++k) {
      Slot& slot = slots[k];
      if (slot.error) std::rethrow_exception(slot.error);
      if (scans) {
        const LaserStats& st = slot.scan.stats;
        scans->write((o.terrain_free ? slot.scan.terrain_free : slot.scan.ranges).data(), kLaserBins * sizeof(float));
        sum.terrain_points += st.terrain_points;
        sum.frames_unusable += slot.unusable ? 1 : 0;
        const FrameRecord rec{st.layer, static_cast<std::uint32_t>(st.rings.size()),
                              static_cast<std::uint32_t>(std::min<std::size_t>(st.points_read, UINT32_MAX)),
                              static_cast<std::uint32_t>(st.bins_filled),
                              static_cast<float>(st.layer >= 0 ? st.layer_median_elevation_deg : 0.0)};
        frames->write(&rec, sizeof rec);
        if (st.layer < 0)
          ++sum.frames_without_layer;
        else
          ++sum.layers_used[st.layer];
      }
      if (images) {
        images->write(slot.image.pixels.data(), slot.image.pixels.size());
        ++sum.image_sizes[slot.source_size];
      }
    }
    if (progress) progress(start + count, n);
  }
  if (scans) {
    scans->close();
    frames->close();
    sum.files.push_back("scans.f32");
    sum.files.push_back("frames.bin");
  }
  if (images) {
    images->close();
    sum.files.push_back("images.u8");
  }
}

// times.f64, poses.f64 and pairs.bin (ground-truth motions and their classes), when the sequence has them.
void write_sequence_arrays(const KittiSequence& seq, const fs::path& dir, const CacheOptions& o, CacheSummary& sum) {
  const std::size_t n = seq.size();
  if (sum.times) {
    OutFile f(dir / "times.f64");
    f.write(seq.times().data(), n * sizeof(double));
    f.close();
    sum.files.push_back("times.f64");
  }
  if (sum.poses) {
    OutFile f(dir / "poses.f64");
    for (const Pose& p : seq.poses()) f.write(p.m.data(), sizeof p.m);
    f.close();
    sum.files.push_back("poses.f64");
    const std::vector<PlanarMotion> motions = ground_truth_motions(seq.poses());
    std::vector<PairRecord> pairs;
    pairs.reserve(motions.size());
    for (const PlanarMotion& m : motions) {
      const MotionClasses c = motion_classes(m, o.translation, o.rotation);
      pairs.push_back(PairRecord{m.delta_d, m.delta_theta, c.translation, c.rotation});
    }
    OutFile pf(dir / "pairs.bin");
    pf.write(pairs.data(), pairs.size() * sizeof(PairRecord));
    pf.close();
    sum.pairs = pairs.size();
    sum.files.push_back("pairs.bin");
  }

}

// meta.json, by hand (the library does not depend on a JSON library); fixed key order.
std::string meta_json(const KittiSequence& seq, const CacheOptions& o, const CacheSummary& sum) {
  const std::size_t n = seq.size();
  std::ostringstream j;
  const std::string N = std::to_string(n);
  j << "{\n";
  j << "  \"format\": " << json_string(kCacheFormatName) << ",\n";
  j << "  \"version\": " << kCacheFormatVersion << ",\n";
  j << "  \"sequence\": " << json_string(absolute_path(seq.dir())) << ",\n";
  j << "  \"name\": " << json_string(seq.name()) << ",\n";
  j << "  \"layout\": " << json_string(std::string(kitti_layout_name(seq.layout()))) << ",\n";
  j << "  \"frames\": " << n << ",\n";
  j << "  \"pairs\": " << sum.pairs << ",\n";
  j << "  \"byte_order\": \"little\",\n";
  j << "  \"arrays\": {";
  const char* sep = "\n";
  if (sum.scans) {
    j << sep << "    \"scans\": {\"file\": \"scans.f32\", \"dtype\": \"<f4\", \"shape\": [" << N << ", " << kLaserBins
      << "], \"unit\": \"m\"},\n";
    j << "    \"frames\": {\"file\": \"frames.bin\", \"dtype\": [[\"layer\", \"<i4\"], [\"rings\", \"<u4\"], [\"points\", "
         "\"<u4\"], [\"bins_filled\", \"<u4\"], [\"layer_elevation_deg\", \"<f4\"]], \"shape\": ["
      << N << "]}";
    sep = ",\n";
  }
  if (sum.images) {
    j << sep << "    \"images\": {\"file\": \"images.u8\", \"dtype\": \"|u1\", \"shape\": [" << N << ", "
      << kCameraInputHeight << ", " << kCameraInputWidth << ", 3], \"channels\": \"RGB\"}";
    sep = ",\n";
  }
  if (sum.times) {
    j << sep << "    \"times\": {\"file\": \"times.f64\", \"dtype\": \"<f8\", \"shape\": [" << N << "], \"unit\": \"s\"}";
    sep = ",\n";
  }
  if (sum.poses) {
    j << sep << "    \"poses\": {\"file\": \"poses.f64\", \"dtype\": \"<f8\", \"shape\": [" << N << ", 3, 4]},\n";
    j << "    \"pairs\": {\"file\": \"pairs.bin\", \"dtype\": [[\"delta_d\", \"<f8\"], [\"delta_theta\", \"<f8\"], "
         "[\"translation_class\", \"<u4\"], [\"rotation_class\", \"<u4\"]], \"shape\": ["
      << sum.pairs << "], \"pair\": \"frames (i, i + 1)\", \"units\": {\"delta_d\": \"m\", \"delta_theta\": \"rad\"}}";
  }
  j << "\n  },\n";
  j << "  \"laser\": {\"bins\": " << kLaserBins << ", \"bin_width_deg\": " << json_number(kLaserBinWidthDeg)
    << ", \"layer\": " << (o.laser.layer < 0 ? std::string("\"auto\"") : std::to_string(o.laser.layer))
    << ", \"scan\": \"" << (o.terrain_free ? "terrain_free" : "layer") << "\", \"terrain_points\": " << sum.terrain_points
    << ", \"frames_unusable\": " << sum.frames_unusable
    << ", \"frames_without_layer\": " << sum.frames_without_layer << ", \"layers_used\": {";
  sep = "";
  for (const auto& [layer, frames_used] : sum.layers_used) {
    j << sep << "\"" << layer << "\": " << frames_used;
    sep = ", ";
  }
  j << "}},\n";
  j << "  \"camera\": {\"height\": " << kCameraInputHeight << ", \"width\": " << kCameraInputWidth
    << ", \"resize\": \"area\", \"source_sizes\": {";
  sep = "";
  for (const auto& [size, frames_used] : sum.image_sizes) {
    j << sep << json_string(size) << ": " << frames_used;
    sep = ", ";
  }
  j << "}},\n";
  j << "  \"classes\": {\"source\": " << json_string(o.bins_source) << ",\n";
  j << "    \"translation\": {\"classes\": " << o.translation.classes << ", \"lo\": " << json_number(o.translation.lo)
    << ", \"width\": " << json_number(o.translation.width) << ", \"unit\": \"m\"},\n";
  j << "    \"rotation\": {\"classes\": " << o.rotation.classes << ", \"lo\": " << json_number(o.rotation.lo)
    << ", \"width\": " << json_number(o.rotation.width) << ", \"unit\": \"rad\", \"lo_deg\": "
    << json_number(o.rotation.lo * kRadToDeg) << ", \"width_deg\": " << json_number(o.rotation.width * kRadToDeg) << "}}\n";
  j << "}\n";
  return j.str();
}

// meta.json written last, through a rename, so that a folder with it is a complete cache.
void write_meta(const fs::path& dir, const std::string& text) {
  const fs::path meta_path = dir / "meta.json";
  std::error_code ec;
  const fs::path tmp = dir / "meta.json.tmp";
  {
    OutFile f(tmp);
    f.write(text.data(), text.size());
    f.close();
  }
  fs::rename(tmp, meta_path, ec);
  if (ec) throw DataError(meta_path.string(), "file", "a rename from meta.json.tmp", ec.message());
}

}  // namespace

CacheSummary write_training_cache(const KittiSequence& seq, const std::string& out_dir, const CacheOptions& o,
                                  const CacheProgress& progress) {
  const fs::path dir = prepare_folder(out_dir);
  CacheSummary sum;
  sum.frames = seq.size();
  sum.scans = seq.has_scans();
  sum.images = seq.has_images();
  sum.times = seq.has_times();
  sum.poses = seq.has_poses();
  write_frame_arrays(seq, dir, o, progress, sum);
  write_sequence_arrays(seq, dir, o, sum);
  write_meta(dir, meta_json(seq, o, sum));
  sum.files.push_back("meta.json");
  return sum;
}

}  // namespace fusion
