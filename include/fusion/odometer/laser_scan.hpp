// Laser pre-processing (docs/spec.md §3): one 360° layer of a Velodyne scan -> the CNN-Laser input vector.
//
//   points [N][4] (x, y, z, reflectance; velodyne frame: x forward, y left, z up)
//     1. drop points with a non-finite value (or a horizontal range beyond float32), points at
//        zero horizontal range (at the origin or straight above it: no azimuth), and returns no
//        Velodyne of the configured kind delivers: a horizontal range beyond max_range_m (a glitch,
//        or a scan in millimetres) or within min_range_m (inside the vehicle)
//     2. rings from azimuth wrap-arounds in point order (points are stored laser by laser, each laser
//        sweeping azimuth once): with a = atan2(y, x) in (-180°, 180°], the sweep direction is the
//        sign of most small steps between consecutive points (+1 in KITTI: a increases), and a new
//        ring starts where a jumps by more than kRingWrapDeg against it (KITTI: from ~+180° to ~-180°)
//        once the current ring has turned at least kMinRingSweepDeg;
//        a cropped scan (no ring turned kFullTurnSweepDeg: a camera-field-of-view crop, as in KITTI's
//        object benchmark) is split again where the azimuth steps back by more than
//        kCroppedRingBackDeg (modulo 360°, so a crop across the seam stays one ring per laser)
//     3. the layer: the ring whose median elevation atan2(z, hypot(x, y)) is closest to 0° (default),
//        or a ring index given by the caller
//        whose elevations spread (10th to 90th percentile) over more than kMaxLayerElevationSpreadDeg
//        is points of several lasers (rings not recoverable): refused (mixed_lasers, zeros)
//     4. bins [3601]: azimuth in [0°, 360°), bin = round(azimuth / 0.1°) in 0..3600; value = mean
//        horizontal range hypot(x, y) of the layer's points in the bin, 0 where empty
//     5. optionally, the terrain-free layer [3601]: the same bins without the layer's returns that
//        the rings beside it show to be terrain (below), for scan matching. Where the road climbs
//        or dips against the car, the horizontal layer hits the ground and the banks beside the
//        road, at ranges set by the grade, not by the motion: such returns move with the car and
//        pull ICP towards a short motion. A return is terrain when the nearest return of the ring
//        below (within kTerrainSearchDeg of azimuth) lies nearer by at least kTerrainMinRunM and
//        the segment up to it rises at most kTerrainMaxSlopeDeg (a wall: ~90°), and the ring above
//        has no return there or one farther by more than kTerrainClearanceM + kTerrainClearanceShare
//        of the range (it passes over: a wall or a trunk would stop it at about the same range).
//        Without a ring on either side (a one-laser scan, the lowest or the highest ring as the
//        layer) nothing is terrain: a wall far behind a road that the ring below hits looks like
//        a bank until the ring above shows it.
//
// Any input gives a result: an empty scan or a missing layer gives a vector of zeros (layer = -1);
// so does a layer of mixed lasers (stats say why). A cropped scan gives its layer's bins, flagged
// `cropped` with its azimuth coverage: the models were trained on full turns, so the Odometer
// refuses it (fault laser_cropped) and `fusion prep` warns.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "fusion/odometer/options.hpp"  // kLaserBins, kLaserBinWidthDeg, LaserOptions

