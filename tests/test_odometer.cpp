// The embedding API (fusion/odometer.hpp): nominal frames, raw against pre-processed inputs, every
// sensor fault the Odometer handles (empty / all-zero / NaN scan, missing / truncated / corrupt / wrong-size /
// blank image, out-of-order / repeated / NaN timestamps, gaps, one sensor absent) with and without
// fallback models, determinism across thread counts, concurrent instances, and a long random fault
// sequence in which no output is ever NaN and every unestimated frame is flagged. Models: the paper's input sizes with
// tiny channels and random weights, built in memory.
#include <doctest/doctest.h>

#include <cmath>
#include <optional>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "data/data_test_support.hpp"
#include "fusion/data/data_error.hpp"
#include "fusion/odometer.hpp"
#include "fusion/data/camera_image.hpp"
#include "fusion/odometer/area_resize.hpp"
#include "fusion/odometer/laser_scan.hpp"
#include "fusion/odometer/planar_motion.hpp"
#include "fusion/model/weight_writer.hpp"
#include "support/tiny_config.hpp"
#include "support/yard_scans.hpp"

namespace {

using namespace fusion;

// Random weights, but each head's last biases ramp down through 0 in mid-range (Δd 1.5 m, Δθ 0):
// the outputs still depend on the inputs, and no head sits at an edge of its range (which the
// Odometer flags as motion_out_of_range; test_odometer_edges.cpp).
std::vector<WeightTensor> in_range_weights(const ModelConfig& c, std::uint32_t seed) {
  std::vector<WeightTensor> w = random_weights(c, seed);
  for (WeightTensor& t : w) {
    const bool rotation = t.name == "head_rotation.fc2.bias", translation = t.name == "head_translation.fc2.bias";
    if (!rotation && !translation) continue;
    const OrdinalBins& b = rotation ? c.rotation : c.translation;
    const double centre = ((rotation ? 0.0 : 1.5) - b.lo) / b.width;
    for (std::size_t k = 0; k < t.values.size(); ++k) t.values[k] += float(0.5 * (centre - double(k)));
  }
  return w;
}

std::vector<std::uint8_t> model_bytes(ModelKind kind, std::uint32_t seed) {
  const ModelConfig c = test::paper_inputs_tiny_config(kind);
  return write_weight_file(c, in_range_weights(c, seed));
}

struct Models {
  std::vector<std::uint8_t> fusion = model_bytes(ModelKind::fusion, 1), laser = model_bytes(ModelKind::laser, 2),
                            camera = model_bytes(ModelKind::camera, 3);
};
const Models& models() {
  static const Models m;
  return m;
}

// The refinement cases' laser Odometer: the gate opened wide and the correspondence distance raised,
// so that ICP converges from wherever the random network starts it and its match is taken: they
// check the plumbing (which scans, which guess, what is integrated); test_scan_refinement.cpp the gate.
OdometerConfig wide_gate_laser_config() {
  OdometerConfig oc;
  oc.model_bytes = models().laser;
  oc.scan_refinement.gate = 1e300;
  oc.icp.max_correspondence_m = 3.0;
  return oc;
}

// A fresh Odometer pushed `first` at t = 0, then `second` at t = dt: the second frame's estimate.
Estimate estimate_of_pair(const OdometerConfig& oc, LaserScanView first, LaserScanView second, double dt = 0.1) {
  Odometer odo(oc);
  SensorFrame f;
  f.laser = first;
  odo.push(f);
  f.timestamp_s = dt;
  f.laser = second;
  return odo.push(f);
}

OdometerConfig config(bool laser_fallback, bool camera_fallback, int threads = 1) {
  OdometerConfig c;
  c.model_bytes = models().fusion;
  if (laser_fallback) c.laser_fallback_bytes = models().laser;
  if (camera_fallback) c.camera_fallback_bytes = models().camera;
  c.network.threads = threads;
  return c;
}

// One ring at 0° elevation sweeping the full turn (3600 points), walls at a range that depends on
// the azimuth and the frame, so consecutive frames differ.
std::vector<float> ring_scan(int frame) {
  std::vector<float> p;
  for (int i = 0; i < 3600; ++i) {
    const double a = (-180.0 + 0.1 * i + 0.05) * 3.14159265358979323846 / 180.0;
    const double r = 8.0 + 3.0 * std::sin(3 * a) + 0.05 * frame;
    p.insert(p.end(), {float(r * std::cos(a)), float(r * std::sin(a)), 0.0f, 0.5f});
  }
  return p;
}

// A KITTI-size RGB image with structure that moves with the frame.
std::vector<std::uint8_t> raw_image(int frame, std::size_t w = 1241, std::size_t h = 376) {
  std::vector<std::uint8_t> px(w * h * 3);
  for (std::size_t y = 0; y < h; ++y)
    for (std::size_t x = 0; x < w; ++x)
      for (std::size_t c = 0; c < 3; ++c)
        px[(y * w + x) * 3 + c] = std::uint8_t((x * 3 + y * 5 + c * 40 + std::size_t(frame) * 7) % 256);
  return px;
}

struct Frame {
  std::vector<float> scan;
  std::vector<std::uint8_t> image;
  bool has_scan = true, has_image = true;  // false: the sensor delivered nothing (absent)
  SensorFrame view(double t) const {
    SensorFrame f;
    f.timestamp_s = t;
    if (has_scan) f.laser = LaserScanView::points(scan);
    if (has_image) f.camera = CameraImageView{image.data(), 1241, 376, 0};
    return f;
  }
};
Frame good_frame(int i) { return {ring_scan(i), raw_image(i)}; }

void check_finite(const Estimate& e) {
  for (double v : {e.delta_d, e.delta_theta, e.delta_d_hard, e.delta_theta_hard, e.translation_spread_m,
                   e.rotation_spread_rad, e.confidence, e.x, e.z, e.theta, e.inference_ms})
    REQUIRE(std::isfinite(v));
  for (double v : e.pose.m) REQUIRE(std::isfinite(v));
}

void check_held(const Estimate& e, const Estimate& before) {
  CHECK(e.status == FrameStatus::held);
  CHECK(e.faults != fault::none);
  CHECK(e.delta_d == 0.0);
  CHECK(e.delta_theta == 0.0);
  CHECK(e.confidence == 0.0);
  CHECK(e.x == before.x);
  CHECK(e.z == before.z);
  CHECK(e.theta == before.theta);
}

}  // namespace

