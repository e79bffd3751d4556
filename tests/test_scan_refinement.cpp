// The scan refinement gate (odometer/scan_refinement.hpp) against a naive restatement of its
// formula, its refusals (ICP not converged, NaN), the guess it starts ICP from, and end to end: a
// network motion off by a few centimetres is refined to the true motion of a ray-cast scan pair,
// one off by metres is not.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "fusion/odometer/scan_refinement.hpp"
#include "support/yard_scans.hpp"

using namespace fusion;

namespace {

IcpResult icp_at(double d, double theta, bool ok = true) {
  IcpResult r;
  r.motion = PlanarMotion{d, theta};
  r.ok = ok;
  return r;
}

// The gate as the header states it, written out again.
bool naive_accepts(double dn, double tn, double st, double sr, double di, double ti, const ScanRefinementOptions& o) {
  const double zd = (di - dn) / std::sqrt(st * st + o.translation_floor_m * o.translation_floor_m);
  const double zr = (ti - tn) / std::sqrt(sr * sr + o.rotation_floor_rad * o.rotation_floor_rad);
  return zd * zd + zr * zr < o.gate;
}

}  // namespace

TEST_CASE("odometer/scan refinement gate against its formula") {
  const ScanRefinementOptions o;
  const PlanarMotion net{1.20, 0.010};
  int accepted = 0, rejected = 0;
  for (double dd : {-0.3, -0.1, -0.05, -0.01, 0.0, 0.02, 0.08, 0.2})
    for (double dt : {-0.01, -0.003, -0.001, 0.0, 0.0005, 0.002, 0.02})
      for (double st : {0.0, 0.02, 0.1})
        for (double sr : {0.0, 0.0005, 0.003}) {
          const RefinedMotion r = refine_motion(net, st, sr, icp_at(net.delta_d + dd, net.delta_theta + dt), o);
          const bool expect = naive_accepts(net.delta_d, net.delta_theta, st, sr, net.delta_d + dd, net.delta_theta + dt, o);
          INFO("dd ", dd, " dt ", dt, " spreads ", st, " ", sr);
          CHECK(r.refined == expect);
          CHECK(r.motion.delta_d == (expect ? net.delta_d + dd : net.delta_d));
          CHECK(r.motion.delta_theta == (expect ? net.delta_theta + dt : net.delta_theta));
          (expect ? accepted : rejected)++;
        }
  CHECK(accepted > 20);  // the sweep covers both sides of the gate
  CHECK(rejected > 20);
}

TEST_CASE("odometer/scan refinement keeps the network's motion when ICP failed") {
  const PlanarMotion net{0.8, -0.02};
  const RefinedMotion lost = refine_motion(net, 0.05, 0.001, icp_at(0.8, -0.02, false));
  CHECK_FALSE(lost.refined);
  CHECK(std::isinf(lost.distance2));
  CHECK(lost.motion.delta_d == net.delta_d);
  const RefinedMotion nan = refine_motion(net, 0.05, 0.001, icp_at(std::numeric_limits<double>::quiet_NaN(), -0.02));
  CHECK_FALSE(nan.refined);
  CHECK(nan.motion.delta_d == net.delta_d);
  const RefinedMotion nan_spread = refine_motion(net, std::numeric_limits<double>::quiet_NaN(), 0.001, icp_at(0.81, -0.02));
  CHECK_FALSE(nan_spread.refined);
}

TEST_CASE("odometer/scan refinement guess moves along the chord of the network's motion") {
  const IcpResult g = refinement_guess(PlanarMotion{2.0, 0.1});  // turning right: yaw -0.1 in the velodyne frame
  CHECK(g.phi == doctest::Approx(-0.1));
  CHECK(g.tx == doctest::Approx(2.0 * std::cos(0.05)));
  CHECK(g.ty == doctest::Approx(-2.0 * std::sin(0.05)));
  CHECK(std::hypot(g.tx, g.ty) == doctest::Approx(2.0));
}

