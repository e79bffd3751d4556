// Point-to-line ICP between two binned scans (see icp_2d.hpp). Neighbours are found on a uniform
// grid of the previous scan's points (cells of max_correspondence_m, kept in an open-addressing
// table), so each iteration is linear in the number of points; the 3x3 normal equations are solved
// by LDLT. No allocation after construction.
#include "fusion/odometer/icp_2d.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "solve_symmetric3.hpp"

namespace fusion {
namespace {

std::int64_t cell_key(std::int64_t cx, std::int64_t cy) { return (cx << 32) ^ (cy & 0xffffffffLL); }

std::int64_t cell_of(double v, double cell) { return std::llround(std::floor(v / cell)); }

std::size_t slot_of(std::int64_t key, std::size_t mask) {
  return static_cast<std::size_t>((static_cast<std::uint64_t>(key) * 0x9E3779B97F4A7C15ull) >> 20) & mask;
}

}  // namespace

double IcpResult::variance_d() const {
  const double len = std::hypot(tx, ty);
  const double a = covariance[0], b = covariance[1], d = covariance[4];
  if (len < 1e-3) return 0.5 * (a + d) + std::sqrt(0.25 * (a - d) * (a - d) + b * b);  // larger eigenvalue
  const double ux = tx / len, uy = ty / len;
  return ux * ux * a + 2.0 * ux * uy * b + uy * uy * d;
}

Icp2d::Icp2d(const IcpOptions& options, std::size_t capacity) : options_(options), capacity_(capacity) {
  constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
  cos_.resize(capacity);
  sin_.resize(capacity);
  sweep_time_.resize(capacity);
  for (std::size_t b = 0; b < capacity; ++b) {
    const double deg = double(b) * kLaserBinWidthDeg;
    const double a = deg * kDegToRad;
    cos_[b] = std::cos(a);
    sin_[b] = std::sin(a);
    sweep_time_[b] = -(deg <= 180.0 ? deg : deg - 360.0) / 360.0;
  }
  for (Points* p : {&prev_, &curr_}) {
    p->x.resize(capacity);
    p->y.resize(capacity);
    p->bin.resize(capacity);
  }
  std::size_t slots = 16;
  while (slots < 2 * capacity) slots *= 2;
  slot_mask_ = slots - 1;
  slot_key_.resize(slots);
  slot_head_.resize(slots);
  slot_tail_.resize(slots);
  slot_generation_.assign(slots, 0);
  next_.resize(capacity);
}

std::size_t Icp2d::memory_bytes() const {
  return 2 * capacity_ * (2 * sizeof(double) + sizeof(std::uint32_t)) + 3 * capacity_ * sizeof(double) + next_.size() * sizeof(std::uint32_t) +
         slot_key_.size() * (sizeof(std::int64_t) + 3 * sizeof(std::uint32_t));
}

void Icp2d::to_points(std::span<const float> ranges, double tx, double ty, double phi, Points& out) const {
  out.size = 0;
  const bool deskew = options_.deskew && std::isfinite(tx) && std::isfinite(ty) && std::isfinite(phi);
  for (std::size_t b = 0; b < ranges.size(); ++b) {
    const double r = ranges[b];
    if (!(r >= options_.min_range_m && r <= options_.max_range_m)) continue;
    double x = r * cos_[b], y = r * sin_[b];
    if (deskew) {  // p <- R(tau phi) p + tau t
      const double tau = sweep_time_[b];
      const double c = std::cos(tau * phi), s = std::sin(tau * phi);
      const double rx = c * x - s * y, ry = s * x + c * y;
      x = rx + tau * tx;
      y = ry + tau * ty;
    }
    out.x[out.size] = x;
    out.y[out.size] = y;
    out.bin[out.size] = static_cast<std::uint32_t>(b);
    ++out.size;
  }
}

void Icp2d::build_grid() {
  if (++generation_ == 0) {  // wrapped: every slot's generation is stale again
    std::fill(slot_generation_.begin(), slot_generation_.end(), 0u);
    generation_ = 1;
  }
  const double cell = options_.max_correspondence_m;
  for (std::size_t i = 0; i < prev_.size; ++i) {
    const std::int64_t key = cell_key(cell_of(prev_.x[i], cell), cell_of(prev_.y[i], cell));
    std::size_t s = slot_of(key, slot_mask_);
    while (slot_generation_[s] == generation_ && slot_key_[s] != key) s = (s + 1) & slot_mask_;
    next_[i] = kNone;
    if (slot_generation_[s] != generation_) {
      slot_generation_[s] = generation_;
      slot_key_[s] = key;
      slot_head_[s] = slot_tail_[s] = static_cast<std::uint32_t>(i);
    } else {
      next_[slot_tail_[s]] = static_cast<std::uint32_t>(i);
      slot_tail_[s] = static_cast<std::uint32_t>(i);
    }
  }
}

std::uint32_t Icp2d::cell_head(std::int64_t key) const {
  for (std::size_t s = slot_of(key, slot_mask_); slot_generation_[s] == generation_; s = (s + 1) & slot_mask_)
    if (slot_key_[s] == key) return slot_head_[s];
  return kNone;
}

IcpResult Icp2d::match(std::span<const float> prev, std::span<const float> curr, const IcpResult& guess,
                        double sweep_share) {
  if (prev.size() > capacity_ || curr.size() > capacity_)
    throw std::invalid_argument("ICP: expected scans of at most " + std::to_string(capacity_) + " bins, found " +
                                std::to_string(prev.size()) + " and " + std::to_string(curr.size()));
  const double share = std::isfinite(sweep_share) && sweep_share > 0.0 ? sweep_share : 0.0;
  to_points(prev, share * guess.tx, share * guess.ty, share * guess.phi, prev_);
  to_points(curr, share * guess.tx, share * guess.ty, share * guess.phi, curr_);
  IcpResult res = guess;
  res.ok = false;
  res.iterations = 0;
  if (prev_.size < 10 || curr_.size < 10) return res;
  build_grid();
  const double cell = options_.max_correspondence_m;

  double tx = guess.tx, ty = guess.ty, phi = guess.phi;
  double h_used[9] = {}, rms_used = 0.0;  // of the last step taken, for the covariance
  for (int it = 0; it < options_.max_iterations; ++it) {
    const double c = std::cos(phi), s = std::sin(phi);
    double h[9] = {}, g[3] = {};
    std::size_t pairs = 0;
    double sq = 0.0;
    for (std::size_t k = 0; k < curr_.size; ++k) {
      const double rx = c * curr_.x[k] - s * curr_.y[k], ry = s * curr_.x[k] + c * curr_.y[k];  // R pc
      const double px = rx + tx, py = ry + ty;
      const std::int64_t cx = cell_of(px, cell), cy = cell_of(py, cell);
      std::size_t best = kNone;
      double best_d2 = cell * cell;
      for (std::int64_t dx = -1; dx <= 1; ++dx)
        for (std::int64_t dy = -1; dy <= 1; ++dy)
          for (std::uint32_t j = cell_head(cell_key(cx + dx, cy + dy)); j != kNone; j = next_[j]) {
            const double ex = prev_.x[j] - px, ey = prev_.y[j] - py;
            const double d2 = ex * ex + ey * ey;
            if (d2 < best_d2) {
              best_d2 = d2;
              best = j;
            }
          }
      if (best == kNone) continue;
      // The line through the nearest point and its neighbour along the scan (the closer one).
      std::size_t other = kNone;
      double other_d2 = 4.0 * cell * cell;
      for (std::size_t j : {best - 1, best + 1}) {  // best - 1 wraps past the end for best = 0
        if (j >= prev_.size || (j < best ? prev_.bin[best] - prev_.bin[j] : prev_.bin[j] - prev_.bin[best]) > 20) continue;
        const double ex = prev_.x[j] - prev_.x[best], ey = prev_.y[j] - prev_.y[best];
        const double d2 = ex * ex + ey * ey;
        if (d2 > 1e-12 && d2 < other_d2) {
          other_d2 = d2;
          other = j;
        }
      }
      if (other == kNone) continue;
      const double len = std::sqrt(other_d2);
      const double dirx = (prev_.x[other] - prev_.x[best]) / len, diry = (prev_.y[other] - prev_.y[best]) / len;
      const double nx = -diry, ny = dirx;
      const double e = nx * (px - prev_.x[best]) + ny * (py - prev_.y[best]);
      // d p / d phi = R' pc = (-(R pc).y, (R pc).x)
      const double j3[3] = {nx, ny, nx * -ry + ny * rx};
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) h[3 * a + b] += j3[a] * j3[b];
        g[a] += j3[a] * e;
      }
      sq += e * e;
      ++pairs;
    }
    res.iterations = it + 1;
    res.correspondences = pairs;
    res.rms_m = pairs ? std::sqrt(sq / double(pairs)) : 0.0;
    if (pairs < 10) break;
    double step[3];
    if (!detail::solve_symmetric3(h, {-g[0], -g[1], -g[2]}, step)) break;
    std::copy(std::begin(h), std::end(h), std::begin(h_used));
    rms_used = res.rms_m;
    tx += step[0];
    ty += step[1];
    phi += step[2];
    res.ok = true;
    if (std::sqrt(step[0] * step[0] + step[1] * step[1] + step[2] * step[2]) < options_.convergence) break;
  }
  res.tx = tx;
  res.ty = ty;
  res.phi = phi;
  res.motion = PlanarMotion{std::hypot(tx, ty), -phi};
  for (double& v : res.covariance) v = 0.0;
  if (res.ok) {  // rms² H⁻¹ of the last step taken, column by column (that H was positive definite)
    const double r2 = rms_used * rms_used;
    for (int col = 0; col < 3; ++col) {
      double x[3] = {};
      detail::solve_symmetric3(h_used, {col == 0 ? 1.0 : 0.0, col == 1 ? 1.0 : 0.0, col == 2 ? 1.0 : 0.0}, x);
      for (int row = 0; row < 3; ++row) res.covariance[3 * row + col] = r2 * x[row];
    }
  }
  return res;
}

}  // namespace fusion