TEST_CASE("odometer/nominal: first frame held, then fusion estimates integrated as docs/spec.md §7") {
  Odometer odo(config(false, false));
  Estimate e = odo.push(good_frame(0).view(0.0));
  CHECK(e.status == FrameStatus::held);
  CHECK(e.faults == fault::first_frame);
  PlanarIntegrator ref;
  for (int i = 1; i < 6; ++i) {
    e = odo.push(good_frame(i).view(0.1 * i));
    check_finite(e);
    CHECK(e.status == FrameStatus::fusion);
    CHECK(e.faults == fault::none);
    CHECK(e.confidence > 0.0);
    CHECK(e.confidence <= 1.0);
    CHECK(e.delta_d >= 0.0);
    ref.step(PlanarMotion{e.delta_d, e.delta_theta});
    CHECK(e.x == ref.x());
    CHECK(e.z == ref.z());
    CHECK(e.theta == ref.theta());
  }
  odo.reset();
  CHECK(odo.push(good_frame(9).view(9.0)).faults == fault::first_frame);
}

TEST_CASE("odometer/decoding: flat-prior by default when the file holds a translation prior, soft or hard on request") {
  // A laser model with a prior that puts most of its mass on the lowest classes (a training set of
  // slow frames): dividing it out must read longer than soft decoding on the same outputs.
  ModelConfig c = test::paper_inputs_tiny_config(ModelKind::laser);
  c.translation_prior = true;
  std::vector<WeightTensor> tensors = in_range_weights(c, 2);
  std::vector<double> prior(c.translation.classes);
  double sum = 0.0;
  for (std::size_t k = 0; k < prior.size(); ++k) sum += prior[k] = std::exp(-0.05 * double(k));
  for (std::size_t k = 0; k < prior.size(); ++k) tensors.back().values[k] = float(std::log(prior[k] / sum));
  const std::vector<std::uint8_t> with_prior = write_weight_file(c, tensors);
  const std::vector<std::uint8_t> without = models().laser;
  auto run = [](std::span<const std::uint8_t> bytes, std::optional<Decoding> decoding) {
    OdometerConfig oc;
    oc.model_bytes = bytes;
    if (decoding) oc.decoding = *decoding;
    Odometer odo(oc);
    Frame f0 = good_frame(0), f1 = good_frame(1);
    f0.has_image = f1.has_image = false;
    odo.push(f0.view(0.0));
    return odo.push(f1.view(0.1));
  };
  const Estimate flat = run(with_prior, std::nullopt);
  REQUIRE(flat.status == FrameStatus::laser_only);
  CHECK(flat.delta_d_network == flat.delta_d_flat_prior);  // before any ICP refinement
  CHECK(flat.delta_d_flat_prior > flat.delta_d_soft);
  CHECK(flat.delta_theta_network == flat.delta_theta_soft);  // the rotation head has no prior
  const Estimate soft = run(with_prior, Decoding::soft);
  CHECK(soft.delta_d_network == soft.delta_d_soft);
  CHECK(soft.delta_d_soft == flat.delta_d_soft);
  const Estimate hard = run(with_prior, Decoding::hard);
  CHECK(hard.delta_d_network == hard.delta_d_hard);
  CHECK(hard.delta_theta_network == hard.delta_theta_hard);
  // A file without a prior decodes soft under the default.
  const Estimate plain = run(without, std::nullopt);
  CHECK(plain.delta_d_network == plain.delta_d_soft);
  CHECK(plain.delta_d_flat_prior == plain.delta_d_soft);
}

TEST_CASE("odometer/refinement: ICP started from the network's motion replaces it where they agree") {
  // Two layers ray-cast in a walled yard (pre-processed ranges) with a known motion; a laser model
  // of the paper's 3601 bins with random weights, the gate opened wide (wide_gate_laser_config).
  const auto world = test_support::yard();
  const double phi = 0.02, tx = 0.9 * std::cos(phi / 2), ty = 0.9 * std::sin(phi / 2);
  const std::vector<float> prev = test_support::cast(world, 0, 0, 0), curr = test_support::cast(world, tx, ty, phi);
  auto run = [&](Refinement refinement) {
    OdometerConfig oc = wide_gate_laser_config();
    oc.refinement = refinement;
    CHECK(Odometer(oc).refines() == (refinement == Refinement::icp));
    return estimate_of_pair(oc, LaserScanView::ranges(prev), LaserScanView::ranges(curr));
  };
  const Estimate refined = run(Refinement::icp);
  REQUIRE(refined.status == FrameStatus::laser_only);
  CHECK(refined.refined);
  CHECK(std::fabs(refined.delta_d - 0.9) < 0.01);
  CHECK(std::fabs(refined.delta_theta + phi) < 0.001);  // a left yaw is a negative delta_theta
  CHECK(refined.delta_d == refined.delta_d_icp);
  CHECK(refined.delta_theta == refined.delta_theta_icp);
  PlanarIntegrator ref;
  ref.step(PlanarMotion{refined.delta_d, refined.delta_theta});
  CHECK(refined.x == ref.x());
  CHECK(refined.z == ref.z());
  const Estimate plain = run(Refinement::none);
  CHECK_FALSE(plain.refined);
  CHECK(plain.delta_d == plain.delta_d_network);
  CHECK(plain.delta_theta == plain.delta_theta_network);
  CHECK(plain.delta_d_icp == 0.0);
  CHECK(plain.delta_d_network == refined.delta_d_network);  // the network saw the same pair
  CHECK(std::fabs(plain.delta_d_network - 0.9) > 0.01);     // so the refinement did the work
}

TEST_CASE("odometer/refinement: ICP de-skews the layers along its start, one sweep's share of the pair") {
  // The yard's layers measured along the sweep (yard_scans.hpp: cast_swept), the car moving 1.5 m a
  // frame with a slight left turn; the laser model reads about 1.5 m and 0° (in_range_weights), and
  // its motion starts ICP (wide_gate_laser_config).
  const auto world = test_support::yard();
  auto run = [&](double step_m, int frames, double dt, bool deskew, double period) {
    const double phi = 0.004 * frames;  // the pair's turn
    double x = 0, y = 0, h = 0;
    const double stx = step_m * std::cos(0.002), sty = step_m * std::sin(0.002);  // one frame's motion
    const std::vector<float> prev = test_support::cast_swept(world, x, y, h, stx, sty, 0.004);
    for (int k = 0; k < frames; ++k) {
      x += std::cos(h) * stx - std::sin(h) * sty;
      y += std::sin(h) * stx + std::cos(h) * sty;
      h += 0.004;
    }
    const std::vector<float> curr = test_support::cast_swept(world, x, y, h, stx, sty, 0.004);
    OdometerConfig oc = wide_gate_laser_config();
    oc.icp.deskew = deskew;
    oc.frame_period_s = period;
    const Estimate e = estimate_of_pair(oc, LaserScanView::ranges(prev), LaserScanView::ranges(curr), dt);
    REQUIRE(e.refined);
    const double truth_d = std::hypot(x, y);
    INFO("step ", step_m, " m over ", frames, " frames: found ", e.delta_d, " m, ", e.delta_theta, " rad; true ",
         truth_d, " m, ", -phi, " rad");
    return std::fabs(e.delta_d - truth_d) + 20.0 * std::fabs(e.delta_theta + phi);  // metres, 5 cm per 0.14°
  };
  // Consecutive frames: de-skewing along the network's start brings ICP closer to the truth.
  const double raw = run(1.5, 1, 0.1, false, 0.1), deskewed = run(1.5, 1, 0.1, true, 0.1);
  INFO("consecutive: raw error ", raw, ", de-skewed ", deskewed);
  CHECK(deskewed < 0.5 * raw);
  // Across a missing frame (0.75 m a frame, 1.5 m in the pair, dt twice the period): one sweep is half
  // the pair's motion. A frame period as long as the pair makes it the whole motion, twice too much.
  const double missing_raw = run(0.75, 2, 0.2, false, 0.1), missing = run(0.75, 2, 0.2, true, 0.1);
  const double whole_pair = run(0.75, 2, 0.2, true, 0.2);
  INFO("across a missing frame: raw ", missing_raw, ", de-skewed by half ", missing, ", by the whole pair ", whole_pair);
  CHECK(missing < 0.5 * missing_raw);
  CHECK(missing < 0.5 * whole_pair);
}

