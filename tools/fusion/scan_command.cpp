// fusion scan FILE.bin [--layer N] [--rings] [--json] [--out VEC]: one Velodyne scan through the laser
// pre-processing (docs/spec.md §3, docs/data.md): what was read and dropped, the rings recovered from the
// azimuth wrap-arounds, the layer used and how many of the 3601 bins it fills. --out writes the
// 3601-float vector (raw little-endian float32, 14404 bytes).
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "fusion/data/data_error.hpp"
#include "fusion/data/kitti_files.hpp"
#include "fusion/odometer/laser_scan.hpp"

namespace fusion::cli {
namespace {

struct ScanOptions {
  std::string file, out;
  int layer = -1;
  bool json = false, rings = false;
};

void run_scan(const ScanOptions& o) {
  const PointCloud cloud = read_velodyne_bin(o.file);
  const LaserVector v = preprocess_scan(cloud.xyzr, LaserOptions{o.layer});
  const LaserStats& s = v.stats;

  if (!o.out.empty()) {
    std::ofstream out(o.out, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(v.ranges.data()), static_cast<std::streamsize>(v.ranges.size() * sizeof(float)));
    out.close();
    if (!out) throw DataError(o.out, "file", "a writable file", "a write error");
  }

  if (o.json) {
    nlohmann::json j;
    j["file"] = o.file;
    j["points_read"] = s.points_read;
    j["points_dropped"] = s.points_dropped;
    j["dropped_non_finite"] = s.dropped_non_finite;
    j["dropped_at_origin"] = s.dropped_at_origin;
    j["dropped_out_of_range"] = s.dropped_out_of_range;
    j["sweep_direction"] = s.sweep_direction;
    j["rings_found"] = s.rings.size();
    j["layer"] = s.layer;
    j["layer_auto"] = s.layer_auto;
    if (s.layer >= 0) {
      j["layer_median_elevation_deg"] = s.layer_median_elevation_deg;
      j["layer_points"] = s.layer_points;
    }
    j["bins"] = kLaserBins;
    j["bins_filled"] = s.bins_filled;
    j["azimuth_coverage_deg"] = s.coverage_deg;
    j["cropped"] = s.cropped;
    j["mixed_lasers"] = s.mixed_lasers;
    if (s.layer >= 0) j["layer_elevation_spread_deg"] = s.layer_elevation_spread_deg;
    if (!o.out.empty()) j["out"] = o.out;
    if (o.rings) {
      nlohmann::json rings = nlohmann::json::array();
      for (const RingInfo& r : s.rings)
        rings.push_back({{"first_point", r.first_point}, {"points", r.points},
                         {"median_elevation_deg", r.median_elevation_deg},
                         {"azimuth_deg", {r.min_azimuth_deg, r.max_azimuth_deg}}, {"sweep_deg", r.sweep_deg}});
      j["rings"] = rings;
    }
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("%s: %zu points read, %zu dropped (%zu non-finite, %zu at the origin, %zu beyond the sensor's range)\n",
              o.file.c_str(), s.points_read, s.points_dropped, s.dropped_non_finite, s.dropped_at_origin, s.dropped_out_of_range);
  const char* sweep = s.sweep_direction > 0 ? "atan2(y, x) increasing" : s.sweep_direction < 0 ? "atan2(y, x) decreasing" : "undetermined";
  std::printf("  rings found: %zu (sweep: %s)\n", s.rings.size(), sweep);
  if (s.layer >= 0) {
    std::printf("  layer used: %d (%s), median elevation %.3f deg, %zu points\n", s.layer,
                s.layer_auto ? "median elevation closest to 0 deg" : "--layer", s.layer_median_elevation_deg, s.layer_points);
  } else if (!s.layer_auto) {
    std::printf("  layer used: none (ring %d requested, %zu found): the vector is all zeros\n", o.layer, s.rings.size());
  } else {
    std::printf("  layer used: none (no usable point): the vector is all zeros\n");
  }
  if (s.mixed_lasers)
    std::printf("  REFUSED: the layer's elevations spread over %.1f deg (one laser: < %.0f): points of several lasers, "
                "rings not recoverable; the vector is all zeros\n", s.layer_elevation_spread_deg, kMaxLayerElevationSpreadDeg);
  std::printf("  bins filled: %zu of %zu\n", s.bins_filled, kLaserBins);
  std::printf("  azimuth coverage: %.1f deg (the largest ring sweep)%s\n", s.coverage_deg,
              s.cropped ? "; CROPPED: no ring turns a full circle, rings split where the azimuth steps back (the "
                          "models learnt 360-degree layers)" : "");
  if (o.rings) {
    std::printf("  ring  first point  points  median elevation (deg)  azimuth range (deg)  sweep (deg)\n");
    for (std::size_t r = 0; r < s.rings.size(); ++r) {
      const RingInfo& ri = s.rings[r];
      std::printf("  %4zu  %11zu  %6zu  %22.3f  %8.2f .. %7.2f  %11.1f\n", r, ri.first_point, ri.points, ri.median_elevation_deg,
                  ri.min_azimuth_deg, ri.max_azimuth_deg, ri.sweep_deg);
    }
  }
  if (!o.out.empty()) std::printf("  wrote %s (%zu float32, little-endian)\n", o.out.c_str(), v.ranges.size());
}

}  // namespace

void add_scan_command(CLI::App& app) {
  auto opts = std::make_shared<ScanOptions>();
  CLI::App* cmd = app.add_subcommand("scan", "Run one Velodyne .bin scan through the laser pre-processing and print its statistics");
  cmd->add_option("file", opts->file, "scan (.bin, N x 4 float32)")->required();
  cmd->add_option("--layer", opts->layer, "ring index in point order (default: median elevation closest to 0 deg)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--rings", opts->rings, "list every ring");
  cmd->add_flag("--json", opts->json, "print JSON");
  cmd->add_option("--out", opts->out, "write the 3601-bin vector (raw little-endian float32)");
  cmd->callback([opts] { run_scan(*opts); });
}

}  // namespace fusion::cli