TEST_CASE("odometer/scan refinement end to end on a ray-cast pair") {
  const auto world = test_support::yard();
  const auto prev = test_support::cast(world, 0, 0, 0);
  // The true motion: forward 1.1 m along a slight left yaw (delta_theta = -phi).
  const double phi = 0.03, tx = 1.1 * std::cos(phi / 2), ty = 1.1 * std::sin(phi / 2);
  const auto curr = test_support::cast(world, tx, ty, phi);
  Icp2d icp;
  SUBCASE("a network off by 6 cm and 0.1° is refined to the truth") {
    const PlanarMotion net{1.16, -phi + 0.0017};
    const IcpResult m = icp.match(prev, curr, refinement_guess(net));
    const RefinedMotion r = refine_motion(net, 0.05, 0.001, m);
    REQUIRE(r.refined);
    CHECK(std::fabs(r.motion.delta_d - 1.1) < 0.01);
    CHECK(std::fabs(r.motion.delta_theta + phi) < 0.001);
  }
  SUBCASE("a confident network 0.5 m away is not overruled, though ICP found the truth") {
    const PlanarMotion net{1.6, -phi};
    const IcpResult m = icp.match(prev, curr, refinement_guess(net));
    REQUIRE(m.ok);
    CHECK(std::fabs(m.motion.delta_d - 1.1) < 0.01);  // ICP converges from 0.5 m off in this yard
    const RefinedMotion r = refine_motion(net, 0.02, 0.0005, m);
    CHECK_FALSE(r.refined);
    CHECK(r.motion.delta_d == 1.6);
    // The same ICP result with an unsure translation head (spread 0.3 m) is taken.
    CHECK(refine_motion(net, 0.3, 0.0005, m).refined);
  }
}

namespace {

IcpResult icp_with_variances(double d, double theta, double var_d, double var_theta) {
  IcpResult r = icp_at(d, theta);
  r.tx = d;  // along x: variance_d() is covariance[0]
  r.covariance[0] = var_d;
  r.covariance[4] = 1e-6;
  r.covariance[8] = var_theta;
  return r;
}

}  // namespace

TEST_CASE("odometer/scan refinement weighted combination against its formula") {
  ScanRefinementOptions o;
  o.combination = RefinementCombination::weighted;
  o.icp_sigma_scale = 6.0;
  const PlanarMotion net{2.30, 0.004};
  int accepted = 0, rejected = 0;
  for (double dd : {-0.4, -0.1, 0.0, 0.03, 0.15})
    for (double dt : {-0.006, 0.0, 0.001, 0.02})
      for (double st : {0.0, 0.1})
        for (double sr : {0.0, 0.002})
          for (double sd_icp : {0.0, 0.002, 0.05})
            for (double sr_icp : {0.0, 1e-4, 2e-3}) {
              const IcpResult m = icp_with_variances(net.delta_d + dd, net.delta_theta + dt, sd_icp * sd_icp, sr_icp * sr_icp);
              const RefinedMotion r = refine_motion(net, st, sr, m, o);
              const double vn_d = st * st + o.translation_floor_m * o.translation_floor_m;
              const double vn_r = sr * sr + o.rotation_floor_rad * o.rotation_floor_rad;
              const double vi_d = 36.0 * sd_icp * sd_icp, vi_r = 36.0 * sr_icp * sr_icp;
              const bool expect = dd * dd / (vn_d + vi_d) + dt * dt / (vn_r + vi_r) < o.gate;
              INFO("dd ", dd, " dt ", dt, " spreads ", st, " ", sr, " ICP sigmas ", sd_icp, " ", sr_icp);
              REQUIRE(r.refined == expect);
              if (expect) {
                CHECK(r.motion.delta_d == doctest::Approx((net.delta_d / vn_d + m.motion.delta_d / (vi_d > 0 ? vi_d : 1e-300)) /
                                                          (1 / vn_d + 1 / (vi_d > 0 ? vi_d : 1e-300))));
                CHECK(r.motion.delta_theta == doctest::Approx((net.delta_theta / vn_r + m.motion.delta_theta / (vi_r > 0 ? vi_r : 1e-300)) /
                                                              (1 / vn_r + 1 / (vi_r > 0 ? vi_r : 1e-300))));
                ++accepted;
              } else {
                CHECK(r.motion.delta_d == net.delta_d);
                CHECK(r.motion.delta_theta == net.delta_theta);
                ++rejected;
              }
            }
  CHECK(accepted > 50);
  CHECK(rejected > 50);
}