// Three lasers (-1.4°, +0.2°, +1.6°) in the walled yard seen from (x, y, heading), each sweeping once
// from -180° to 180° (one ring, as the pre-processing splits them), as points. Where |azimuth| >
// bank_from_deg the layer hits a bank 12 m away and the ring below 9 m away, 0.2 m lower; the ring
// above passes over it, to a wall 40 m away (far_wall_above) or to nothing.
static std::vector<float> yard_with_bank(const std::vector<test_support::Segment>& world, double x, double y, double heading,
                                         double bank_from_deg, bool far_wall_above) {
  const std::vector<float> walls = test_support::cast(world, x, y, heading);
  const double elevations[3] = {-1.4, 0.2, 1.6};
  std::vector<float> points;
  for (int ring = 0; ring < 3; ++ring)
    for (std::size_t b = 0; b < kLaserBins - 1; ++b) {
      const std::size_t k = (b + 1800) % (kLaserBins - 1);  // the bin at azimuth -180° + 0.1° b
      const double az = -180.0 + double(b) * 0.1, a = az * M_PI / 180.0;
      const bool bank = std::fabs(az) > bank_from_deg;
      double r = walls[k], z = r * std::tan(elevations[ring] * M_PI / 180.0);
      if (bank && ring == 2) {
        if (!far_wall_above) continue;
        r = 40.0, z = r * std::tan(elevations[ring] * M_PI / 180.0);
      }
      if (bank && ring == 1) r = 12.0, z = -0.25;
      if (bank && ring == 0) r = 9.0, z = -0.45;
      if (!(r > 0.0)) continue;
      points.insert(points.end(), {float(r * std::cos(a)), float(r * std::sin(a)), float(z), 0.5f});
    }
  return points;
}

TEST_CASE("odometer/refinement: the terrain-free layer keeps the terrain's returns out of ICP, not out of the network") {
  // Every ring stops on the walls, except behind the car (150°-210°), where the bank is and the
  // ring above has no return. The bank is the same in both frames: it moves with the car, as the
  // terrain does on a grade, and pulls ICP on the layer towards no motion.
  const auto world = test_support::yard();
  const double phi = 0.02, tx = 0.9 * std::cos(phi / 2), ty = 0.9 * std::sin(phi / 2);
  const std::vector<float> prev = yard_with_bank(world, 0, 0, 0, 150.0, false),
                           curr = yard_with_bank(world, tx, ty, phi, 150.0, false);
  // The second frame's estimate: scans as points, or the pre-processed layers `a`, `b` when given.
  auto push_pair = [&](LayerScan network, LayerScan refinement, double min_share, bool terrain_check,
                       std::span<const float> a = {}, std::span<const float> b = {}) {
    OdometerConfig oc = wide_gate_laser_config();
    oc.network_scan = network;
    oc.refinement_scan = refinement;
    oc.terrain_free_min_share = min_share;
    oc.terrain_check = terrain_check;
    return estimate_of_pair(oc, a.empty() ? LaserScanView::points(prev) : LaserScanView::ranges(a),
                            b.empty() ? LaserScanView::points(curr) : LaserScanView::ranges(b));
  };
  auto run = [&](LayerScan what, double min_share = 0.2, bool terrain_check = false) {
    return push_pair(LayerScan::layer, what, min_share, terrain_check);
  };
  const Estimate free = run(LayerScan::terrain_free), layer = run(LayerScan::layer);
  REQUIRE(free.status == FrameStatus::laser_only);
  REQUIRE(layer.status == FrameStatus::laser_only);
  CHECK(free.delta_d_network == layer.delta_d_network);  // the network read the same layer
  CHECK(free.refined);
  CHECK(std::fabs(free.delta_d - 0.9) < 0.01);
  CHECK(std::fabs(free.delta_theta + phi) < 0.001);
  CHECK(std::fabs(layer.delta_d_icp - 0.9) > 0.05);  // the bank pulled ICP on the layer
  // Where there is terrain: the bank is 60° of the layer's 360° (a sixth of its returns), so a
  // threshold below that matches the terrain-free layers and one above it the layers.
  const Estimate where_low = run(LayerScan::terrain_free_where_terrain, 0.1);
  const Estimate where_high = run(LayerScan::terrain_free_where_terrain, 0.3);
  CHECK(where_low.delta_d_icp == free.delta_d_icp);
  CHECK(where_high.delta_d_icp == layer.delta_d_icp);
  CHECK_THROWS_AS(run(LayerScan::terrain_free_where_terrain, 1.5), std::invalid_argument);
  CHECK_THROWS_AS(run(LayerScan::terrain_free_where_terrain, std::nan("")), std::invalid_argument);
  // The terrain check: the layers' match is integrated as without it, the terrain-free layers'
  // motion is reported and the spreads reach it.
  CHECK_FALSE(layer.terrain_checked);
  const Estimate checked = run(LayerScan::layer, 0.2, true);
  REQUIRE(checked.terrain_checked);
  CHECK(checked.delta_d == layer.delta_d);
  CHECK(checked.delta_theta == layer.delta_theta);
  CHECK(checked.delta_d_icp == layer.delta_d_icp);
  CHECK(checked.delta_d_terrain_check == free.delta_d_icp);
  CHECK(checked.delta_theta_terrain_check == free.delta_theta_icp);
  const double share = SpreadCalibration{}.terrain_check_share;
  CHECK(checked.translation_spread_m >= layer.translation_spread_m);
  CHECK(checked.translation_spread_m >= share * std::fabs(checked.delta_d_terrain_check - checked.delta_d) - 1e-12);
  CHECK(checked.rotation_spread_rad >= share * std::fabs(checked.delta_theta_terrain_check - checked.delta_theta) - 1e-12);
  CHECK(checked.confidence <= layer.confidence);
  // Not where the refinement already matches the terrain-free layers.
  CHECK_FALSE(run(LayerScan::terrain_free, 0.2, true).terrain_checked);

  // The networks' scan: the terrain-free layers are what the network reads, as if given them
  // pre-processed; the refinement's choice is its own.
  auto read = [&](LayerScan network, LayerScan refinement, double min_share = 0.2, std::span<const float> a = {},
                  std::span<const float> b = {}) { return push_pair(network, refinement, min_share, true, a, b); };
  const std::vector<float> prev_free = preprocess_scan(prev).terrain_free, curr_free = preprocess_scan(curr).terrain_free;
  const Estimate given = read(LayerScan::layer, LayerScan::layer, 0.2, prev_free, curr_free);
  const Estimate net_free = read(LayerScan::terrain_free, LayerScan::layer);
  REQUIRE(net_free.status == FrameStatus::laser_only);
  CHECK(net_free.network_terrain_free);
  CHECK_FALSE(net_free.refinement_terrain_free);
  CHECK(net_free.delta_d_network == given.delta_d_network);
  CHECK(net_free.delta_theta_network == given.delta_theta_network);
  CHECK(net_free.delta_d_network != layer.delta_d_network);
  CHECK(std::fabs(net_free.delta_d_icp - layer.delta_d_icp) < 1e-3);  // ICP matched the layers (the bank's pull)
  CHECK(net_free.terrain_checked);                     // and the terrain check ran beside it
  CHECK_FALSE(layer.network_terrain_free);
  CHECK(free.refinement_terrain_free);
  // Where there is terrain, per pair: a sixth of the returns against thresholds on either side.
  const Estimate net_low = read(LayerScan::terrain_free_where_terrain, LayerScan::terrain_free_where_terrain, 0.1);
  const Estimate net_high = read(LayerScan::terrain_free_where_terrain, LayerScan::terrain_free_where_terrain, 0.3);
  CHECK(net_low.network_terrain_free);
  CHECK(net_low.refinement_terrain_free);
  CHECK_FALSE(net_low.terrain_checked);
  CHECK(net_low.delta_d_network == given.delta_d_network);
  CHECK_FALSE(net_high.network_terrain_free);
  CHECK_FALSE(net_high.refinement_terrain_free);
  CHECK(net_high.delta_d_network == layer.delta_d_network);
  CHECK(net_high.terrain_checked);  // the layers were matched, and the pair has terrain
  // Ranges given pre-processed have no rings to tell terrain by: the layer is read as given.
  const Estimate ranges_free = read(LayerScan::terrain_free, LayerScan::layer, 0.2, prev_free, curr_free);
  CHECK(ranges_free.delta_d_network == given.delta_d_network);
}

