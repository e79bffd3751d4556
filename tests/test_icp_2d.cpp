// The ICP baseline on scans ray-cast in a 2D world (a walled yard with boxes) from two poses with
// a known motion: it must recover the motion, report failure on empty scans, and with de-skewing
// recover it from scans measured along the laser's sweep.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <vector>

#include "fusion/odometer/icp_2d.hpp"
#include "fusion/odometer/laser_scan.hpp"
#include "support/yard_scans.hpp"

using namespace fusion;
using test_support::cast;
using test_support::yard;


TEST_CASE("odometer/icp_2d recovers a known planar motion") {
  const auto world = yard();
  const auto prev = cast(world, 0, 0, 0);
  for (auto [tx, ty, phi] : std::vector<std::array<double, 3>>{{0.8, 0.05, 0.02}, {1.5, -0.1, -0.04}, {0.0, 0.0, 0.0}}) {
    const auto curr = cast(world, tx, ty, phi);
    Icp2d icp;
    const IcpResult r = icp.match(prev, curr);
    INFO("true (", tx, ", ", ty, ", ", phi, "), found (", r.tx, ", ", r.ty, ", ", r.phi, "), ", r.iterations, " iterations");
    REQUIRE(r.ok);
    CHECK(std::fabs(r.tx - tx) < 0.01);
    CHECK(std::fabs(r.ty - ty) < 0.01);
    CHECK(std::fabs(r.phi - phi) < 0.001);
    CHECK(r.motion.delta_d == doctest::Approx(std::hypot(r.tx, r.ty)));
    CHECK(r.motion.delta_theta == doctest::Approx(-r.phi));  // a left yaw is a negative delta_theta
  }
}

TEST_CASE("odometer/icp_2d refuses scans with too few points") {
  const std::vector<float> empty(kLaserBins, 0.0f);
  Icp2d icp;
  CHECK_FALSE(icp.match(empty, empty).ok);
}

namespace {

// Ranges with a deterministic, slowly varying ±1 cm ripple (a period of 126 bins: it bends the
// walls a little but not their local lines), so that the residuals and the covariance are not 0.
std::vector<float> rippled(std::vector<float> r) {
  for (std::size_t b = 0; b < r.size(); ++b)
    if (r[b] > 0.0f) r[b] += 0.01f * float(std::sin(double(b) * 0.05));
  return r;
}

// rms² H⁻¹ at pose (tx, ty, phi), written out again: every correspondence found by a search over all
// previous points (the nearest within max_correspondence_m, the line to the closer of its two scan
// neighbours within 20 bins), H = Σ J Jᵀ, then the 3x3 inverse by cofactors.
std::array<double, 9> naive_covariance(const std::vector<float>& prev, const std::vector<float>& curr, double tx,
                                       double ty, double phi, const IcpOptions& o = {}) {
  auto points = [&](const std::vector<float>& r, std::vector<std::array<double, 3>>& out) {
    for (std::size_t b = 0; b < r.size(); ++b)
      if (r[b] >= o.min_range_m && r[b] <= o.max_range_m) {
        const double a = double(b) * kLaserBinWidthDeg * M_PI / 180.0;
        out.push_back({r[b] * std::cos(a), r[b] * std::sin(a), double(b)});
      }
  };
  std::vector<std::array<double, 3>> p, c;
  points(prev, p);
  points(curr, c);
  double h[9] = {}, sq = 0.0;
  std::size_t pairs = 0;
  for (const auto& q : c) {
    const double rx = std::cos(phi) * q[0] - std::sin(phi) * q[1], ry = std::sin(phi) * q[0] + std::cos(phi) * q[1];
    const double px = rx + tx, py = ry + ty;
    std::size_t best = p.size();
    double best_d2 = o.max_correspondence_m * o.max_correspondence_m;
    for (std::size_t j = 0; j < p.size(); ++j) {
      const double d2 = (p[j][0] - px) * (p[j][0] - px) + (p[j][1] - py) * (p[j][1] - py);
      if (d2 < best_d2) best_d2 = d2, best = j;
    }
    if (best == p.size()) continue;
    std::size_t other = p.size();
    double other_d2 = 4.0 * o.max_correspondence_m * o.max_correspondence_m;
    for (std::size_t j : {best - 1, best + 1}) {
      if (j >= p.size() || std::fabs(p[j][2] - p[best][2]) > 20) continue;
      const double d2 = (p[j][0] - p[best][0]) * (p[j][0] - p[best][0]) + (p[j][1] - p[best][1]) * (p[j][1] - p[best][1]);
      if (d2 > 1e-12 && d2 < other_d2) other_d2 = d2, other = j;
    }
    if (other == p.size()) continue;
    const double len = std::sqrt(other_d2);
    const double nx = -(p[other][1] - p[best][1]) / len, ny = (p[other][0] - p[best][0]) / len;
    const double e = nx * (px - p[best][0]) + ny * (py - p[best][1]);
    const double j3[3] = {nx, ny, -nx * ry + ny * rx};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) h[3 * a + b] += j3[a] * j3[b];
    sq += e * e;
    ++pairs;
  }
  const double r2 = sq / double(pairs);
  const double det = h[0] * (h[4] * h[8] - h[5] * h[7]) - h[1] * (h[3] * h[8] - h[5] * h[6]) + h[2] * (h[3] * h[7] - h[4] * h[6]);
  return {r2 * (h[4] * h[8] - h[5] * h[7]) / det, r2 * (h[2] * h[7] - h[1] * h[8]) / det, r2 * (h[1] * h[5] - h[2] * h[4]) / det,
          r2 * (h[5] * h[6] - h[3] * h[8]) / det, r2 * (h[0] * h[8] - h[2] * h[6]) / det, r2 * (h[2] * h[3] - h[0] * h[5]) / det,
          r2 * (h[3] * h[7] - h[4] * h[6]) / det, r2 * (h[1] * h[6] - h[0] * h[7]) / det, r2 * (h[0] * h[4] - h[1] * h[3]) / det};
}

