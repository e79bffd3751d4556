// Pose algebra (see pose.hpp), in double precision.
#include "fusion/odometer/pose.hpp"

#include <algorithm>
#include <cmath>

namespace fusion {

Pose compose(const Pose& a, const Pose& b) {
  Pose c;
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j)
      c.m[i * 4 + j] = a.r(i, 0) * b.r(0, j) + a.r(i, 1) * b.r(1, j) + a.r(i, 2) * b.r(2, j);
    c.m[i * 4 + 3] = a.r(i, 0) * b.t(0) + a.r(i, 1) * b.t(1) + a.r(i, 2) * b.t(2) + a.t(i);
  }
  return c;
}

Pose inverse(const Pose& a) {
  Pose c;
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) c.m[i * 4 + j] = a.r(j, i);
    c.m[i * 4 + 3] = -(a.r(0, i) * a.t(0) + a.r(1, i) * a.t(1) + a.r(2, i) * a.t(2));
  }
  return c;
}

Pose relative(const Pose& prev, const Pose& curr) { return compose(inverse(prev), curr); }

Pose planar_pose(double theta, double x, double y, double z) {
  const double c = std::cos(theta), s = std::sin(theta);
  Pose p;
  p.m = {c, 0, s, x, 0, 1, 0, y, -s, 0, c, z};
  return p;
}

double orthonormality_error(const Pose& p) {
  for (double v : p.m)
    if (!std::isfinite(v)) return INFINITY;
  double worst = 0.0;
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j) {
      const double dot = p.r(i, 0) * p.r(j, 0) + p.r(i, 1) * p.r(j, 1) + p.r(i, 2) * p.r(j, 2);
      worst = std::max(worst, std::fabs(dot - (i == j ? 1.0 : 0.0)));
    }
  return worst;
}

}  // namespace fusion