TEST_CASE("odometer/refinement: where the terrain-free layers are too sparse for ICP, the layers are matched") {
  // The bank all round except 0.7° ahead, the ring above passing over it to a far wall (a ring
  // must turn 10° to be one): the terrain-free layer keeps 7 points, too few for ICP (10), while
  // the layer keeps every return.
  const auto world = test_support::yard();
  const double phi = 0.02, tx = 0.9 * std::cos(phi / 2), ty = 0.9 * std::sin(phi / 2);
  const std::vector<float> prev = yard_with_bank(world, 0, 0, 0, 0.35, true),
                           curr = yard_with_bank(world, tx, ty, phi, 0.35, true);
  REQUIRE(preprocess_scan(prev, {}).stats.terrain_free_bins < 10);
  auto push_pair = [&](LayerScan refinement, bool fallback) {
    OdometerConfig oc = wide_gate_laser_config();
    oc.network_scan = LayerScan::layer;
    oc.refinement_scan = refinement;
    oc.refinement_layer_fallback = fallback;
    oc.terrain_check = true;
    return estimate_of_pair(oc, LaserScanView::points(prev), LaserScanView::points(curr));
  };
  const Estimate layer = push_pair(LayerScan::layer, true);
  const Estimate fell_back = push_pair(LayerScan::terrain_free, true);
  const Estimate kept = push_pair(LayerScan::terrain_free, false);
  REQUIRE(layer.refined);
  CHECK_FALSE(layer.refinement_fell_back);
  // On: the layers' match, as if they had been asked for, and no terrain check beside it.
  REQUIRE(fell_back.status == FrameStatus::laser_only);
  CHECK(fell_back.refinement_fell_back);
  CHECK_FALSE(fell_back.refinement_terrain_free);
  CHECK(fell_back.refined);
  CHECK(fell_back.origin == MotionOrigin::icp);
  CHECK(fell_back.delta_d_icp == layer.delta_d_icp);
  CHECK(fell_back.delta_theta_icp == layer.delta_theta_icp);
  CHECK(fell_back.delta_d == layer.delta_d);
  CHECK_FALSE(fell_back.terrain_checked);
  CHECK_FALSE(layer.terrain_checked);  // asked for the layers, the check ran and did not converge either
  // Off: the network's motion stands.
  CHECK_FALSE(kept.refinement_fell_back);
  CHECK(kept.refinement_terrain_free);
  CHECK_FALSE(kept.refined);
  CHECK(kept.origin == MotionOrigin::network);
  CHECK(kept.delta_d == kept.delta_d_network);
  CHECK(kept.delta_theta == kept.delta_theta_network);
}

TEST_CASE("odometer/refinement: only for the 3601-bin layer, never on camera-only frames") {
  const ModelConfig short_layer = test::tiny_config(ModelKind::laser);  // laser_length != 3601
  REQUIRE(short_layer.laser_length != kLaserBins);
  const std::vector<std::uint8_t> bytes = write_weight_file(short_layer, in_range_weights(short_layer, 4));
  OdometerConfig oc;
  oc.model_bytes = bytes;
  CHECK_FALSE(Odometer(oc).refines());
  OdometerConfig camera;
  camera.model_bytes = models().camera;
  CHECK_FALSE(Odometer(camera).refines());
  Odometer fusion_odo(config(false, true));
  CHECK(fusion_odo.refines());
  Frame f0 = good_frame(0), f1 = good_frame(1);
  f0.has_scan = f1.has_scan = false;  // the camera fallback runs
  fusion_odo.push(f0.view(0.0));
  const Estimate e = fusion_odo.push(f1.view(0.1));
  REQUIRE(e.status == FrameStatus::camera_only);
  CHECK_FALSE(e.refined);
  CHECK(e.delta_d == e.delta_d_network);
  CHECK(e.delta_d_icp == 0.0);
}

