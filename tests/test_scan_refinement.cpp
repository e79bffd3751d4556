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
  const double rel = o.translation_floor_fraction * dn;
  const double zd = (di - dn) / std::sqrt(st * st + o.translation_floor_m * o.translation_floor_m + rel * rel);
  const double zr = (ti - tn) / std::sqrt(sr * sr + o.rotation_floor_rad * o.rotation_floor_rad);
  return zd * zd + zr * zr < o.gate;
}

}  // namespace

TEST_CASE("odometer/scan refinement gate against its formula") {
  for (double fraction : {0.0, 0.05, 0.2})
    for (double distance : {0.3, 1.2, 3.5}) {
      ScanRefinementOptions o;
      o.translation_floor_fraction = fraction;
      const PlanarMotion net{distance, 0.010};
      int accepted = 0, rejected = 0;
      for (double dd : {-0.8, -0.3, -0.1, -0.05, -0.01, 0.0, 0.02, 0.08, 0.2, 0.5})
        for (double dt : {-0.01, -0.003, -0.001, 0.0, 0.0005, 0.002, 0.02})
          for (double st : {0.0, 0.02, 0.1})
            for (double sr : {0.0, 0.0005, 0.003}) {
              const RefinedMotion r = refine_motion(net, st, sr, icp_at(net.delta_d + dd, net.delta_theta + dt), o);
              const bool expect =
                  naive_accepts(net.delta_d, net.delta_theta, st, sr, net.delta_d + dd, net.delta_theta + dt, o);
              INFO("fraction ", fraction, " distance ", distance, " dd ", dd, " dt ", dt, " spreads ", st, " ", sr);
              CHECK(r.refined == expect);
              CHECK(r.motion.delta_d == (expect ? net.delta_d + dd : net.delta_d));
              CHECK(r.motion.delta_theta == (expect ? net.delta_theta + dt : net.delta_theta));
              (expect ? accepted : rejected)++;
            }
      INFO("fraction ", fraction, " distance ", distance);
      CHECK(accepted > 20);  // the sweep covers both sides of the gate
      CHECK(rejected > 20);
    }
}

TEST_CASE("odometer/scan refinement: the translation floor grows with the network's distance") {
  // A confident network (spread 2 cm) reading a 3.5 m frame 0.3 m long: the fixed floors alone call
  // ICP's correct motion a 9-sigma outlier; the default share of the distance (5 %) lets it in, and
  // still refuses an ICP motion a metre away (a wrong minimum along a featureless road).
  ScanRefinementOptions fixed;
  fixed.translation_floor_fraction = 0.0;
  const ScanRefinementOptions relative;
  CHECK(relative.translation_floor_fraction == doctest::Approx(0.05));
  const PlanarMotion net{3.8, 0.0};
  CHECK_FALSE(refine_motion(net, 0.02, 0.001, icp_at(3.5, 0.0), fixed).refined);
  const RefinedMotion r = refine_motion(net, 0.02, 0.001, icp_at(3.5, 0.0), relative);
  CHECK(r.refined);
  CHECK(r.motion.delta_d == 3.5);
  CHECK_FALSE(refine_motion(net, 0.02, 0.001, icp_at(2.8, 0.0), relative).refined);
  // In the city the share is small: at 0.5 m it adds 2.5 cm to the 3 cm floor.
  CHECK(refinement_translation_variance(relative, 0.0, 0.5) == doctest::Approx(0.03 * 0.03 + 0.025 * 0.025));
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