// A straight corridor 8 m wide and 300 m long with a 0.4 m stub across it every 25 m on one side:
// the walls fix the lateral position and the heading, only the stubs the position along it.
std::vector<test_support::Segment> corridor() {
  std::vector<test_support::Segment> w = {{-150, -4, 150, -4}, {-150, 4, 150, 4}};
  for (double x = -150; x <= 150; x += 25) w.push_back({x, 3.6, x, 4.0});
  return w;
}

}  // namespace

TEST_CASE("odometer/icp_2d covariance against rms² H⁻¹ of its correspondences, written out again") {
  const auto world = yard();
  const auto prev = rippled(cast(world, 0, 0, 0));
  const auto curr = rippled(cast(world, 0.9, 0.04, 0.015));
  Icp2d icp;
  const IcpResult r = icp.match(prev, curr);
  REQUIRE(r.ok);
  REQUIRE(r.rms_m > 1e-3);
  const auto naive = naive_covariance(prev, curr, r.tx, r.ty, r.phi);
  for (int k = 0; k < 9; ++k) {
    INFO("entry ", k, ": ", r.covariance[k], " against ", naive[k]);
    CHECK(r.covariance[k] == doctest::Approx(naive[k]).epsilon(0.02).scale(1e-3 * std::sqrt(naive[0] * naive[4])));
  }
  CHECK(r.covariance[1] == doctest::Approx(r.covariance[3]).epsilon(1e-9));  // H⁻¹ of a symmetric H, column by column
  CHECK(r.variance_theta() == r.covariance[8]);
  const double u = r.tx / std::hypot(r.tx, r.ty), v = r.ty / std::hypot(r.tx, r.ty);
  CHECK(r.variance_d() == doctest::Approx(u * u * naive[0] + 2 * u * v * naive[1] + v * v * naive[4]).epsilon(0.02));
}

TEST_CASE("odometer/icp_2d covariance is large along a corridor and small across it") {
  const auto world = corridor();
  const auto prev = rippled(cast(world, 0, 0, 0));
  const auto curr = rippled(cast(world, 2.4, 0.0, 0.0));
  Icp2d icp;
  IcpResult guess;
  guess.tx = 2.3;  // the network's motion, 10 cm short
  const IcpResult r = icp.match(prev, curr, guess);
  REQUIRE(r.ok);
  INFO("variances along ", r.covariance[0], ", across ", r.covariance[4], ", heading ", r.covariance[8]);
  CHECK(r.covariance[0] > 20.0 * r.covariance[4]);
  CHECK(r.variance_d() == doctest::Approx(r.covariance[0]).epsilon(0.01));  // delta_d runs along the corridor
  // In the yard, where every direction is seen, the translation variances are of one size.
  const IcpResult y = icp.match(rippled(cast(yard(), 0, 0, 0)), rippled(cast(yard(), 2.4, 0, 0)));
  REQUIRE(y.ok);
  CHECK(y.covariance[0] < 5.0 * y.covariance[4]);
  CHECK(y.covariance[0] < r.covariance[0] / 5.0);
}

TEST_CASE("odometer/icp_2d variance of delta_d without a translation is the larger eigenvalue") {
  IcpResult r;
  r.covariance[0] = 4e-4, r.covariance[1] = r.covariance[3] = 1e-4, r.covariance[4] = 1e-4;
  const double mean = 2.5e-4, half = std::sqrt(1.5e-4 * 1.5e-4 + 1e-4 * 1e-4);
  CHECK(r.variance_d() == doctest::Approx(mean + half));
  r.tx = 0.0, r.ty = 2.0;  // along y: the y variance
  CHECK(r.variance_d() == doctest::Approx(1e-4));
}