TEST_CASE("odometer/inputs: raw points and raw images give the pre-processed inputs' bits") {
  Odometer raw(config(false, false)), pre(config(false, false));
  for (int i = 0; i < 3; ++i) {
    const Frame f = good_frame(i);
    const LaserVector v = preprocess_scan(f.scan);
    RgbImage img{376, 1241, f.image};
    const RgbImage small = area_resize(img);
    SensorFrame p;
    p.timestamp_s = 0.1 * i;
    p.laser = LaserScanView::ranges(v.ranges);
    p.camera = CameraImageView{small.pixels.data(), 416, 128, 0};
    const Estimate a = raw.push(f.view(0.1 * i)), b = pre.push(p);
    CHECK(a.status == b.status);
    CHECK(a.delta_d == b.delta_d);
    CHECK(a.delta_theta == b.delta_theta);
    CHECK(a.confidence == b.confidence);
  }
  // Padded rows (stride) are read as such.
  Odometer padded(config(false, false)), plain(config(false, false));
  for (int i = 0; i < 2; ++i) {
    const Frame f = good_frame(i);
    std::vector<std::uint8_t> wide(376 * (1241 * 3 + 17), 0xEE);
    for (std::size_t y = 0; y < 376; ++y) std::memcpy(&wide[y * (1241 * 3 + 17)], &f.image[y * 1241 * 3], 1241 * 3);
    SensorFrame s = f.view(0.1 * i);
    s.camera = CameraImageView{wide.data(), 1241, 376, 1241 * 3 + 17};
    const Estimate a = padded.push(s), b = plain.push(f.view(0.1 * i));
    CHECK(a.delta_d == b.delta_d);
    CHECK(a.delta_theta == b.delta_theta);
  }
}

TEST_CASE("odometer/laser faults: empty, all-zero, NaN, too few bins, too many points") {
  std::vector<std::vector<float>> bad_points;
  bad_points.push_back({});                                          // empty scan (0 points)
  bad_points.push_back(std::vector<float>(4 * 5000, 0.0f));           // all zero: every point at the origin
  bad_points.push_back(std::vector<float>(4 * 5000, std::nanf("")));  // all NaN
  {
    std::vector<float> few = ring_scan(0);
    few.resize(4 * 50);  // 50 points: 50 bins < the min_laser_bins of 200 set below
    bad_points.push_back(few);
  }
  for (bool camera_fallback : {false, true}) {
    for (std::size_t k = 0; k < bad_points.size(); ++k) {
      CAPTURE(k);
      CAPTURE(camera_fallback);
      OdometerConfig oc = config(false, camera_fallback);
      oc.min_laser_bins = 200;  // a user's threshold (the default is 30)
      Odometer odo(oc);
      odo.push(good_frame(0).view(0.0));
      Estimate before = odo.push(good_frame(1).view(0.1));
      REQUIRE(before.status == FrameStatus::fusion);
      Frame f = good_frame(2);
      f.scan = bad_points[k];
      const Estimate e = odo.push(f.view(0.2));
      check_finite(e);
      CHECK((e.faults & (k == 2 ? fault::laser_implausible : fault::laser_invalid)) != 0);  // all NaN: implausible
      if (camera_fallback) {
        CHECK(e.status == FrameStatus::camera_only);
        CHECK(e.confidence > 0.0);
      } else {
        check_held(e, before);
        CHECK((e.faults & fault::no_model_for_sensors) != 0);
      }
      // The next good scan cannot pair with the bad one: still one frame without the laser.
      const Estimate next = odo.push(good_frame(3).view(0.3));
      CHECK((next.faults & fault::laser_previous_unusable) != 0);
      CHECK(next.status == (camera_fallback ? FrameStatus::camera_only : FrameStatus::held));
      CHECK(odo.push(good_frame(4).view(0.4)).status == FrameStatus::fusion);
    }
  }
  SUBCASE("with the default min_laser_bins (30) a sparse layer of 50 bins is used") {
    Odometer odo(config(false, true));
    odo.push(good_frame(0).view(0.0));
    REQUIRE(odo.push(good_frame(1).view(0.1)).status == FrameStatus::fusion);
    Frame f = good_frame(2);
    f.scan = bad_points[3];  // 50 bins
    const Estimate sparse = odo.push(f.view(0.2));
    CHECK(sparse.status == FrameStatus::fusion);
    CHECK(sparse.faults == fault::none);
  }
  SUBCASE("pre-processed ranges with NaN, negative or wrong length") {
    for (int k = 0; k < 3; ++k) {
      Odometer odo(config(false, false));
      const LaserVector v = preprocess_scan(ring_scan(0));
      std::vector<float> r = v.ranges;
      if (k == 0) r[100] = std::nanf("");
      if (k == 1) r[100] = -1.0f;
      if (k == 2) r.pop_back();
      const Frame f = good_frame(0);  // outlives the view
      SensorFrame s = f.view(0.0);
      s.laser = LaserScanView::ranges(r);
      CHECK((odo.push(s).faults & fault::laser_invalid) != 0);
    }
  }
  SUBCASE("a scan above max_laser_points is refused, not truncated") {
    OdometerConfig c = config(false, false);
    c.max_laser_points = 1000;
    Odometer odo(c);
    CHECK((odo.push(good_frame(0).view(0.0)).faults & fault::laser_invalid) != 0);
  }
  SUBCASE("laser absent, laser fallback present: held without a camera model") {
    Odometer odo(config(true, false));
    odo.push(good_frame(0).view(0.0));
    Frame f = good_frame(1);
    f.has_scan = false;
    const Estimate e = odo.push(f.view(0.1));
    CHECK(e.status == FrameStatus::held);
    CHECK((e.faults & fault::laser_absent) != 0);
    CHECK((e.faults & fault::no_model_for_sensors) != 0);
  }
}

