// The Odometer at the edges of its domain (fusion/odometer.hpp, docs/embedding.md):
// the edge rule on both edges of both heads, what a motion_out_of_range frame integrates (ICP
// beyond the edge or the constant-velocity motion), and the time between
// frames (one missing frame estimated, longer gaps held, a stream in the wrong unit flagged).
//
// Models: the paper's input sizes and bins with tiny channels; the last layer of a head is set to
// constant logits (weights 0, chosen biases), so its distribution is exactly the one a case needs
// whatever the input.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "fusion/model/ordinal.hpp"
#include "fusion/model/weight_writer.hpp"
#include "fusion/odometer/image_change.hpp"
#include "fusion/odometer.hpp"
#include "support/tiny_config.hpp"
#include "support/yard_scans.hpp"

namespace {

using namespace fusion;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// Logits [K - 1] whose sigmoids step from 1 to 0 at the class of `value` (a confident head), or
// every logit +20 (all mass in the top class: "above") or -20 (all in the bottom class: "below").
enum class Head { value, above, below };
std::vector<float> head_logits(const OrdinalBins& b, Head head, double value = 0.0) {
  std::vector<float> l(b.classes - 1);
  const double rank = (value - b.lo) / b.width - 0.5;  // the expected rank of `value`
  for (std::size_t k = 0; k < l.size(); ++k)
    l[k] = head == Head::above ? 20.0f : head == Head::below ? -20.0f : float(4.0 * (rank - double(k)));
  return l;
}

struct HeadSetting {
  Head head = Head::value;
  double value = 0.0;
};

// A model of `kind` whose heads give these distributions on every input; `translation_lo` moves the
// translation head's range (0: the paper's 0..2.7 m).
std::vector<std::uint8_t> model_with_heads(ModelKind kind, HeadSetting rotation, HeadSetting translation,
                                           double translation_lo = 0.0) {
  ModelConfig c = test::paper_inputs_tiny_config(kind);
  c.translation.lo = translation_lo;
  std::vector<WeightTensor> w = random_weights(c, 11);
  for (WeightTensor& t : w) {
    const bool rot = t.name.rfind("head_rotation.fc2", 0) == 0, tra = t.name.rfind("head_translation.fc2", 0) == 0;
    if (!rot && !tra) continue;
    if (t.name.ends_with(".weight")) std::fill(t.values.begin(), t.values.end(), 0.0f);
    if (t.name.ends_with(".bias")) {
      const HeadSetting& h = rot ? rotation : translation;
      t.values = head_logits(rot ? c.rotation : c.translation, h.head, h.value);
    }
  }
  return write_weight_file(c, w);
}

// The yard of the refinement tests, seen after driving `distance` straight ahead from the origin.
std::vector<float> yard_at(double distance, double phi = 0.0) {
  static const auto world = test_support::yard();
  return test_support::cast(world, distance, 0.0, phi);
}

Estimate push_ranges(Odometer& odo, double t, const std::vector<float>& ranges) {
  SensorFrame f;
  f.timestamp_s = t;
  f.laser = LaserScanView::ranges(ranges);
  return odo.push(f);
}

OdometerConfig laser_config(const std::vector<std::uint8_t>& bytes) {
  OdometerConfig oc;
  oc.model_bytes = bytes;
  oc.refinement = Refinement::none;
  return oc;
}

}  // namespace

