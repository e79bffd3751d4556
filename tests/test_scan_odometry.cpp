// The gated scan-odometry baseline (fusion/odometer/scan_odometry.hpp) in the walled yard of the
// scan-matcher tests: the first pair re-initialises from rest even when the car already moves, a
// steady drive is matched pair after pair, an impossible pair falls back to the prior, a sudden jump in
// speed beyond the gate is held to the prior until re-initialisation takes the new speed, and a
// bad dt integrates nothing.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "fusion/odometer/scan_odometry.hpp"
#include "support/yard_scans.hpp"

namespace {

using namespace fusion;

std::vector<float> yard_at(double x, double y = 0.0, double phi = 0.0) {
  static const auto world = test_support::yard();
  return test_support::cast(world, x, y, phi);
}

ScanOdometryOptions wide_options() {
  ScanOdometryOptions o;
  o.icp.max_correspondence_m = 1.5;  // the yard's few walls: a wider basin than the road default
  return o;
}

}  // namespace

TEST_CASE("odometer/scan odometry: re-initialises on the first pair, then matches a steady drive") {
  ScanOdometry so(wide_options());
  double x = -5.0;
  std::vector<float> prev = yard_at(x);
  for (int i = 0; i < 6; ++i) {
    CAPTURE(i);
    x += 0.8;
    const std::vector<float> curr = yard_at(x);
    const ScanOdometryStep s = so.step(prev, curr, 0.1);
    CHECK(s.outcome == (i == 0 ? ScanMatchOutcome::reinitialised : ScanMatchOutcome::matched));
    CHECK(s.motion.delta_d == doctest::Approx(0.8).epsilon(0.02));
    CHECK(std::abs(s.motion.delta_theta) < 0.002);
    prev = curr;
  }
}

TEST_CASE("odometer/scan odometry: an impossible pair falls back to the prior") {
  ScanOdometry so(wide_options());
  std::vector<float> a = yard_at(-5.0), b = yard_at(-4.2), c = yard_at(-3.4);
  so.step(a, b, 0.1);
  REQUIRE(so.step(b, c, 0.1).outcome == ScanMatchOutcome::matched);
  // The next scan seen from 3 m to the side and turned 17°: no car moves so between two frames.
  const std::vector<float> wrong = yard_at(-3.4, 3.0, 0.3);
  const ScanOdometryStep s = so.step(c, wrong, 0.1);
  CHECK(s.outcome == ScanMatchOutcome::prior);
  CHECK(s.motion.delta_d == doctest::Approx(0.8).epsilon(0.02));
}

TEST_CASE("odometer/scan odometry: a jump in speed beyond the gate is held, then re-initialised") {
  ScanOdometryOptions o = wide_options();
  o.reinit_after = 2;
  ScanOdometry so(o);
  double x = -8.0;
  std::vector<float> prev = yard_at(x);
  for (int i = 0; i < 3; ++i) {  // 0.3 m per pair
    x += 0.3;
    const std::vector<float> curr = yard_at(x);
    so.step(prev, curr, 0.1);
    prev = curr;
  }
  // Then 1.3 m per pair: 10 m/s more in 0.1 s, beyond 1 g. The first such pair is rejected (the
  // prior's 0.3 m is integrated); the second re-initialises to 1.3 m; the third is matched.
  std::vector<ScanMatchOutcome> outcomes;
  std::vector<double> distances;
  for (int i = 0; i < 3; ++i) {
    x += 1.3;
    const std::vector<float> curr = yard_at(x);
    const ScanOdometryStep s = so.step(prev, curr, 0.1);
    outcomes.push_back(s.outcome);
    distances.push_back(s.motion.delta_d);
    prev = curr;
  }
  CHECK(outcomes[0] == ScanMatchOutcome::prior);
  CHECK(distances[0] == doctest::Approx(0.3).epsilon(0.05));
  CHECK(outcomes[1] == ScanMatchOutcome::reinitialised);
  CHECK(distances[1] == doctest::Approx(1.3).epsilon(0.02));
  CHECK(outcomes[2] == ScanMatchOutcome::matched);
  CHECK(distances[2] == doctest::Approx(1.3).epsilon(0.02));
}

TEST_CASE("odometer/scan odometry: a bad dt integrates nothing; reset forgets the velocity") {
  ScanOdometry so(wide_options());
  const std::vector<float> a = yard_at(-5.0), b = yard_at(-4.2);
  for (double dt : {0.0, -0.1, std::nan("")}) {
    const ScanOdometryStep s = so.step(a, b, dt);
    CHECK(s.outcome == ScanMatchOutcome::prior);
    CHECK(s.motion.delta_d == 0.0);
  }
  so.step(a, b, 0.1);
  so.reset();
  CHECK(so.step(a, b, 0.1).outcome == ScanMatchOutcome::reinitialised);
}
