// Laser pre-processing (see laser_scan.hpp): drop, recover rings, choose the layer, bin. Every
// buffer is a LaserPreprocessor member reserved at construction, so `run` never allocates.
//
// One pass keeps the usable points with their azimuth, elevation and horizontal range (double
// precision from the float inputs); a second splits them into rings at the wrap-arounds; medians pick
// the layer; a last pass averages the layer's ranges per bin.
#include "fusion/odometer/laser_scan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fusion {

using KeptPoint = LaserPreprocessor::KeptPoint;

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// The median elevation in degrees of points given by tan(elevation): the median is taken on the
// tangents (the order is the same) and only the one or two middle values go through atan.
double median_elevation_deg(std::vector<double>& tans) {
  const std::size_t n = tans.size();
  if (n == 0) return 0.0;
  const auto mid = tans.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(tans.begin(), mid, tans.end());
  const double upper = std::atan(*mid) * kRadToDeg;
  if (n % 2 == 1) return upper;
  const double lower = std::atan(*std::max_element(tans.begin(), mid)) * kRadToDeg;
  return 0.5 * (lower + upper);
}

// The 10th to 90th percentile spread, in degrees, of elevations given by their tangents (reordered).
double percentile_spread_deg(std::vector<double>& tans) {
  const std::size_t n = tans.size();
  if (n < 2) return 0.0;
  const auto lo = tans.begin() + static_cast<std::ptrdiff_t>(n / 10);
  const auto hi = tans.begin() + static_cast<std::ptrdiff_t>((9 * n) / 10);
  std::nth_element(tans.begin(), hi, tans.end());
  std::nth_element(tans.begin(), lo, hi);
  return (std::atan(*hi) - std::atan(*lo)) * kRadToDeg;
}

}  // namespace

// Rings of `kept_` into ring_start_ (indices into kept_, with kept_.size() last) and ring_sweep_.
// Full-turn rule: a jump against the sweep by more than kRingWrapDeg (raw azimuths: the seam).
// Cropped rule: a step back by more than kCroppedRingBackDeg modulo 360° (the seam is a small step),
// or a step that would turn the ring past kFullTurnSweepDeg.
// Either only once the ring has turned kMinRingSweepDeg.
LaserPreprocessor::Result LaserPreprocessor::split_rings(bool cropped) noexcept {
  const std::vector<KeptPoint>& kept = kept_;
  const double direction = stats_.sweep_direction < 0 ? -1.0 : 1.0;
  // `swept`: how far the current ring has turned (sum of the steps taken modulo 360°, in the sweep
  // direction; at most its largest value so far). A wrap counts only once the ring has turned
  // kMinRingSweepDeg, so points that jitter across the ±180° seam do not make rings of 1-2 points.
  std::vector<std::size_t>& ring_start = ring_start_;
  ring_start.clear();
  ring_sweep_.clear();
  ring_start.push_back(0);
  double turned = 0.0, swept = 0.0;
  for (std::size_t k = 1; k < kept.size(); ++k) {
    const double d = kept[k].azimuth_deg - kept[k - 1].azimuth_deg;
    const double step = direction * std::remainder(d, 360.0);
    // Cropped: also a forward step that would make the ring turn a full circle (which no ring of a
    // cropped scan does): the next ring's start in a crop wider than 180°.
    const bool wrap = cropped ? step < -kCroppedRingBackDeg || turned + step > kFullTurnSweepDeg
                              : direction * d < -kRingWrapDeg;
    if (wrap && swept >= kMinRingSweepDeg) {
      // One more ring than the capacity is allowed: the last one may be dropped as an overshoot.
      if (ring_start.size() > max_rings_) return Result::too_many_rings;
      ring_start.push_back(k);
      ring_sweep_.push_back(swept);
      turned = swept = 0.0;
      continue;
    }
    turned += step;
    swept = std::max(swept, turned);
  }
  // The same at the end of the scan: the last ring's overshoot past the seam is not a ring of its own.
  if (ring_start.size() > 1 && swept < kMinRingSweepDeg) {
    ring_start.pop_back();
    swept = ring_sweep_.back() + std::max(0.0, swept);
    ring_sweep_.pop_back();
  }
  if (ring_start.size() > max_rings_) return Result::too_many_rings;
  ring_start.push_back(kept.size());
  ring_sweep_.push_back(swept);
  return Result::ok;
}