TEST_CASE("odometer/edges: the rule on both edges of both heads") {
  const ModelConfig c = test::paper_inputs_tiny_config(ModelKind::laser);
  const double top_d = c.translation.lo + c.translation.classes * c.translation.width;  // 2.7 m
  const double top_r = c.rotation.lo + c.rotation.classes * c.rotation.width;           // +5.6°
  struct Case {
    const char* name;
    HeadSetting rotation, translation;
    double translation_lo;
    bool out;
    double d, theta;  // what the frame integrates (the first pair: no velocity yet, so the edge)
  };
  const Case cases[] = {
      {"in range", {Head::value, 1.0 * kDeg}, {Head::value, 1.2}, 0.0, false, 1.2, 1.0 * kDeg},
      {"translation top", {Head::value, 1.0 * kDeg}, {Head::above}, 0.0, true, top_d, 1.0 * kDeg},
      {"translation bottom at 0 m: a stop, in range", {Head::value, 1.0 * kDeg}, {Head::below}, 0.0, false, 0.005,
       1.0 * kDeg},
      {"translation bottom above 0 m", {Head::value, 1.0 * kDeg}, {Head::below}, 0.5, true, 0.0, 1.0 * kDeg},
      {"rotation top", {Head::above}, {Head::value, 1.2}, 0.0, true, 1.2, top_r},
      {"rotation bottom", {Head::below}, {Head::value, 1.2}, 0.0, true, 1.2, c.rotation.lo},
      {"both", {Head::above}, {Head::above}, 0.0, true, top_d, top_r},
  };
  for (const Case& k : cases) {
    CAPTURE(k.name);
    const std::vector<std::uint8_t> bytes = model_with_heads(ModelKind::laser, k.rotation, k.translation, k.translation_lo);
    OdometerConfig oc = laser_config(bytes);
    oc.decoding = Decoding::soft;
    Odometer odo(oc);
    push_ranges(odo, 0.0, yard_at(0.0));
    const Estimate e = push_ranges(odo, 0.1, yard_at(1.0));
    REQUIRE(e.status == FrameStatus::laser_only);
    CHECK(((e.faults & fault::motion_out_of_range) != 0) == k.out);
    if (k.out) {
      CHECK(e.confidence == 0.0);
      CHECK(e.origin == MotionOrigin::constant_velocity);
    } else {
      CHECK(e.confidence > 0.5);
      CHECK(e.origin == MotionOrigin::network);
    }
    CHECK(e.delta_d == doctest::Approx(k.d).epsilon(0.02));
    CHECK(e.delta_theta == doctest::Approx(k.theta).epsilon(0.02));
  }
}

TEST_CASE("odometer/spreads: the calibrated deviations scale with their origin's factor; an edge has its own") {
  // An in-range laser model whose head spreads about one bin: its deviations are the factors times
  // that spread, and confidence follows them.
  ModelConfig c = test::paper_inputs_tiny_config(ModelKind::laser);
  std::vector<WeightTensor> w = random_weights(c, 9);
  for (WeightTensor& t : w) {
    const bool rot = t.name == "head_rotation.fc2.bias", tra = t.name == "head_translation.fc2.bias";
    if (t.name.ends_with("fc2.weight")) std::fill(t.values.begin(), t.values.end(), 0.0f);
    if (!rot && !tra) continue;
    const OrdinalBins& b = rot ? c.rotation : c.translation;
    const double rank = ((rot ? 0.0 : 1.2) - b.lo) / b.width - 0.5;
    for (std::size_t k = 0; k < t.values.size(); ++k) t.values[k] = float(1.0 * (rank - double(k)));  // soft steps
  }
  const std::vector<std::uint8_t> bytes = write_weight_file(c, w);
  auto run = [&](double factor) {
    OdometerConfig oc = laser_config(bytes);
    oc.spread_calibration.network_translation *= factor;
    oc.spread_calibration.network_translation_per_m *= factor;
    oc.spread_calibration.network_rotation *= factor;
    oc.spread_calibration.network_rotation_per_m *= factor;
    Odometer odo(oc);
    push_ranges(odo, 0.0, yard_at(0.0));
    return push_ranges(odo, 0.1, yard_at(1.0));
  };
  const Estimate one = run(1.0), two = run(2.0);
  REQUIRE(one.origin == MotionOrigin::network);
  CHECK(one.translation_ordinal_spread_m > 0.005);  // about a bin (0.01 m)
  CHECK(two.translation_spread_m == doctest::Approx(2.0 * one.translation_spread_m));
  CHECK(two.rotation_spread_rad == doctest::Approx(2.0 * one.rotation_spread_rad));
  CHECK(two.confidence < one.confidence);
  const SpreadCalibration k;
  CHECK(one.translation_spread_m == doctest::Approx(std::hypot(k.network_translation * one.translation_ordinal_spread_m,
                                                               k.network_translation_per_m * one.delta_d)));
  CHECK(one.rotation_spread_rad == doctest::Approx(std::hypot(k.network_rotation * one.rotation_ordinal_spread_rad,
                                                              k.network_rotation_per_m * one.delta_d)));
  CHECK(one.confidence == doctest::Approx(spread_confidence(one.translation_spread_m, one.rotation_spread_rad,
                                                            k.confidence_scale_m, k.confidence_scale_rad)));
  // At an edge: a quarter of the motion integrated, confidence 0.
  const auto top = model_with_heads(ModelKind::laser, {Head::value, 0.0}, {Head::above});
  Odometer edge(laser_config(top));
  push_ranges(edge, 0.0, yard_at(0.0));
  const Estimate e = push_ranges(edge, 0.1, yard_at(1.0));
  CHECK(e.translation_spread_m == doctest::Approx(0.25 * e.delta_d));
  CHECK(e.confidence == 0.0);
  OdometerConfig bad = laser_config(top);
  bad.spread_calibration.icp_translation = 0.0;
  std::string error;
  CHECK(Odometer::create(bad, error) == nullptr);
  CHECK(error.find("spread_calibration") != std::string::npos);
}