TEST_CASE("odometer/implausible returns: a glitched return is dropped, a scan in millimetres is refused") {
  Odometer clean(config(true, true)), glitched(config(true, true));
  clean.push(good_frame(0).view(0.0));
  glitched.push(good_frame(0).view(0.0));
  Frame f = good_frame(1);
  const Estimate want = clean.push(f.view(0.1));
  for (int c = 0; c < 3; ++c) f.scan[4 * 1800 + c] *= 1e6f;  // one of 3600 returns at a million times its range
  const Estimate got = glitched.push(f.view(0.1));
  CHECK(got.status == FrameStatus::fusion);
  CHECK(got.faults == fault::none);
  // One bin of 3601 empty instead of a 10^7 m range: the estimate moves by at most a little; with
  // the range check off, the glitch moves it far.
  CHECK(std::fabs(got.delta_d - want.delta_d) < 0.05);
  OdometerConfig unchecked = config(true, true);
  unchecked.laser.max_range_m = 1e30;
  Odometer blind(unchecked);
  blind.push(good_frame(0).view(0.0));
  CHECK(std::fabs(blind.push(f.view(0.1)).delta_d - want.delta_d) > 0.2);
  Frame mm = good_frame(2);
  for (std::size_t i = 0; i < mm.scan.size(); i += 4)
    for (int c = 0; c < 3; ++c) mm.scan[i + c] *= 1000.0f;
  const Estimate e = glitched.push(mm.view(0.2));
  CHECK((e.faults & fault::laser_implausible) != 0);
  CHECK(e.status == FrameStatus::camera_only);
  CHECK(e.confidence > 0.0);  // the camera model's, not the damaged laser's

  // Half the points NaN (every other one): implausible; 10 points: too few bins (min_laser_bins 30).
  Odometer odo(config(true, true));
  odo.push(good_frame(0).view(0.0));
  Frame half = good_frame(1);
  for (std::size_t i = 0; i < half.scan.size(); i += 8) half.scan[i] = std::nanf("");
  const Estimate h = odo.push(half.view(0.1));
  CHECK((h.faults & fault::laser_implausible) != 0);
  Frame ten = good_frame(2);
  ten.scan.resize(4 * 10);
  const Estimate t = odo.push(ten.view(0.2));
  CHECK((t.faults & fault::laser_invalid) != 0);
  CHECK(t.laser_bins_filled > 0);
  CHECK(t.laser_bins_filled <= 10);
  // A few NaN points (5 %) are dropped, the scan used.
  Frame some = good_frame(3);
  for (std::size_t i = 0; i < some.scan.size(); i += 80) some.scan[i] = std::nanf("");
  odo.push(good_frame(2).view(0.3));
  const Estimate s = odo.push(some.view(0.4));
  CHECK(s.status == FrameStatus::fusion);
  CHECK(s.faults == fault::none);
  CHECK(s.laser_bins_filled > 2000);
}

TEST_CASE("odometer/camera faults: missing, truncated or corrupt PNG, wrong size, blank") {
  // What an application does with a file it cannot decode: decode_png throws DataError, the frame
  // goes in without a camera.
  const Frame f2 = good_frame(2);
  cv::Mat m(376, 1241, CV_8UC3, const_cast<std::uint8_t*>(f2.image.data()));
  const std::vector<std::uint8_t> png = fusion::test::encode_png(m);
  std::vector<std::uint8_t> truncated(png.begin(), png.begin() + png.size() / 2);
  std::vector<std::uint8_t> corrupt = png;
  corrupt[corrupt.size() / 2] ^= 0x5A;
  for (const auto* bytes : {&truncated, &corrupt})
    CHECK_THROWS_AS(decode_png(*bytes, "frame.png"), DataError);

  enum Case { missing, undecodable, wrong_size, blank, bad_stride };
  for (Case k : {missing, undecodable, wrong_size, blank, bad_stride})
    for (bool laser_fallback : {false, true}) {
      CAPTURE(int(k));
      CAPTURE(laser_fallback);
      Odometer odo(config(laser_fallback, false));
      odo.push(good_frame(0).view(0.0));
      const Estimate before = odo.push(good_frame(1).view(0.1));
      Frame f = good_frame(2);
      SensorFrame s = f.view(0.2);
      std::vector<std::uint8_t> other;
      std::uint32_t expected = fault::camera_invalid;
      if (k == missing || k == undecodable) {
        s.camera = CameraImageView{};  // nothing to give (no file, or decode_png threw)
        expected = fault::camera_absent;
      } else if (k == wrong_size) {
        other = raw_image(2, 640, 480);
        s.camera = CameraImageView{other.data(), 640, 480, 0};
      } else if (k == blank) {
        other.assign(1241 * 376 * 3, 0);
        s.camera = CameraImageView{other.data(), 1241, 376, 0};
      } else {
        s.camera.stride_bytes = 100;  // shorter than a row
      }
      const Estimate e = odo.push(s);
      check_finite(e);
      CHECK((e.faults & expected) != 0);
      if (laser_fallback) {
        CHECK(e.status == FrameStatus::laser_only);
      } else {
        check_held(e, before);
      }
      const Estimate next = odo.push(good_frame(3).view(0.3));
      CHECK((next.faults & fault::camera_previous_unusable) != 0);
      CHECK(odo.push(good_frame(4).view(0.4)).status == FrameStatus::fusion);
    }
}

// A ring whose walls move by `step` m a frame (ring_scan's 0.05 is a crawl).
std::vector<float> moving_scan(int frame, double step) {
  std::vector<float> p = ring_scan(0);
  for (std::size_t i = 0; i < p.size(); i += 4) {
    const double r = std::hypot(p[i], p[i + 1]), k = (r + step * frame) / r;
    p[i] = float(p[i] * k);
    p[i + 1] = float(p[i + 1] * k);
  }
  return p;
}

TEST_CASE("odometer/frozen camera: the same image while the laser moves is flagged and falls back") {
  for (bool laser_fallback : {false, true}) {
    CAPTURE(laser_fallback);
    Odometer odo(config(laser_fallback, false));
    const std::vector<std::uint8_t> stuck = raw_image(2);
    Estimate before;
    for (int i = 0; i < 10; ++i) {
      CAPTURE(i);
      Frame f{moving_scan(i, 0.2), i >= 2 && i <= 6 ? stuck : raw_image(i)};
      const Estimate e = odo.push(f.view(0.1 * i));
      check_finite(e);
      const bool frozen = i >= 3 && i <= 6;  // frame 2 is the first delivery of the stuck image
      CHECK(((e.faults & fault::camera_frozen) != 0) == frozen);
      if (frozen) {
        if (laser_fallback) CHECK(e.status == FrameStatus::laser_only);
        else check_held(e, before);
      }
      if (i == 7) {  // the camera is back; its previous image was the frozen one
        CHECK((e.faults & fault::camera_previous_unusable) != 0);
        CHECK(e.status == (laser_fallback ? FrameStatus::laser_only : FrameStatus::held));
      }
      if (i == 8 || (i >= 1 && i <= 2)) CHECK(e.status == FrameStatus::fusion);
      before = e;
    }
  }
  char names[256];
  describe_faults(fault::camera_frozen, names);
  CHECK(std::string(names) == "camera_frozen");
}

