// The obstacle scan (odometer/obstacle_scan.hpp) on synthetic Velodyne scans: a tilted road seen by
// many rings, a wall, a guard rail on posts. The road plane is recovered, no road return reaches the
// bins, every obstacle does at its nearest range, and a scan with too little road keeps the flat one.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "fusion/odometer/laser_scan.hpp"
#include "fusion/odometer/obstacle_scan.hpp"

using namespace fusion;

namespace {

constexpr double kPi = 3.14159265358979323846;

std::size_t bin_of(double x, double y) {
  double az = std::atan2(y, x) * 180.0 / kPi / kLaserBinWidthDeg;
  if (az < 0) az += 3600.0;
  return static_cast<std::size_t>(std::lround(az));
}

void add(std::vector<float>& p, double x, double y, double z) {
  p.insert(p.end(), {float(x), float(y), float(z), 0.2f});
}

// Road z = a x + b y + c, 1.73 m under the sensor, sampled like rings hitting it (ranges 3-40 m, all
// azimuths) with ±1 cm of deterministic ripple.
std::vector<float> road(double a, double b, double c) {
  std::vector<float> p;
  for (double r = 3.0; r <= 40.0; r += 1.3)
    for (int k = 0; k < 720; ++k) {
      const double az = k * 0.5 * kPi / 180.0, x = r * std::cos(az), y = r * std::sin(az);
      add(p, x, y, a * x + b * y + c + 0.01 * std::sin(7.0 * k + r));
    }
  return p;
}

}  // namespace

TEST_CASE("odometer/obstacle scan keeps what stands on a tilted road and drops the road") {
  const double a = 0.03, b = -0.01, c = -1.73;  // a 3 % climb ahead, a 1 % roll
  std::vector<float> p = road(a, b, c);
  // A wall 12 m ahead, 20 m wide, from the road to 4 m above it.
  for (double y = -10; y <= 10; y += 0.1)
    for (double h = 0.0; h <= 4.0; h += 0.5) add(p, 12.0, y, a * 12.0 + b * y + c + h);
  // A guard rail 7.4 m to the left, 0.45-0.78 m above the road, from 0 to 30 m behind, and a post
  // every 4 m below it (0-0.45 m): only the rail and the posts' tops stand above 0.3 m.
  for (double x = -30; x <= 0; x += 0.2)
    for (double h : {0.45, 0.6, 0.78}) add(p, x, 7.4, a * x + b * 7.4 + c + h);
  for (double x = -28; x <= 0; x += 4.0)
    for (double h : {0.1, 0.35}) add(p, x, 7.0, a * x + b * 7.0 + c + h);
  add(p, std::numeric_limits<double>::quiet_NaN(), 1.0, 0.0);  // skipped, not a crash

  std::vector<float> out(kLaserBins, -1.0f);
  const ObstacleScanStats st = obstacle_scan(p, out);
  REQUIRE(st.road_fitted);
  CHECK(st.road[0] == doctest::Approx(a).epsilon(0.05));
  CHECK(st.road[1] == doctest::Approx(b).epsilon(0.1));
  CHECK(st.road[2] == doctest::Approx(c).epsilon(0.01));
  CHECK(st.points_read == p.size() / 4 - 1);
  // Ahead: the wall at 12 m (the road under it is dropped).
  CHECK(out[bin_of(12.0, 0.3)] == doctest::Approx(std::hypot(12.0, 0.3)).epsilon(1e-3));
  CHECK(out[bin_of(12.0, 5.0)] == doctest::Approx(std::hypot(12.0, 5.0)).epsilon(2e-3));
  // To the right and behind: road only, so nothing.
  CHECK(out[bin_of(0.0, -10.0)] == 0.0f);
  CHECK(out[bin_of(-20.0, -5.0)] == 0.0f);
  // The rail behind on the left, and a post's top in front of it (the nearer range wins).
  CHECK(out[bin_of(-15.0, 7.4)] == doctest::Approx(std::hypot(15.0, 7.4)).epsilon(2e-3));
  CHECK(out[bin_of(-12.0, 7.0)] == doctest::Approx(std::hypot(12.0, 7.0)).epsilon(2e-3));
  std::size_t filled = 0;
  for (float v : out) filled += v > 0.0f;
  CHECK(st.bins_filled == filled);
  // Without the plane fit (a flat road 1.73 m down), the climb's far end would stand above 0.3 m.
  std::size_t road_only = 0;
  for (std::size_t i = 0; i + 4 <= p.size(); i += 4) road_only += std::fabs(p[i + 2] - (a * p[i] + b * p[i + 1] + c)) < 0.05;
  CHECK(road_only > 20000);
}

TEST_CASE("odometer/obstacle scan keeps the flat road when there is too little road to fit") {
  std::vector<float> p;
  for (double y = -10; y <= 10; y += 0.1) add(p, 12.0, y, -1.0);  // a rail 0.73 m up, nothing else
  std::vector<float> out(kLaserBins);
  const ObstacleScanStats st = obstacle_scan(p, out);
  CHECK_FALSE(st.road_fitted);
  CHECK(st.road[2] == -1.73);
  CHECK(out[bin_of(12.0, 0.3)] == doctest::Approx(std::hypot(12.0, 0.3)).epsilon(1e-3));
  std::vector<float> empty_out(kLaserBins, 5.0f);
  CHECK(obstacle_scan({}, empty_out).bins_filled == 0);
  CHECK(empty_out[0] == 0.0f);
  std::vector<float> wrong(10);
  CHECK_THROWS_AS(obstacle_scan(p, wrong), std::invalid_argument);
}