TEST_CASE("odometer/spreads: a contested frame's spreads reach the ICP motion the gate refused") {
  // The yard driven 1.0 m straight ahead; a laser model that reads 1.8 m and 1° of turn on every
  // pair, confidently: ICP converges to the true motion, and the gate keeps the network's.
  const auto reads_long = model_with_heads(ModelKind::laser, {Head::value, 1.0 * kDeg}, {Head::value, 1.8});
  auto second_frame = [&](double share, double gate) {
    OdometerConfig oc;
    oc.model_bytes = reads_long;
    oc.decoding = Decoding::soft;
    oc.icp.max_correspondence_m = 3.0;
    oc.scan_refinement.gate = gate;
    oc.spread_calibration.contested_share = share;
    Odometer odo(oc);
    REQUIRE(odo.refines());
    push_ranges(odo, 0.0, yard_at(0.0));
    const Estimate e = push_ranges(odo, 0.1, yard_at(1.0));
    REQUIRE(e.status == FrameStatus::laser_only);
    CHECK(e.delta_d_icp == doctest::Approx(1.0).epsilon(0.01));
    CHECK(std::fabs(e.delta_theta_icp) < 0.002);
    return e;
  };
  const Estimate contested = second_frame(0.5, 9.0), plain = second_frame(0.0, 9.0);
  CHECK(contested.origin == MotionOrigin::network);
  CHECK_FALSE(contested.refined);
  CHECK(contested.delta_d == doctest::Approx(1.8).epsilon(0.01));   // the network's motion is integrated
  CHECK(contested.delta_d == plain.delta_d);                         // the share changes no motion
  CHECK(plain.translation_spread_m < 0.1);                           // a confident head
  CHECK(contested.translation_spread_m == doctest::Approx(0.5 * std::fabs(contested.delta_d - contested.delta_d_icp)));
  CHECK(contested.rotation_spread_rad ==
        doctest::Approx(0.5 * std::fabs(contested.delta_theta - contested.delta_theta_icp)));
  CHECK(std::fabs(contested.delta_d - contested.delta_d_icp) <= 2.0 * contested.translation_spread_m + 1e-12);
  CHECK(contested.confidence < plain.confidence);
  // Where the gate takes ICP's motion, nothing is contested: ICP's own calibrated spread.
  const Estimate refined = second_frame(0.5, 1e300);
  CHECK(refined.origin == MotionOrigin::icp);
  CHECK(refined.translation_spread_m < 0.1);
  OdometerConfig bad = laser_config(reads_long);
  bad.spread_calibration.contested_share = -0.1;
  std::string error;
  CHECK(Odometer::create(bad, error) == nullptr);
  CHECK(error.find("contested_share") != std::string::npos);
}