// Every kept point within kMaxLayerElevationSpreadDeg (10th to 90th percentile): a one-laser scan.
bool LaserPreprocessor::single_laser() noexcept {
  elevations_.clear();
  for (const KeptPoint& p : kept_) elevations_.push_back(p.elevation_tan);
  return percentile_spread_deg(elevations_) <= kMaxLayerElevationSpreadDeg;
}

// 360° less the widest circular run of 0.1° azimuth cells without a kept point.
double LaserPreprocessor::occupied_azimuth_deg() noexcept {
  const std::size_t cells = occupied_.size();
  std::fill(occupied_.begin(), occupied_.end(), std::uint8_t{0});
  for (const KeptPoint& p : kept_) occupied_[laser_bin(p.azimuth_deg) % cells] = 1;
  std::size_t widest = 0, run = 0;
  for (std::size_t k = 0; k < 2 * cells; ++k) {  // twice round: a run across cell 0 counts whole
    run = occupied_[k % cells] ? 0 : std::min(run + 1, cells);
    widest = std::max(widest, run);
  }
  return double(cells - widest) * kLaserBinWidthDeg;
}

std::size_t laser_bin(double azimuth_deg) {
  double a = std::fmod(azimuth_deg, 360.0);
  if (a < 0.0) a += 360.0;
  if (!(a < 360.0)) a = 0.0;  // -tiny + 360 rounds to 360; NaN (never passed here) goes to bin 0
  const double b = std::round(a / kLaserBinWidthDeg);
  return b >= double(kLaserBins - 1) ? kLaserBins - 1 : static_cast<std::size_t>(b);
}

// The kept points of ring `ring` into 0.1° azimuth cells (the last point of a cell wins: rings are
// about as dense as the cells, and the lookup searches the cells around anyway).
void LaserPreprocessor::index_ring(std::size_t ring, std::vector<std::uint32_t>& cells) noexcept {
  std::fill(cells.begin(), cells.end(), 0u);
  for (std::size_t k = ring_start_[ring]; k < ring_start_[ring + 1]; ++k)
    cells[laser_bin(kept_[k].azimuth_deg) % cells.size()] = static_cast<std::uint32_t>(k + 1);
}

// The kept index of the point of an indexed ring nearest in azimuth, within kTerrainSearchDeg;
// kept_.size() when there is none.
std::size_t LaserPreprocessor::nearest_in(const std::vector<std::uint32_t>& cells, double azimuth_deg) const noexcept {
  const long n = static_cast<long>(cells.size());
  const long centre = static_cast<long>(laser_bin(azimuth_deg) % cells.size());
  const long reach = static_cast<long>(std::ceil(kTerrainSearchDeg / kLaserBinWidthDeg)) + 1;
  std::size_t best = kept_.size();
  double best_gap = kTerrainSearchDeg;
  for (long c = centre - reach; c <= centre + reach; ++c) {
    const std::uint32_t v = cells[static_cast<std::size_t>(((c % n) + n) % n)];
    if (v == 0) continue;
    const double gap = std::fabs(std::remainder(kept_[v - 1].azimuth_deg - azimuth_deg, 360.0));
    if (gap <= best_gap) best_gap = gap, best = v - 1;
  }
  return best;
}

// Step 5: the layer's points [a, b) of kept_ binned as in step 4, less those the rings beside the
// layer show to be terrain (laser_scan.hpp).
void LaserPreprocessor::bin_terrain_free(std::size_t a, std::size_t b, std::span<float> out) noexcept {
  LaserStats& st = stats_;
  const double layer_elevation = st.layer_median_elevation_deg;
  // The rings nearest the layer in median elevation, below and above it.
  std::size_t below = st.rings.size(), above = st.rings.size();
  for (std::size_t r = 0; r < st.rings.size(); ++r) {
    const double e = st.rings[r].median_elevation_deg;
    if (static_cast<int>(r) == st.layer) continue;
    if (e < layer_elevation && (below == st.rings.size() || e > st.rings[below].median_elevation_deg)) below = r;
    if (e > layer_elevation && (above == st.rings.size() || e < st.rings[above].median_elevation_deg)) above = r;
  }
  // Both rings are needed: without the one above, a wall far behind the road that the ring below
  // hits would look like terrain.
  const bool test = below < st.rings.size() && above < st.rings.size();
  if (test) index_ring(below, cells_below_), index_ring(above, cells_above_);
  const double max_slope = std::tan(kTerrainMaxSlopeDeg / kRadToDeg);
  std::fill(sum_.begin(), sum_.end(), 0.0);
  std::fill(count_.begin(), count_.end(), 0u);
  for (std::size_t k = a; k < b; ++k) {
    const KeptPoint& p = kept_[k];
    bool terrain = false;
    if (test) {
      const std::size_t q = nearest_in(cells_below_, p.azimuth_deg);
      if (q < kept_.size()) {
        const double run = p.range - kept_[q].range;
        const double rise = p.elevation_tan * p.range - kept_[q].elevation_tan * kept_[q].range;
        if (run >= kTerrainMinRunM && rise <= max_slope * run) {
          const std::size_t u = nearest_in(cells_above_, p.azimuth_deg);
          terrain = u >= kept_.size() ||
                    kept_[u].range - p.range > kTerrainClearanceM + kTerrainClearanceShare * p.range;
        }
      }
    }
    if (terrain) {
      ++st.terrain_points;
      continue;
    }
    const std::size_t bin = laser_bin(p.azimuth_deg);
    sum_[bin] += p.range;
    ++count_[bin];
  }
  for (std::size_t i = 0; i < kLaserBins; ++i)
    if (count_[i] > 0) {
      out[i] = static_cast<float>(sum_[i] / count_[i]);
      ++st.terrain_free_bins;
    }
}