TEST_CASE("odometer/scan refinement weighted: a corridor keeps the network's distance, and bad variances are refused") {
  ScanRefinementOptions o;
  o.combination = RefinementCombination::weighted;
  const PlanarMotion net{2.4, 0.001};
  // ICP 1 m off along an axis it cannot see (σ 10 m): accepted, the distance stays the network's
  // to 1 %, the heading (σ 0.0001 rad) is ICP's.
  const RefinedMotion corridor = refine_motion(net, 0.1, 0.001, icp_with_variances(1.4, 0.0015, 100.0, 1e-8), o);
  REQUIRE(corridor.refined);
  CHECK(std::fabs(corridor.motion.delta_d - 2.4) < 0.01 * 1.0);
  CHECK(corridor.motion.delta_theta == doctest::Approx(0.0015).epsilon(0.02));
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const RefinedMotion blind = refine_motion(net, 0.1, 0.001, icp_with_variances(1.4, 0.0015, inf, 1e-8), o);
  REQUIRE(blind.refined);
  CHECK(blind.motion.delta_d == net.delta_d);
  CHECK_FALSE(refine_motion(net, 0.1, 0.001, icp_with_variances(2.4, 0.001, nan, 1e-8), o).refined);
  CHECK_FALSE(refine_motion(net, 0.1, 0.001, icp_with_variances(2.4, 0.001, -1.0, 1e-8), o).refined);
  CHECK_FALSE(refine_motion(net, 0.1, 0.001, icp_at(2.4, 0.001, false), o).refined);
  // With ICP's variance 0 the weighted mean is ICP's motion: the replace combination's answer.
  const IcpResult exact = icp_with_variances(2.35, 0.0012, 0.0, 0.0);
  const RefinedMotion w = refine_motion(net, 0.05, 0.001, exact, o);
  const RefinedMotion r = refine_motion(net, 0.05, 0.001, exact);
  CHECK(w.refined == r.refined);
  CHECK(w.motion.delta_d == doctest::Approx(r.motion.delta_d).epsilon(1e-14));
  CHECK(w.motion.delta_theta == doctest::Approx(r.motion.delta_theta).epsilon(1e-14));
}

TEST_CASE("odometer/scan refinement weighted-heading: replace's gate and distance, the weighted heading") {
  ScanRefinementOptions o;
  o.combination = RefinementCombination::weighted_heading;
  o.icp_sigma_scale = 6.0;
  const PlanarMotion net{1.5, 0.002};
  for (double dd : {-0.2, -0.02, 0.0, 0.05})
    for (double dt : {-0.004, 0.0, 0.001})
      for (double sr_icp : {0.0, 1e-4, 1e-3}) {
        const IcpResult m = icp_with_variances(net.delta_d + dd, net.delta_theta + dt, 1e-4, sr_icp * sr_icp);
        const RefinedMotion w = refine_motion(net, 0.05, 0.001, m, o);
        const RefinedMotion r = refine_motion(net, 0.05, 0.001, m);  // replace: the same gate
        INFO("dd ", dd, " dt ", dt, " ICP heading sigma ", sr_icp);
        REQUIRE(w.refined == r.refined);
        CHECK(w.distance2 == r.distance2);
        if (!w.refined) {
          CHECK(w.motion.delta_theta == net.delta_theta);
          continue;
        }
        CHECK(w.motion.delta_d == m.motion.delta_d);  // the distance is ICP's, as replace's
        const double vn = 0.001 * 0.001 + o.rotation_floor_rad * o.rotation_floor_rad;  // spread_r² + floor²
        const double vi = 36.0 * sr_icp * sr_icp;
        CHECK(w.motion.delta_theta == doctest::Approx(net.delta_theta + vn / (vn + vi) * dt).epsilon(1e-12));
      }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(refine_motion(net, 0.05, 0.001, icp_with_variances(1.5, 0.002, 1e-4, nan), o).refined);
}