TEST_CASE("odometer/spreads: a cross-checked frame's spreads reach the laser model's motion, each by its share") {
  // A fusion model that reads 1.0 m and 0.2° on every pair, a laser fallback that reads 1.6 m and
  // 1.2°, both confidently; no refinement, so nothing else widens the spreads.
  const auto fusion_reads = model_with_heads(ModelKind::fusion, {Head::value, 0.2 * kDeg}, {Head::value, 1.0});
  const auto laser_reads = model_with_heads(ModelKind::laser, {Head::value, 1.2 * kDeg}, {Head::value, 1.6});
  const auto fusion_top = model_with_heads(ModelKind::fusion, {Head::value, 0.0}, {Head::above});
  std::vector<std::uint8_t> image(416 * 128 * 3);
  auto second_frame = [&](const std::vector<std::uint8_t>& main, bool fallback, bool cross_check, double share,
                          double translation_share = -1.0) {
    OdometerConfig oc;
    oc.model_bytes = main;
    if (fallback) oc.laser_fallback_bytes = laser_reads;
    oc.refinement = Refinement::none;
    oc.decoding = Decoding::soft;
    oc.cross_check = cross_check;
    oc.spread_calibration.cross_check_rotation_share = share;
    oc.spread_calibration.cross_check_translation_share = translation_share < 0.0 ? share : translation_share;
    Odometer odo(oc);
    auto push = [&](double t, double x) {
      for (std::size_t i = 0; i < image.size(); ++i) image[i] = std::uint8_t((i * 7 + std::size_t(x * 10)) % 251);
      const std::vector<float> ranges = yard_at(x);
      SensorFrame f;
      f.timestamp_s = t;
      f.laser = LaserScanView::ranges(ranges);
      f.camera = CameraImageView{image.data(), 416, 128, 0};
      return odo.push(f);
    };
    push(0.0, 0.0);
    const Estimate e = push(0.1, 1.0);
    REQUIRE(e.status == FrameStatus::fusion);
    return e;
  };
  const Estimate checked = second_frame(fusion_reads, true, true, 0.5);
  const Estimate plain = second_frame(fusion_reads, true, false, 0.5);
  REQUIRE(checked.cross_checked);
  CHECK(checked.delta_d_cross_check == doctest::Approx(1.6).epsilon(0.01));
  CHECK(checked.delta_theta_cross_check == doctest::Approx(1.2 * kDeg).epsilon(0.01));
  CHECK(checked.delta_d == doctest::Approx(1.0).epsilon(0.01));  // the fusion model's motion is integrated
  CHECK(checked.delta_d == plain.delta_d);                       // the cross-check changes no motion
  CHECK(checked.delta_theta == plain.delta_theta);
  CHECK(plain.translation_spread_m < 0.1);                       // confident heads
  CHECK(checked.translation_spread_m == doctest::Approx(0.5 * std::fabs(checked.delta_d_cross_check - checked.delta_d)));
  CHECK(checked.rotation_spread_rad ==
        doctest::Approx(0.5 * std::fabs(checked.delta_theta_cross_check - checked.delta_theta)));
  CHECK(std::fabs(checked.delta_d - checked.delta_d_cross_check) <= 2.0 * checked.translation_spread_m + 1e-12);
  CHECK(checked.confidence < plain.confidence);
  // Off, or without a laser fallback, or at share 0: the calibrated spreads alone.
  CHECK_FALSE(plain.cross_checked);
  CHECK(plain.delta_d_cross_check == 0.0);
  const Estimate alone = second_frame(fusion_reads, false, true, 0.5);
  CHECK_FALSE(alone.cross_checked);
  CHECK(alone.translation_spread_m == plain.translation_spread_m);
  const Estimate share0 = second_frame(fusion_reads, true, true, 0.0);
  CHECK(share0.cross_checked);
  CHECK(share0.translation_spread_m == plain.translation_spread_m);
  CHECK(share0.confidence == plain.confidence);
  // The default shares: the rotation's 0.5, the translation's 0.
  const SpreadCalibration defaults;
  const Estimate heading = second_frame(fusion_reads, true, true, defaults.cross_check_rotation_share,
                                        defaults.cross_check_translation_share);
  CHECK(defaults.cross_check_translation_share == 0.0);
  CHECK(heading.translation_spread_m == plain.translation_spread_m);
  CHECK(heading.rotation_spread_rad == doctest::Approx(0.5 * std::fabs(heading.delta_theta_cross_check - heading.delta_theta)));
  // A frame out of range is not cross-checked: its spreads are the edge's, its confidence 0.
  const Estimate top = second_frame(fusion_top, true, true, 0.5);
  CHECK((top.faults & fault::motion_out_of_range) != 0);
  CHECK_FALSE(top.cross_checked);
  CHECK(top.confidence == 0.0);
  OdometerConfig bad;
  bad.model_bytes = fusion_reads;
  bad.spread_calibration.cross_check_rotation_share = std::nan("");
  std::string error;
  CHECK(Odometer::create(bad, error) == nullptr);
  CHECK(error.find("cross_check_rotation_share") != std::string::npos);
  bad.spread_calibration.cross_check_rotation_share = 0.5;
  bad.spread_calibration.cross_check_translation_share = -1.0;
  CHECK(Odometer::create(bad, error) == nullptr);
  CHECK(error.find("-1.0") != std::string::npos);
}