TEST_CASE("odometer/cropped scan: a scan that does not turn a full circle is flagged, not used") {
  for (bool camera_fallback : {false, true}) {
    CAPTURE(camera_fallback);
    Odometer odo(config(false, camera_fallback));
    odo.push(good_frame(0).view(0.0));
    const Estimate before = odo.push(good_frame(1).view(0.1));
    Frame f = good_frame(2);
    // ring_scan's points within ±45° ahead (900 bins, plenty for min_laser_bins), and a second laser
    // 12° down over the same crop: a one-laser scan is never judged cropped (laser_scan.hpp), a
    // recording with the ground lasers is.
    std::vector<float> crop, ground;
    for (std::size_t i = 0; i < f.scan.size(); i += 4)
      if (std::abs(std::atan2(f.scan[i + 1], f.scan[i])) <= 3.14159265358979 / 4) {
        crop.insert(crop.end(), f.scan.begin() + std::ptrdiff_t(i), f.scan.begin() + std::ptrdiff_t(i) + 4);
        const float down = -std::hypot(f.scan[i], f.scan[i + 1]) * std::tan(12.0f * 3.14159265f / 180.0f);
        ground.insert(ground.end(), {f.scan[i], f.scan[i + 1], down, f.scan[i + 3]});
      }
    crop.insert(crop.end(), ground.begin(), ground.end());
    f.scan = crop;
    const Estimate e = odo.push(f.view(0.2));
    check_finite(e);
    CHECK((e.faults & fault::laser_cropped) != 0);
    CHECK((e.faults & fault::laser_invalid) == 0);
    if (camera_fallback) CHECK(e.status == FrameStatus::camera_only);
    else check_held(e, before);
    CHECK((odo.push(good_frame(3).view(0.3)).faults & fault::laser_previous_unusable) != 0);
    CHECK(odo.push(good_frame(4).view(0.4)).status == FrameStatus::fusion);
  }
}

TEST_CASE("odometer/frozen camera: a still scene, a noisy still camera and a crawl are not flagged") {
  Odometer odo(config(true, false));
  std::vector<std::uint8_t> image = raw_image(0);
  std::mt19937 rng(5);
  for (int i = 0; i < 12; ++i) {
    CAPTURE(i);
    Frame f{i < 4 ? ring_scan(0) : i < 8 ? moving_scan(i, 0.2) : ring_scan(i), image};
    if (i >= 4 && i < 8)  // sensor noise: 2 % of the bytes one level off, mean difference ~0.02
      for (std::size_t k = 0; k < f.image.size() / 50; ++k) {
        std::uint8_t& px = f.image[rng() % f.image.size()];
        px = px < 255 ? px + 1 : px - 1;
      }
    const Estimate e = odo.push(f.view(0.1 * i));
    CHECK((e.faults & fault::camera_frozen) == 0);  // 0-3: still laser; 4-7: noisy camera; 8-11: 0.05 m crawl
    if (i > 0) CHECK(e.status == FrameStatus::fusion);
  }
  OdometerConfig bad = config(false, false);
  bad.frozen_camera_max_difference = -1.0;
  std::string error;
  CHECK(Odometer::create(bad, error) == nullptr);
  CHECK(error.find("frozen_camera_max_difference") != std::string::npos);
}

TEST_CASE("odometer/timestamps: out of order, repeated and NaN frames are rejected; a gap restarts the pair") {
  Odometer odo(config(true, true));
  odo.push(good_frame(0).view(0.0));
  const Estimate before = odo.push(good_frame(1).view(0.1));
  for (double t : {0.05, 0.1, std::nan(""), double(INFINITY)}) {
    CAPTURE(t);
    const Estimate e = odo.push(good_frame(7).view(t));
    check_held(e, before);
    CHECK((e.faults & (fault::timestamp_not_increasing | fault::timestamp_invalid)) != 0);
  }
  // The rejected frames changed nothing: the next frame pairs with frame 1, as if they never came.
  Odometer clean(config(true, true));
  clean.push(good_frame(0).view(0.0));
  clean.push(good_frame(1).view(0.1));
  const Estimate a = odo.push(good_frame(2).view(0.2)), b = clean.push(good_frame(2).view(0.2));
  CHECK(a.status == FrameStatus::fusion);
  CHECK(a.delta_d == b.delta_d);
  CHECK(a.x == b.x);
  // A gap: not estimated (a 0.5 s motion is not what the model learnt), pose held, pairs restart.
  const Estimate g = odo.push(good_frame(3).view(0.7));
  check_held(g, a);
  CHECK(g.faults == fault::timestamp_gap);
  CHECK(odo.push(good_frame(4).view(0.8)).status == FrameStatus::fusion);
}

TEST_CASE("odometer/timestamps: one frame stamped in the future costs a bounded number of frames") {
  Odometer odo(config(true, true));
  odo.push(good_frame(0).view(0.0));
  odo.push(good_frame(1).view(0.1));
  CHECK(odo.push(good_frame(2).view(1e6)).faults == fault::timestamp_gap);  // the bad stamp
  CHECK(odo.push(good_frame(3).view(0.3)).faults == fault::timestamp_not_increasing);
  CHECK(odo.push(good_frame(4).view(0.4)).faults == fault::timestamp_not_increasing);
  const Estimate restart = odo.push(good_frame(5).view(0.5));
  CHECK(restart.status == FrameStatus::held);
  CHECK(restart.faults == (fault::timestamp_restart | fault::first_frame));
  const Estimate next = odo.push(good_frame(6).view(0.6));
  CHECK(next.status == FrameStatus::fusion);
  CHECK(next.faults == fault::none);
  // Frames that go back and forth are not a stream: no restart.
  Odometer jitter(config(true, true));
  jitter.push(good_frame(0).view(10.0));
  for (double t : {9.0, 8.0, 7.0, 6.0})
    CHECK(jitter.push(good_frame(1).view(t)).faults == fault::timestamp_not_increasing);
}

TEST_CASE("odometer/inputs and options out of range are refused, naming them") {
  Odometer odo(config(true, true));
  Frame f = good_frame(0);
  f.scan.push_back(1.0f);  // [N][4] plus one float: a caller's bug, not a scan to guess from
  CHECK((odo.push(f.view(0.0)).faults & fault::laser_invalid) != 0);
  auto refused = [](OdometerConfig c, const char* field) {
    std::string error;
    CHECK(Odometer::create(c, error) == nullptr);
    CHECK(error.find(field) != std::string::npos);
  };
  OdometerConfig c = config(true, true);
  c.min_laser_bins = 100000;
  refused(c, "min_laser_bins");
  c = config(true, true);
  c.min_laser_bins = 0;
  refused(c, "min_laser_bins");
  c = config(true, true);
  c.max_laser_points = 0;
  refused(c, "max_laser_points");
  c = config(true, true);
  c.laser.max_range_m = std::nan("");
  refused(c, "max_range_m");
  c = config(true, true);
  c.laser.min_range_m = 200.0;
  refused(c, "min_range_m");
  c = config(true, true);
  c.laser.layer = -2;
  refused(c, "layer");
  c = config(true, true);
  c.timestamp_restart_after = 0;
  refused(c, "timestamp_restart_after");
}