namespace {

struct SweptPair {
  std::vector<float> prev, curr;
};

// Two consecutive frames of a car moving by (tx, ty, phi) per frame through the yard, each scan
// measured along its sweep; the pair spans `frames` frame periods (2: one frame missing).
SweptPair swept_pair(double tx, double ty, double phi, int frames = 1) {
  const auto world = test_support::yard();
  // The second pose: `frames` steps of the per-frame motion (small turn: composed exactly).
  double x = -4.0, y = 1.0, h = 0.0;
  SweptPair p{test_support::cast_swept(world, x, y, h, tx, ty, phi), {}};
  for (int k = 0; k < frames; ++k) {
    x += std::cos(h) * tx - std::sin(h) * ty;
    y += std::sin(h) * tx + std::cos(h) * ty;
    h += phi;
  }
  p.curr = test_support::cast_swept(world, x, y, h, tx, ty, phi);
  return p;
}

// The pair's true motion in the first velodyne frame, as a guess.
IcpResult true_motion(double tx, double ty, double phi, int frames) {
  IcpResult g;
  double x = 0, y = 0, h = 0;
  for (int k = 0; k < frames; ++k) {
    x += std::cos(h) * tx - std::sin(h) * ty;
    y += std::sin(h) * tx + std::cos(h) * ty;
    h += phi;
  }
  g.tx = x;
  g.ty = y;
  g.phi = h;
  return g;
}

}  // namespace

TEST_CASE("odometer/icp_2d de-skews scans measured along the sweep") {
  // 2.5 m a frame (90 km/h at 10 Hz) with a slight left turn.
  const double tx = 2.5, ty = 0.02, phi = 0.01;
  const SweptPair pair = swept_pair(tx, ty, phi);
  const IcpResult truth = true_motion(tx, ty, phi, 1);
  IcpOptions raw_options, deskew_options;
  raw_options.deskew = false;
  deskew_options.deskew = true;
  Icp2d raw(raw_options), deskewed(deskew_options);
  const IcpResult r = raw.match(pair.prev, pair.curr, truth);
  const IcpResult d = deskewed.match(pair.prev, pair.curr, truth);
  REQUIRE(r.ok);
  REQUIRE(d.ok);
  const double raw_t = std::hypot(r.tx - truth.tx, r.ty - truth.ty), raw_phi = std::fabs(r.phi - truth.phi);
  const double de_t = std::hypot(d.tx - truth.tx, d.ty - truth.ty), de_phi = std::fabs(d.phi - truth.phi);
  INFO("raw error ", raw_t, " m, ", raw_phi, " rad; de-skewed ", de_t, " m, ", de_phi, " rad");
  CHECK(de_t < 0.002);
  CHECK(de_phi < 2e-5);
  CHECK(raw_phi > 4e-4);  // 0.02°: the steady heading bias a raw match takes at this speed
  // The distortion is what the raw match gets wrong: well beyond the de-skewed errors.
  CHECK(raw_t + 50.0 * raw_phi > 5.0 * (de_t + 50.0 * de_phi));
}

TEST_CASE("odometer/icp_2d de-skews a pair across a missing frame by one sweep's share of its motion") {
  const double tx = 2.0, ty = -0.01, phi = -0.008;
  const SweptPair pair = swept_pair(tx, ty, phi, 2);
  const IcpResult truth = true_motion(tx, ty, phi, 2);
  IcpOptions o;
  o.deskew = true;
  Icp2d icp(o);
  const IcpResult half = icp.match(pair.prev, pair.curr, truth, 0.5);  // a sweep is half the pair's time
  const IcpResult whole = icp.match(pair.prev, pair.curr, truth, 1.0);
  REQUIRE(half.ok);
  REQUIRE(whole.ok);
  const double half_err = std::hypot(half.tx - truth.tx, half.ty - truth.ty) + 50.0 * std::fabs(half.phi - truth.phi);
  const double whole_err = std::hypot(whole.tx - truth.tx, whole.ty - truth.ty) + 50.0 * std::fabs(whole.phi - truth.phi);
  INFO("error with the sweep's share ", half_err, ", with the pair's whole motion ", whole_err);
  CHECK(half_err < 0.005);
  CHECK(whole_err > 10.0 * half_err);
  // A share that is not finite and positive de-skews nothing: the raw match.
  IcpOptions raw_options;
  raw_options.deskew = false;
  Icp2d raw(raw_options);
  const IcpResult r = raw.match(pair.prev, pair.curr, truth);
  for (double bad : {0.0, -1.0, std::nan("")}) {
    const IcpResult n = icp.match(pair.prev, pair.curr, truth, bad);
    CHECK(n.tx == r.tx);
    CHECK(n.ty == r.ty);
    CHECK(n.phi == r.phi);
  }
}