TEST_CASE("odometer/edges: the threshold is the mass in the outermost class") {
  const ModelConfig c = test::paper_inputs_tiny_config(ModelKind::laser);
  // A translation head whose top class holds 40 %: in range at 0.5, out of range at 0.4.
  std::vector<float> p(c.translation.classes - 1, 0.9f);
  p.back() = 0.4f;
  CHECK(ordinal_edges(p).above == doctest::Approx(0.4));
  CHECK(ordinal_edges(p).below == doctest::Approx(0.1));
  const float logit = std::log(0.4f / 0.6f);
  for (double threshold : {0.5, 0.4}) {
    CAPTURE(threshold);
    ModelConfig mc = c;
    std::vector<WeightTensor> w = random_weights(mc, 5);
    for (WeightTensor& t : w) {
      if (t.name == "head_translation.fc2.weight") std::fill(t.values.begin(), t.values.end(), 0.0f);
      if (t.name == "head_translation.fc2.bias") {
        std::fill(t.values.begin(), t.values.end(), 5.0f);
        t.values.back() = logit;
      }
      if (t.name == "head_rotation.fc2.weight") std::fill(t.values.begin(), t.values.end(), 0.0f);
      if (t.name == "head_rotation.fc2.bias") t.values = head_logits(mc.rotation, Head::value, 0.0);
    }
    const std::vector<std::uint8_t> bytes = write_weight_file(mc, w);
    OdometerConfig oc = laser_config(bytes);
    oc.edge_probability = threshold;
    Odometer odo(oc);
    push_ranges(odo, 0.0, yard_at(0.0));
    const Estimate e = push_ranges(odo, 0.1, yard_at(1.0));
    CHECK(((e.faults & fault::motion_out_of_range) != 0) == (threshold <= 0.4));
  }
}

TEST_CASE("odometer/edges: beyond the top, the constant velocity of the frames before, at least the edge") {
  // The first pair has no velocity yet: the edge (2.7 m). Its 27 m/s carried over a pair across one
  // missing frame (0.2 s) give 5.4 m.
  const auto top = model_with_heads(ModelKind::laser, {Head::value, 0.0}, {Head::above});
  OdometerConfig tc = laser_config(top);
  Odometer odo(tc);
  push_ranges(odo, 0.0, yard_at(0.0));
  const Estimate first = push_ranges(odo, 0.1, yard_at(1.0));
  CHECK(first.origin == MotionOrigin::constant_velocity);
  CHECK(first.delta_d == doctest::Approx(2.7));
  const Estimate across = push_ranges(odo, 0.3, yard_at(2.0));
  CHECK((across.faults & fault::frames_missing) != 0);
  CHECK((across.faults & fault::motion_out_of_range) != 0);
  CHECK(across.delta_d == doctest::Approx(5.4));
  CHECK(across.x != first.x);
  // reset() forgets the velocity.
  odo.reset();
  push_ranges(odo, 1.0, yard_at(0.0));
  CHECK(push_ranges(odo, 1.1, yard_at(1.0)).delta_d == doctest::Approx(2.7));
}

TEST_CASE("odometer/edges: ICP beyond the edge is used where it converged and is plausible") {
  // A true motion of 3.5 m (beyond the 2.7 m head) in the yard; ICP starts from the edge.
  const auto top = model_with_heads(ModelKind::laser, {Head::value, 0.0}, {Head::above});
  OdometerConfig oc;
  oc.model_bytes = top;
  oc.icp.max_correspondence_m = 3.0;
  Odometer odo(oc);
  REQUIRE(odo.refines());
  push_ranges(odo, 0.0, yard_at(0.0));
  const Estimate e = push_ranges(odo, 0.1, yard_at(3.5));
  CHECK((e.faults & fault::motion_out_of_range) != 0);
  CHECK(e.origin == MotionOrigin::icp);
  CHECK(e.refined);
  CHECK(e.confidence == 0.0);
  CHECK(e.delta_d == doctest::Approx(3.5).epsilon(0.01));
  CHECK(std::fabs(e.delta_theta) < 0.002);

  SUBCASE("ICP below the edge contradicts the head: the constant velocity stands") {
    Odometer again(oc);
    push_ranges(again, 0.0, yard_at(0.0));
    const Estimate s = push_ranges(again, 0.1, yard_at(0.5));
    CHECK(s.delta_d_icp == doctest::Approx(0.5).epsilon(0.02));
    CHECK(s.origin == MotionOrigin::constant_velocity);
    CHECK(s.delta_d == doctest::Approx(2.7));
  }
  SUBCASE("ICP beyond what a road vehicle covers in the pair's time: not used") {
    OdometerConfig slow_car = oc;
    slow_car.max_speed_mps = 30.0;  // 3.0 m in 0.1 s
    Odometer again(slow_car);
    push_ranges(again, 0.0, yard_at(0.0));
    const Estimate s = push_ranges(again, 0.1, yard_at(3.5));
    CHECK(s.origin == MotionOrigin::constant_velocity);
  }
  SUBCASE("the rotation in range must agree with the network") {
    const auto turning = model_with_heads(ModelKind::laser, {Head::value, 3.0 * kDeg}, {Head::above});
    OdometerConfig tc = oc;
    tc.model_bytes = turning;
    Odometer again(tc);
    push_ranges(again, 0.0, yard_at(0.0));
    const Estimate s = push_ranges(again, 0.1, yard_at(3.5));  // ICP reads no turn; the head reads 3°
    CHECK(s.origin == MotionOrigin::constant_velocity);
    CHECK(s.delta_theta == doctest::Approx(3.0 * kDeg).epsilon(0.02));
  }
}

