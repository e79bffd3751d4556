// The ICP baseline on scans ray-cast in a 2D world (a walled yard with boxes) from two poses with
// a known motion: it must recover the motion, and report failure on empty scans.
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
