// The ICP baseline on scans ray-cast in a 2D world (a walled yard with boxes) from two poses with
// a known motion: it must recover the motion, and report failure on empty scans.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <vector>

#include "fusion/data/icp_2d.hpp"
#include "fusion/odometer/laser_scan.hpp"

using namespace fusion;

namespace {

struct Segment {
  double x0, y0, x1, y1;
};

std::vector<Segment> yard() {
  std::vector<Segment> w = {{-15, -10, 25, -10}, {25, -10, 25, 12}, {25, 12, -15, 12}, {-15, 12, -15, -10}};
  for (auto [cx, cy, h] : std::vector<std::array<double, 3>>{{5, 4, 0.8}, {12, -5, 1.2}, {-6, -4, 0.6}, {18, 6, 1.0}}) {
    w.push_back({cx - h, cy - h, cx + h, cy - h});
    w.push_back({cx + h, cy - h, cx + h, cy + h});
    w.push_back({cx + h, cy + h, cx - h, cy + h});
    w.push_back({cx - h, cy + h, cx - h, cy - h});
  }
  return w;
}

// Ranges [3601] seen from (x, y, heading phi), bins of 0.1° as the pre-processing makes them.
std::vector<float> cast(const std::vector<Segment>& world, double x, double y, double phi) {
  std::vector<float> r(kLaserBins, 0.0f);
  for (std::size_t b = 0; b < kLaserBins; ++b) {
    const double a = phi + double(b) * 0.1 * M_PI / 180.0;
    const double dx = std::cos(a), dy = std::sin(a);
    double best = 1e9;
    for (const Segment& s : world) {
      const double ex = s.x1 - s.x0, ey = s.y1 - s.y0;
      const double den = dx * ey - dy * ex;
      if (std::fabs(den) < 1e-12) continue;
      const double t = ((s.x0 - x) * ey - (s.y0 - y) * ex) / den;
      const double u = ((s.x0 - x) * dy - (s.y0 - y) * dx) / den;
      if (t > 0 && u >= 0 && u <= 1) best = std::min(best, t);
    }
    if (best < 80) r[b] = float(best);
  }
  return r;
}

}  // namespace

TEST_CASE("data/icp_2d recovers a known planar motion") {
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

TEST_CASE("data/icp_2d refuses scans with too few points") {
  const std::vector<float> empty(kLaserBins, 0.0f);
  Icp2d icp;
  CHECK_FALSE(icp.match(empty, empty).ok);
}