TEST_CASE("odometer/edges: a fallback model that reads the pair in range does not take over") {
  // A fusion model at its top edge, a laser fallback in range: beyond the main model's edge a
  // fallback reads short, so the frame keeps the main model's status and the constant velocity.
  const auto fusion_top = model_with_heads(ModelKind::fusion, {Head::value, 0.0}, {Head::above});
  const auto laser_ok = model_with_heads(ModelKind::laser, {Head::value, 0.5 * kDeg}, {Head::value, 2.0});
  const auto camera_top = model_with_heads(ModelKind::camera, {Head::value, 0.0}, {Head::above});
  OdometerConfig oc;
  oc.model_bytes = fusion_top;
  oc.laser_fallback_bytes = laser_ok;
  oc.camera_fallback_bytes = camera_top;
  oc.refinement = Refinement::none;
  oc.decoding = Decoding::soft;
  Odometer odo(oc);
  std::vector<std::uint8_t> image(416 * 128 * 3);
  for (std::size_t i = 0; i < image.size(); ++i) image[i] = std::uint8_t(i * 7 % 251);
  auto frame = [&](double t, double x) {
    SensorFrame f;
    f.timestamp_s = t;
    static std::vector<float> ranges;
    ranges = yard_at(x);
    f.laser = LaserScanView::ranges(ranges);
    f.camera = CameraImageView{image.data(), 416, 128, 0};
    return odo.push(f);
  };
  frame(0.0, 0.0);
  const Estimate e = frame(0.1, 1.0);
  CHECK((e.faults & fault::motion_out_of_range) != 0);
  CHECK(e.status == FrameStatus::fusion);
  CHECK(e.origin == MotionOrigin::constant_velocity);
  CHECK(e.delta_d == doctest::Approx(2.7));
  CHECK(e.confidence == 0.0);
}

TEST_CASE("odometer/frame timing: one missing frame is a motion, longer gaps are held, the wrong unit is flagged") {
  const auto bytes = model_with_heads(ModelKind::laser, {Head::value, 0.0}, {Head::value, 1.0});
  SUBCASE("one missing frame at 10 Hz: estimated, flagged frames_missing") {
    Odometer odo(laser_config(bytes));
    push_ranges(odo, 0.0, yard_at(0.0));
    CHECK(push_ranges(odo, 0.1, yard_at(0.0)).faults == fault::none);
    const Estimate e = push_ranges(odo, 0.3, yard_at(0.0));
    CHECK(e.status == FrameStatus::laser_only);
    CHECK(e.faults == fault::frames_missing);
    CHECK(e.delta_d == doctest::Approx(1.0).epsilon(0.02));
  }
  SUBCASE("two missing frames: held, pairs restart") {
    Odometer odo(laser_config(bytes));
    push_ranges(odo, 0.0, yard_at(0.0));
    const Estimate e = push_ranges(odo, 0.31, yard_at(0.0));
    CHECK(e.status == FrameStatus::held);
    CHECK(e.faults == fault::timestamp_gap);
    CHECK(push_ranges(odo, 0.41, yard_at(0.0)).status == FrameStatus::laser_only);
  }
  SUBCASE("max_missing_frames 0: no frame may be missing, 1.5 periods") {
    OdometerConfig oc = laser_config(bytes);
    oc.max_missing_frames = 0;
    Odometer odo(oc);
    push_ranges(odo, 0.0, yard_at(0.0));
    CHECK(push_ranges(odo, 0.2, yard_at(0.0)).faults == fault::timestamp_gap);
  }
  SUBCASE("timestamps in milliseconds: every frame a gap, flagged timestamp_rate from the second") {
    Odometer odo(laser_config(bytes));
    push_ranges(odo, 0.0, yard_at(0.0));
    CHECK(push_ranges(odo, 100.0, yard_at(0.0)).faults == fault::timestamp_gap);
    for (int i = 2; i < 6; ++i) {
      const Estimate e = push_ranges(odo, 100.0 * i, yard_at(0.0));
      CHECK(e.status == FrameStatus::held);
      CHECK(e.faults == (fault::timestamp_gap | fault::timestamp_rate));
    }
  }
  SUBCASE("a 5 Hz stream with frame_period_s 0.2: consecutive pairs") {
    OdometerConfig oc = laser_config(bytes);
    oc.frame_period_s = 0.2;
    Odometer odo(oc);
    push_ranges(odo, 0.0, yard_at(0.0));
    for (int i = 1; i < 4; ++i) CHECK(push_ranges(odo, 0.2 * i, yard_at(0.0)).faults == fault::none);
  }
  SUBCASE("bad settings are refused, naming the field") {
    for (double period : {0.0, -0.1, std::nan(""), double(INFINITY)}) {
      OdometerConfig oc = laser_config(bytes);
      oc.frame_period_s = period;
      std::string error;
      CHECK(Odometer::create(oc, error) == nullptr);
      CHECK(error.find("frame_period_s") != std::string::npos);
    }
    for (double p : {0.0, 1.5, std::nan("")}) {
      OdometerConfig oc = laser_config(bytes);
      oc.edge_probability = p;
      std::string error;
      CHECK(Odometer::create(oc, error) == nullptr);
      CHECK(error.find("edge_probability") != std::string::npos);
    }
  }
}

