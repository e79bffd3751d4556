// x = H^-1 b for a symmetric positive-definite 3x3 H (row-major), by LDLT without pivoting; false
// when a pivot is not positive (ICP: a degenerate geometry, a corridor leaves the motion along it
// unobservable; the obstacle scan's road fit: too few or collinear road points). Internal to
// fusion_odometer (icp_2d.cpp, obstacle_scan.cpp).
#pragma once

#include <cmath>

namespace fusion::detail {

inline bool solve_symmetric3(const double (&h)[9], const double (&b)[3], double (&x)[3]) {
  const double d0 = h[0];
  if (!(d0 > 0.0)) return false;
  const double l10 = h[3] / d0, l20 = h[6] / d0;
  const double d1 = h[4] - l10 * l10 * d0;
  if (!(d1 > 0.0)) return false;
  const double l21 = (h[7] - l20 * l10 * d0) / d1;
  const double d2 = h[8] - l20 * l20 * d0 - l21 * l21 * d1;
  if (!(d2 > 0.0)) return false;
  // L y = b, D z = y, L^T x = z
  const double y0 = b[0], y1 = b[1] - l10 * y0, y2 = b[2] - l20 * y0 - l21 * y1;
  x[2] = y2 / d2;
  x[1] = y1 / d1 - l21 * x[2];
  x[0] = y0 / d0 - l10 * x[1] - l20 * x[2];
  return std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2]);
}

}  // namespace fusion::detail