TEST_CASE("odometer/statuses say which sensors were used: a laser or camera main model") {
  OdometerConfig laser;
  laser.model_bytes = models().laser;
  Odometer l(laser);
  l.push(good_frame(0).view(0.0));
  CHECK(l.push(good_frame(1).view(0.1)).status == FrameStatus::laser_only);
  OdometerConfig camera;
  camera.model_bytes = models().camera;
  Odometer c(camera);
  c.push(good_frame(0).view(0.0));
  CHECK(c.push(good_frame(1).view(0.1)).status == FrameStatus::camera_only);
}

TEST_CASE("odometer/one sensor absent for a stretch: fallbacks take over and hand back") {
  Odometer odo(config(true, true));
  odo.push(good_frame(0).view(0.0));
  int statuses[4] = {};
  for (int i = 1; i < 30; ++i) {
    Frame f = good_frame(i);
    if (i >= 5 && i < 12) f.has_image = false;  // camera drops out
    if (i >= 18 && i < 24) f.has_scan = false;  // laser drops out
    const Estimate e = odo.push(f.view(0.1 * i));
    check_finite(e);
    ++statuses[int(e.status)];
    if (i >= 5 && i < 13) CHECK(e.status == FrameStatus::laser_only);
    if (i >= 18 && i < 25) CHECK(e.status == FrameStatus::camera_only);
  }
  CHECK(statuses[int(FrameStatus::held)] == 0);
  CHECK(statuses[int(FrameStatus::fusion)] == 29 - 8 - 7);
}

TEST_CASE("odometer/determinism: bit-identical estimates for 1 and 2 threads and across runs") {
  Odometer one(config(true, true, 1)), two(config(true, true, 2)), again(config(true, true, 1));
  for (int i = 0; i < 6; ++i) {
    Frame f = good_frame(i);
    if (i == 3) f.has_image = false;
    const Estimate a = one.push(f.view(0.1 * i)), b = two.push(f.view(0.1 * i)), c = again.push(f.view(0.1 * i));
    CHECK(a.delta_d == b.delta_d);
    CHECK(a.delta_theta == b.delta_theta);
    CHECK(a.confidence == b.confidence);
    CHECK(a.delta_d == c.delta_d);
    CHECK(a.x == c.x);
  }
}

// One instance per thread: two Odometers pushed at the same time from two threads (each with a
// 2-thread OpenMP team of its own) give the estimates that one instance alone gives.
TEST_CASE("odometer/one instance per thread: concurrent instances give the sequential estimates") {
  constexpr std::size_t frames = 12;
  std::vector<Frame> stream;
  for (std::size_t i = 0; i < frames; ++i) {
    stream.push_back(good_frame(int(i)));
    if (i == 4) stream.back().has_image = false;
    if (i == 7) stream.back().has_scan = false;
  }
  auto run = [&](std::vector<Estimate>& out) {
    Odometer odo(config(true, true, 2));
    for (std::size_t i = 0; i < frames; ++i) out[i] = odo.push(stream[i].view(0.1 * double(i)));
  };
  std::vector<Estimate> alone(frames), first(frames), second(frames);
  run(alone);
  std::thread a([&] { run(first); }), b([&] { run(second); });
  a.join();
  b.join();
  for (std::size_t i = 0; i < frames; ++i) {
    for (const Estimate* e : {&first[i], &second[i]}) {
      CHECK(e->status == alone[i].status);
      CHECK(e->faults == alone[i].faults);
      CHECK(e->delta_d == alone[i].delta_d);
      CHECK(e->delta_theta == alone[i].delta_theta);
      CHECK(e->confidence == alone[i].confidence);
      CHECK(e->x == alone[i].x);
      CHECK(e->z == alone[i].z);
    }
  }
}

TEST_CASE("odometer/random faults: 300 frames, never NaN, every unestimated frame flagged") {
  Odometer odo(config(true, true));
  std::mt19937 rng(5);
  double t = 0.0;
  Estimate last;
  int held = 0;
  for (int i = 0; i < 300; ++i) {
    Frame f = good_frame(i % 13);
    const int fault_kind = int(rng() % 10);
    if (fault_kind == 1) f.has_scan = false;
    if (fault_kind == 2) std::fill(f.scan.begin(), f.scan.end(), std::nanf(""));
    if (fault_kind == 3) f.has_image = false;
    if (fault_kind == 4) std::fill(f.image.begin(), f.image.end(), 255);
    if (fault_kind == 5) f.has_scan = f.has_image = false;
    if (fault_kind == 8) f.scan.clear();  // a scan of zero points
    const double dt = fault_kind == 6 ? -0.05 : fault_kind == 7 ? 0.4 : 0.1;
    t += dt;
    const Estimate e = odo.push(f.view(t));
    check_finite(e);
    if (e.status == FrameStatus::held) {
      ++held;
      CHECK(e.faults != fault::none);
      if (i > 0) check_held(e, last);
    } else {
      CHECK(e.confidence > 0.0);
      CHECK((e.faults & (fault::timestamp_not_increasing | fault::timestamp_gap | fault::timestamp_invalid)) == 0);
    }
    if (dt < 0) t -= dt;  // the rejected frame's time is not the stream's
    last = e;
  }
  CHECK(held > 0);
  CHECK(held < 300);
}

TEST_CASE("odometer/construction errors name the file and field") {
  std::string error;
  OdometerConfig c;
  c.model_path = "/nonexistent/model.fwt";
  CHECK(Odometer::create(c, error) == nullptr);
  CHECK(error.find("/nonexistent/model.fwt") != std::string::npos);

  OdometerConfig none;
  CHECK(Odometer::create(none, error) == nullptr);
  CHECK(error.find("model_path") != std::string::npos);

  OdometerConfig swapped = config(false, false);
  swapped.laser_fallback_bytes = models().camera;  // a camera model where the laser one goes
  CHECK(Odometer::create(swapped, error) == nullptr);
  CHECK(error.find("kind: expected laser, found camera") != std::string::npos);

  OdometerConfig laser_main;
  laser_main.model_bytes = models().laser;
  laser_main.camera_fallback_bytes = models().camera;
  CHECK(Odometer::create(laser_main, error) == nullptr);
  CHECK(error.find("needs a fusion main model") != std::string::npos);

  std::vector<std::uint8_t> broken = models().fusion;
  broken[broken.size() / 2] ^= 1;
  OdometerConfig b;
  b.model_bytes = broken;
  CHECK(Odometer::create(b, error) == nullptr);
  CHECK(error.find("memory buffer") != std::string::npos);
  char text[128];
  describe_faults(fault::laser_absent | fault::timestamp_gap, text);
  CHECK(std::string(text) == "timestamp_gap|laser_absent");
}