TEST_CASE("odometer/standstill: the block-mean image change against a naive reference") {
  // Odd sizes, so that the edge blocks are partial; block 1 is the plain mean absolute difference.
  const std::size_t w = 21, h = 13;
  std::vector<std::uint8_t> a(w * h * 3), b(w * h * 3);
  for (std::size_t i = 0; i < a.size(); ++i) {
    a[i] = std::uint8_t((i * 37 + 11) % 256);
    b[i] = std::uint8_t((i * 53 + 7) % 256);
  }
  for (std::size_t block : {std::size_t(1), std::size_t(4), std::size_t(8), std::size_t(32)}) {
    double total = 0.0;
    std::size_t count = 0;
    for (std::size_t by = 0; by * block < h; ++by)
      for (std::size_t bx = 0; bx * block < w; ++bx)
        for (std::size_t c = 0; c < 3; ++c) {
          double ma = 0.0, mb = 0.0, n = 0.0;
          for (std::size_t y = by * block; y < std::min(h, (by + 1) * block); ++y)
            for (std::size_t x = bx * block; x < std::min(w, (bx + 1) * block); ++x) {
              ma += a[(y * w + x) * 3 + c];
              mb += b[(y * w + x) * 3 + c];
              n += 1.0;
            }
          total += std::fabs(mb / n - ma / n);
          ++count;
        }
    CHECK(block_mean_change(a, b, w, h, block) == doctest::Approx(total / double(count)).epsilon(1e-12));
  }
  CHECK(block_mean_change(a, a, w, h) == 0.0);
  CHECK(block_mean_change(a, b, 0, h) == 0.0);
  // Pixel noise of +-1 level in a checkerboard averages out in each 8 x 8 block.
  std::vector<std::uint8_t> noisy(a);
  for (std::size_t y = 0; y < 8; ++y)
    for (std::size_t x = 0; x < 8; ++x)
      for (std::size_t c = 0; c < 3; ++c) {
        std::uint8_t& p = noisy[(y * w + x) * 3 + c];
        p = std::uint8_t(std::clamp(int(p) + ((x + y) % 2 ? 1 : -1), 0, 255));
      }
  CHECK(block_mean_change(a, noisy, w, h, 1) > 0.1);
  CHECK(block_mean_change(a, noisy, w, h, 8) < 0.05);
}