LaserPreprocessor::LaserPreprocessor(std::size_t max_points, std::size_t max_rings)
    : max_points_(max_points), max_rings_(max_rings), sum_(kLaserBins, 0.0), count_(kLaserBins, 0),
      occupied_(kLaserBins - 1, 0), cells_below_(kLaserBins - 1, 0), cells_above_(kLaserBins - 1, 0) {
  kept_.reserve(max_points);
  elevations_.reserve(max_points);
  ring_start_.reserve(max_rings + 2);
  ring_sweep_.reserve(max_rings + 2);
  stats_.rings.reserve(max_rings + 1);
}

LaserPreprocessor::Result LaserPreprocessor::run(std::span<const float> points, std::span<float> ranges,
                                                 const LaserOptions& options, std::span<float> terrain_free) noexcept {
  std::fill(ranges.begin(), ranges.end(), 0.0f);
  std::fill(terrain_free.begin(), terrain_free.end(), 0.0f);
  stats_.terrain_points = stats_.terrain_free_bins = 0;
  stats_.rings.clear();
  LaserStats& st = stats_;
  st.points_read = st.points_dropped = st.dropped_non_finite = st.dropped_at_origin = st.dropped_out_of_range = 0;
  st.sweep_direction = 0;
  st.layer = -1;
  st.layer_median_elevation_deg = 0.0;
  st.layer_points = st.bins_filled = 0;
  st.layer_auto = options.layer < 0;
  st.layer_elevation_spread_deg = st.coverage_deg = 0.0;
  st.cropped = st.mixed_lasers = false;
  if (ranges.size() != kLaserBins) return Result::wrong_output_size;
  const std::size_t n = points.size() / 4;
  st.points_read = n;
  if (n > max_points_) return Result::too_many_points;

  // 1. Usable points.
  std::vector<KeptPoint>& kept = kept_;
  kept.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = points.data() + 4 * i;
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]) || !std::isfinite(p[3])) {
      ++st.dropped_non_finite;
      continue;
    }
    const double x = p[0], y = p[1], z = p[2];
    const double range = std::hypot(x, y);
    if (range > std::numeric_limits<float>::max()) {  // its range would be inf in the float vector
      ++st.dropped_non_finite;
      continue;
    }
    if (!(range > 0.0)) {
      ++st.dropped_at_origin;
      continue;
    }
    if (range > options.max_range_m || range < options.min_range_m) {
      ++st.dropped_out_of_range;
      continue;
    }
    kept.push_back({i, std::atan2(y, x) * kRadToDeg, z / range, range});
  }
  st.points_dropped = st.dropped_non_finite + st.dropped_at_origin + st.dropped_out_of_range;
  if (kept.empty()) return Result::ok;

  // 2. Sweep direction from the small steps, then rings at the wrap-arounds against it.
  std::size_t up = 0, down = 0;
  for (std::size_t k = 1; k < kept.size(); ++k) {
    const double d = kept[k].azimuth_deg - kept[k - 1].azimuth_deg;
    if (d > 0.0 && d < 180.0) ++up;
    if (d < 0.0 && d > -180.0) ++down;
  }
  st.sweep_direction = up == 0 && down == 0 ? 0 : up >= down ? 1 : -1;
  Result split = split_rings(false);
  if (split != Result::ok) return split;
  double coverage = 0.0;
  for (double s : ring_sweep_) coverage = std::max(coverage, s);
  if (coverage < kFullTurnSweepDeg && single_laser()) {
    // One laser: one ring of every point (a seam or a wide gap is no ring boundary), covering the
    // azimuth cells it hit; never judged cropped (laser_scan.hpp).
    coverage = occupied_azimuth_deg();
    ring_start_.clear();
    ring_start_.push_back(0);
    ring_start_.push_back(kept.size());
    ring_sweep_.clear();
    ring_sweep_.push_back(coverage);
  } else if (coverage < kFullTurnSweepDeg) {  // no full turn: a cropped scan, split at the back-steps
    st.cropped = true;
    split = split_rings(true);
    if (split != Result::ok) return split;
    coverage = 0.0;
    for (double s : ring_sweep_) coverage = std::max(coverage, s);
  }
  st.coverage_deg = coverage;
  const std::vector<std::size_t>& ring_start = ring_start_;

  // 3. Per-ring statistics and the layer.
  std::vector<double>& elevations = elevations_;
  for (std::size_t r = 0; r + 1 < ring_start.size(); ++r) {
    const std::size_t a = ring_start[r], b = ring_start[r + 1];
    RingInfo info;
    info.first_point = kept[a].index;
    info.points = b - a;
    elevations.clear();
    info.min_azimuth_deg = info.max_azimuth_deg = kept[a].azimuth_deg;
    for (std::size_t k = a; k < b; ++k) {
      elevations.push_back(kept[k].elevation_tan);
      info.min_azimuth_deg = std::min(info.min_azimuth_deg, kept[k].azimuth_deg);
      info.max_azimuth_deg = std::max(info.max_azimuth_deg, kept[k].azimuth_deg);
    }
    info.median_elevation_deg = median_elevation_deg(elevations);
    info.sweep_deg = ring_sweep_[r];
    st.rings.push_back(info);
  }
  if (st.layer_auto) {
    std::size_t best = 0;
    for (std::size_t r = 1; r < st.rings.size(); ++r)
      if (std::fabs(st.rings[r].median_elevation_deg) < std::fabs(st.rings[best].median_elevation_deg)) best = r;
    st.layer = static_cast<int>(best);
  } else if (static_cast<std::size_t>(options.layer) < st.rings.size()) {
    st.layer = options.layer;
  } else {
    return Result::ok;  // the requested ring is not in this scan: zeros, layer -1
  }
  const RingInfo& ring = st.rings[static_cast<std::size_t>(st.layer)];
  st.layer_median_elevation_deg = ring.median_elevation_deg;
  st.layer_points = ring.points;
  const std::size_t a = ring_start[static_cast<std::size_t>(st.layer)], b = ring_start[static_cast<std::size_t>(st.layer) + 1];
  elevations.clear();
  for (std::size_t k = a; k < b; ++k) elevations.push_back(kept[k].elevation_tan);
  st.layer_elevation_spread_deg = percentile_spread_deg(elevations);
  if (st.layer_elevation_spread_deg > kMaxLayerElevationSpreadDeg) {  // several lasers in one "ring"
    st.mixed_lasers = true;
    return Result::mixed_lasers;
  }

  // 4. Mean horizontal range per azimuth bin.
  std::fill(sum_.begin(), sum_.end(), 0.0);
  std::fill(count_.begin(), count_.end(), 0u);
  for (std::size_t k = a; k < b; ++k) {
    const std::size_t bin = laser_bin(kept[k].azimuth_deg);
    sum_[bin] += kept[k].range;
    ++count_[bin];
  }
  for (std::size_t i = 0; i < kLaserBins; ++i)
    if (count_[i] > 0) {
      ranges[i] = static_cast<float>(sum_[i] / count_[i]);
      ++st.bins_filled;
    }
  // 5. The terrain-free layer, when asked for.
  if (terrain_free.size() == kLaserBins) bin_terrain_free(a, b, terrain_free);
  return Result::ok;
}

LaserVector preprocess_scan(std::span<const float> points, const LaserOptions& options) {
  // Sized for this scan (rings <= kept points), so it never reports an overflow.
  const std::size_t n = points.size() / 4;
  LaserPreprocessor preprocessor(n, n + 1);
  LaserVector out;
  out.ranges.assign(kLaserBins, 0.0f);
  out.terrain_free.assign(kLaserBins, 0.0f);
  preprocessor.run(points, out.ranges, options, out.terrain_free);
  out.stats = preprocessor.stats();
  return out;
}

}  // namespace fusion
