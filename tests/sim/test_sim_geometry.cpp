// Simulator geometry: rays against known primitives and the ground return their analytic
// distances, the grid walk (with its block skipping) agrees with a brute-force trace on a generated
// world, the ground follows the trajectory, and the vehicle never drives through an object.
#include <doctest/doctest.h>

#include <cmath>

#include "fusion/sim/random.hpp"
#include "fusion/sim/trajectory.hpp"
#include "fusion/sim/world.hpp"

using namespace fusion::sim;

namespace {

Ray ray(double ox, double oy, double oz, double dx, double dy, double dz) {
  return Ray{Eigen::Vector3d(ox, oy, oz), Eigen::Vector3d(dx, dy, dz).normalized()};
}

}  // namespace

TEST_CASE("sim: a ray to a known box, cylinder, ellipsoid or the ground returns its distance") {
  World w = World::flat(60.0, 0.0);
  const std::uint32_t st = w.add_style(Style{});
  w.add_box(10.0, 0.0, 0.0, 1.0, 2.0, 0.0, 3.0, st);                  // faces at x = 9 and 11
  w.add_box(0.0, 20.0, 3.14159265358979 / 6, 1.0, 1.0, 0.0, 3.0, st);  // rotated 30°
  w.add_cylinder(-15.0, 0.0, 0.5, 0.0, 6.0, st);
  w.add_ellipsoid(0.0, -20.0, 5.0, 2.0, 3.0, st);
  w.build_index();

  Hit h;
  REQUIRE(w.trace(ray(0, 0, 1, 1, 0, 0), 100, h));
  CHECK(h.prim == 0);
  CHECK(h.t == doctest::Approx(9.0).epsilon(1e-12));
  CHECK(h.n.x() == doctest::Approx(-1.0));
  CHECK(h.face == 0);

  // The rotated box, approached along its own x axis: its +x face is 1 m from the centre.
  const double a = 3.14159265358979 / 6;
  REQUIRE(w.trace(ray(10 * std::cos(a), 20 + 10 * std::sin(a), 1, -std::cos(a), -std::sin(a), 0), 100, h));
  CHECK(h.prim == 1);
  CHECK(h.t == doctest::Approx(9.0).epsilon(1e-9));
  CHECK(h.face == 1);

  REQUIRE(w.trace(ray(0, 0, 2, -1, 0, 0), 100, h));  // cylinder side: 15 - 0.5
  CHECK(h.prim == 2);
  CHECK(h.t == doctest::Approx(14.5).epsilon(1e-12));
  REQUIRE(w.trace(ray(-15, 0.2, 10, 0, 0, -1), 100, h));  // cylinder top cap from above
  CHECK(h.prim == 2);
  CHECK(h.t == doctest::Approx(4.0).epsilon(1e-12));
  CHECK(h.n.z() == doctest::Approx(1.0));

  REQUIRE(w.trace(ray(0, 0, 5, 0, -1, 0), 100, h));  // ellipsoid at its equator: 20 - 2
  CHECK(h.prim == 3);
  CHECK(h.t == doctest::Approx(18.0).epsilon(1e-12));
  REQUIRE(w.trace(ray(0, -20, 20, 0, 0, -1), 100, h));  // its top: 20 - (5 + 3)
  CHECK(h.t == doctest::Approx(12.0).epsilon(1e-12));

  REQUIRE(w.trace(ray(30, 30, 2, 1, 0, -1), 100, h));  // the ground at 45°
  CHECK(h.prim == kGroundHit);
  CHECK(h.t == doctest::Approx(2.0 * std::sqrt(2.0)).epsilon(1e-12));
  CHECK(h.n.z() == doctest::Approx(1.0));

  CHECK_FALSE(w.trace(ray(0, 0, 1, 0, 0, 1), 100, h));  // straight up: sky
  CHECK_FALSE(w.trace(ray(0, 0, 1, 1, 0, 0), 8.5, h));  // the box lies beyond t_max
  CHECK(w.occluded(ray(0, 0, 1, 1, 0, 0), 100));
  CHECK_FALSE(w.occluded(ray(30, 30, 2, 1, 0, -1), 100));  // shadow rays ignore the ground

  // From inside a big cylinder, the ray meets its inner wall.
  World inside = World::flat(60.0, 0.0);
  inside.add_cylinder(0, 0, 30.0, 0.0, 40.0, inside.add_style(Style{}));
  inside.build_index();
  REQUIRE(inside.trace(ray(0, 0, 2, 0.6, 0.8, 0), 100, h));
  CHECK(h.t == doctest::Approx(30.0).epsilon(1e-12));
}

TEST_CASE("sim: the grid trace agrees with a brute-force trace on a generated world") {
  const Trajectory traj = procedural_trajectory(400, 5);
  const World w = World::around(traj, 5);
  REQUIRE(w.primitives().size() > 100);
  Rng rng(99);
  int hits = 0, sky = 0, ground = 0;
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d o = traj.world_pose_at(rng.uniform(0, double(traj.size() - 1))).translation() +
                              Eigen::Vector3d(rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-0.5, 3.0));
    const double az = rng.uniform(-3.14159, 3.14159), el = rng.uniform(-0.4, 0.5);
    const Ray r{o, Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el))};
    Hit a, b;
    const bool ha = w.trace(r, 150.0, a), hb = w.trace_reference(r, 150.0, b);
    REQUIRE(ha == hb);
    if (!ha) {
      ++sky;
      continue;
    }
    ++hits;
    ground += a.prim == kGroundHit;
    CHECK(a.t == doctest::Approx(b.t).epsilon(1e-9));
    CHECK(a.prim == b.prim);
    CHECK((a.n - b.n).norm() < 1e-6);
    CHECK(w.occluded(r, 150.0) == (b.prim >= 0 || [&] {
            Hit c;
            return w.trace_reference(r, 150.0, c, false);
          }()));
  }
  CHECK(hits > 100);
  CHECK(sky > 10);
  CHECK(ground > 20);
}

TEST_CASE("sim: the ground lies 1.65 m under the camera and the vehicle never drives through an object") {
  const Trajectory traj = procedural_trajectory(600, 8);
  const World w = World::around(traj, 8);
  for (std::size_t i = 0; i < traj.size(); i += 5) {
    const Eigen::Isometry3d T = traj.world_pose_at(double(i));
    const Eigen::Vector3d c = T.translation();
    CHECK(std::abs(w.ground_height(c.x(), c.y()) - (c.z() - kCameraHeight)) < 0.05);
    // Horizontal rays from the vehicle's body (0.4 .. 1.6 m up) meet nothing within 0.9 m.
    const Eigen::Vector3d fwd = T.linear() * Eigen::Vector3d::UnitZ();
    const double heading = std::atan2(fwd.y(), fwd.x());
    for (double up : {-1.2, -0.4, 0.0})
      for (int k = 0; k < 8; ++k) {
        const double az = heading + k * 3.14159265358979 / 4;
        Hit h;
        const Ray r{c + Eigen::Vector3d(0, 0, up), Eigen::Vector3d(std::cos(az), std::sin(az), 0)};
        if (w.trace(r, 0.9, h, false)) FAIL_CHECK("frame " << i << ": object " << h.prim << " at " << h.t << " m from the vehicle");
      }
  }
}