TEST_CASE("odometer/standstill: zero is integrated only where the camera saw no change and the laser model no motion") {
  // A fusion model that reads 1.0 m and 0.3° on every pair (as at the open-field stop: a standing
  // car read moving); laser fallbacks that read 0.1 m (a stop) or 1.6 m (a moving car).
  const auto fusion_reads = model_with_heads(ModelKind::fusion, {Head::value, 0.3 * kDeg}, {Head::value, 1.0});
  const auto laser_stop = model_with_heads(ModelKind::laser, {Head::value, 0.1 * kDeg}, {Head::value, 0.1});
  const auto laser_moves = model_with_heads(ModelKind::laser, {Head::value, 0.1 * kDeg}, {Head::value, 1.6});
  struct Setting {
    const std::vector<std::uint8_t>* laser = nullptr;
    bool standstill = true, cross_check = true;
    double max_image_change = OdometerConfig{}.standstill_max_image_change;
    int image_step = 0;  // levels added to every pixel of the second image (0: the same image, noisy)
  };
  auto second_frame = [&](const Setting& st) {
    OdometerConfig oc;
    oc.model_bytes = fusion_reads;
    if (st.laser) oc.laser_fallback_bytes = *st.laser;
    oc.refinement = Refinement::none;
    oc.decoding = Decoding::soft;
    oc.standstill = st.standstill;
    oc.cross_check = st.cross_check;
    oc.standstill_max_image_change = st.max_image_change;
    Odometer odo(oc);
    std::vector<std::uint8_t> image(416 * 128 * 3);
    auto push = [&](double t, int frame) {
      // A textured image; in the second frame one pixel in three is a level brighter (noise: not
      // byte-identical, so not a frozen camera), and every pixel image_step levels more.
      for (std::size_t i = 0; i < image.size(); ++i)
        image[i] = std::uint8_t(40 + (i * 7) % 151 + (frame == 1 ? st.image_step + int((i / 3) % 3 == 0) : 0));
      const std::vector<float> ranges = yard_at(0.0);
      SensorFrame f;
      f.timestamp_s = t;
      f.laser = LaserScanView::ranges(ranges);
      f.camera = CameraImageView{image.data(), 416, 128, 0};
      return odo.push(f);
    };
    const Estimate first = push(0.0, 0);
    const Estimate e = push(0.1, 1);
    REQUIRE(e.status == FrameStatus::fusion);
    CHECK(first.x == 0.0);
    return e;
  };
  const Estimate stop = second_frame({&laser_stop});
  CHECK(stop.origin == MotionOrigin::standstill);
  CHECK(stop.faults == fault::none);
  CHECK(stop.delta_d == 0.0);
  CHECK(stop.delta_theta == 0.0);
  CHECK(stop.x == 0.0);
  CHECK(stop.z == 0.0);
  CHECK_FALSE(stop.refined);
  CHECK(stop.delta_d_network == doctest::Approx(1.0).epsilon(0.01));  // what the fusion model read is kept
  CHECK(stop.cross_checked);
  CHECK(stop.translation_spread_m > 0.0);
  CHECK(std::isfinite(stop.translation_spread_m));
  // The rotation spread reaches the laser model's heading, by the cross-check's share.
  CHECK(stop.rotation_spread_rad >= 0.5 * std::fabs(stop.delta_theta_cross_check) - 1e-12);
  CHECK(stop.confidence > 0.0);
  // Not a stop: the laser model reads motion (a still image from a moving car), the image changed,
  // the standstill or the cross-check is off, or no laser model is loaded.
  for (const Setting& moving : {Setting{&laser_moves}, Setting{&laser_stop, true, true, 0.4, 3}, Setting{&laser_stop, false},
                                Setting{&laser_stop, true, false}, Setting{nullptr}}) {
    const Estimate e = second_frame(moving);
    CHECK(e.origin == MotionOrigin::network);
    CHECK(e.delta_d == doctest::Approx(1.0).epsilon(0.01));
  }
  // The image threshold is inclusive, and just below the pair's change nothing stops.
  std::vector<std::uint8_t> a(416 * 128 * 3), b(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    a[i] = std::uint8_t(40 + (i * 7) % 151);
    b[i] = std::uint8_t(a[i] + int((i / 3) % 3 == 0));
  }
  const double change = block_mean_change(a, b, 416, 128);
  CHECK(change > 0.0);
  CHECK(second_frame({&laser_stop, true, true, change}).origin == MotionOrigin::standstill);
  CHECK(second_frame({&laser_stop, true, true, change * 0.999}).origin == MotionOrigin::network);
  CHECK(motion_origin_name(MotionOrigin::standstill) == "standstill");
  OdometerConfig bad;
  bad.model_bytes = fusion_reads;
  bad.standstill_max_laser_m = std::nan("");
  std::string error;
  CHECK(Odometer::create(bad, error) == nullptr);
  CHECK(error.find("standstill_max_laser_m") != std::string::npos);
  bad.standstill_max_laser_m = 0.2;
  bad.standstill_max_image_change = -1.0;
  CHECK(Odometer::create(bad, error) == nullptr);
  CHECK(error.find("standstill_max_image_change") != std::string::npos);
}