namespace fusion {

// A jump of atan2(y, x) this large against the sweep direction is a wrap-around (a new ring). KITTI's
// wraps are >= 290° (gaps at the ring ends), steps inside a ring go back by at most 0.02°; 90° keeps
// rings apart even when up to 270° of azimuth is missing around a ring boundary.
inline constexpr double kRingWrapDeg = 90.0;
// A wrap-around only ends a ring that has turned this far (steps taken modulo 360°): a laser whose
// sweep overshoots the ±180° seam by a point or two (seen in simulated scans) jitters across it,
// and each crossing would otherwise start a ring of one or two points.
inline constexpr double kMinRingSweepDeg = 10.0;
// A scan none of whose rings turned this far is cropped (KITTI's full rings turn ~359°; the object
// benchmark's camera-field-of-view crop leaves ~80-90°; a ring with a gap still turns across it).
inline constexpr double kFullTurnSweepDeg = 300.0;
// The terrain test of step 5 (docs/results.md, "Terrain returns").
inline constexpr double kTerrainSearchDeg = 0.5;
inline constexpr double kTerrainMinRunM = 0.2;
inline constexpr double kTerrainMaxSlopeDeg = 35.0;
inline constexpr double kTerrainClearanceM = 1.0;
inline constexpr double kTerrainClearanceShare = 0.03;
// A scan of ONE laser (all its points within kMaxLayerElevationSpreadDeg of elevation) is one ring
// whatever its azimuth steps, covering 360° less its widest empty sector, and is never judged
// cropped: one laser cannot tell a crop from sectors with no returns (the horizontal laser on an
// open highway: the simulator's 1-ring scans at 2 m/frame show 75° empty behind, or 293 returns
// over 172°). With more lasers the low ones hit the ground all round, so a crop shows.
// In a cropped scan a step back by more than this (modulo 360°) starts a ring: each laser starts
// again at the crop's first azimuth. Steps inside a KITTI ring go back by at most 0.005-0.02°.
inline constexpr double kCroppedRingBackDeg = 5.0;
// One laser's points lie within a few degrees of elevation (KITTI's real scan: 10th-90th percentile
// spread at most 4.4°, close returns off the beam's nominal angle); 64 lasers mixed: ~20°.
inline constexpr double kMaxLayerElevationSpreadDeg = 8.0;

struct RingInfo {
  std::size_t first_point = 0;      // index in the scan of the ring's first kept point
  std::size_t points = 0;           // kept points in the ring
  double median_elevation_deg = 0;  // mean of the two middle values for an even count
  double min_azimuth_deg = 0, max_azimuth_deg = 0;  // atan2(y, x), (-180, 180]
  double sweep_deg = 0;             // how far the ring turned (steps modulo 360°, in the sweep direction)
};

struct LaserStats {
  std::size_t points_read = 0;
  std::size_t points_dropped = 0;  // = dropped_non_finite + dropped_at_origin + dropped_out_of_range
  std::size_t dropped_non_finite = 0, dropped_at_origin = 0;
  std::size_t dropped_out_of_range = 0;  // beyond max_range_m or within min_range_m
  int sweep_direction = 0;         // +1: atan2(y, x) increases in point order; -1: decreases; 0: no steps
  std::vector<RingInfo> rings;     // rings found, in point order
  int layer = -1;                  // ring used; -1 if none (empty scan, or the requested ring is absent)
  bool layer_auto = true;          // chosen by median elevation
  double layer_median_elevation_deg = 0.0;
  std::size_t layer_points = 0;
  double layer_elevation_spread_deg = 0.0;  // 10th to 90th percentile of the layer's elevations
  std::size_t bins_filled = 0;
  bool cropped = false;            // no ring turned kFullTurnSweepDeg (never for a one-laser scan)
  double coverage_deg = 0.0;       // the largest ring sweep: the azimuth the scan covers
  bool mixed_lasers = false;       // the layer's elevations spread beyond kMaxLayerElevationSpreadDeg: refused
  // Step 5, when asked for: the layer's returns found to be terrain, and the bins left filled.
  std::size_t terrain_points = 0;
  std::size_t terrain_free_bins = 0;
};

struct LaserVector {
  std::vector<float> ranges;        // [kLaserBins], mean horizontal range in m, 0 where empty
  std::vector<float> terrain_free;  // [kLaserBins], step 5: ranges without the terrain returns
  LaserStats stats;
};

// points: [N][4] floats (a PointCloud's xyzr); a trailing partial point is ignored.
LaserVector preprocess_scan(std::span<const float> points, const LaserOptions& options = {});

// The same pre-processing for a per-frame loop: every buffer is reserved at construction, so `run`
// allocates nothing, throws nothing and gives preprocess_scan's result for scans of up to
// `max_points` points in up to `max_rings` rings. A larger scan is refused, not truncated:
// ranges all zero, layer -1, and the Result says why. Memory: ~40 bytes per point of capacity.
class LaserPreprocessor {
 public:
  enum class Result { ok, too_many_points, too_many_rings, wrong_output_size, mixed_lasers };
  explicit LaserPreprocessor(std::size_t max_points = 262144, std::size_t max_rings = 256);

  // points [N][4] -> ranges [kLaserBins] (any other size: wrong_output_size), and the terrain-free
  // layer into `terrain_free` when it has kLaserBins entries (step 5; left alone when empty).
  Result run(std::span<const float> points, std::span<float> ranges, const LaserOptions& options = {},
             std::span<float> terrain_free = {}) noexcept;
  // Of the last run; `rings` holds at most max_rings + 1 entries.
  const LaserStats& stats() const { return stats_; }
  std::size_t max_points() const { return max_points_; }
  std::size_t max_rings() const { return max_rings_; }

  struct KeptPoint {
    std::size_t index;     // in the scan
    double azimuth_deg;    // atan2(y, x), (-180, 180]
    double elevation_tan;  // z / range: tan(elevation), monotonic in it, so the median needs no atan per point
    double range;          // hypot(x, y), > 0
  };

 private:
  Result split_rings(bool cropped) noexcept;
  bool single_laser() noexcept;
  double occupied_azimuth_deg() noexcept;
  void bin_terrain_free(std::size_t a, std::size_t b, std::span<float> out) noexcept;
  void index_ring(std::size_t ring, std::vector<std::uint32_t>& cells) noexcept;
  std::size_t nearest_in(const std::vector<std::uint32_t>& cells, double azimuth_deg) const noexcept;

  std::size_t max_points_, max_rings_;
  std::vector<KeptPoint> kept_;
  std::vector<double> elevations_;
  std::vector<std::size_t> ring_start_;
  std::vector<double> ring_sweep_;
  std::vector<double> sum_;
  std::vector<std::uint32_t> count_;
  std::vector<std::uint8_t> occupied_;  // [3600] 0.1° azimuth cells with a point (single-laser scans)
  // [3600] 0.1° azimuth cells of the rings below and above the layer: kept index + 1, 0 empty (step 5)
  std::vector<std::uint32_t> cells_below_, cells_above_;
  LaserStats stats_;
};

// The bin of an azimuth in degrees (any finite value; it is brought into [0, 360) first).
std::size_t laser_bin(double azimuth_deg);

}  // namespace fusion
