// The world's spatial index and ray casting (include/fusion/sim/world.hpp): grid set-up, primitive
// and road-segment lists per cell, ray-primitive tests, the 2D DDA walk, the height-field ground,
// and the road queries used by the ground texture and by object placement.
#include "fusion/sim/world.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "fusion/sim/random.hpp"

namespace fusion::sim {
namespace {

constexpr double kEps = 1e-7;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Lateral profiles, offsets from the reference line (positive left). The car drives at 0, in the
// right-hand lane; see docs/sim.md for the drawing.
const RoadProfile kProfiles[5] = {
    // urban: two 3.25 m lanes, parking lanes both sides, curbs, 3 m sidewalks
    {{{-3.825, 7.075}, {0, 0}}, -1.625, 4.875, -6.825, 10.075, -6.9, 10.15, Surface::sidewalk, true,
     {-2.725, 5.975},
     {{1.625, 0.06, 3.0, 6.0}, {-1.625, 0.06, 0, 0}, {4.875, 0.06, 0, 0}}, 3, {kNaN, kNaN}},
    // suburban: two 3 m lanes, curbs, 2 m sidewalks
    {{{-1.8, 4.8}, {0, 0}}, -1.5, 4.5, -3.8, 6.8, -3.9, 6.9, Surface::sidewalk, true, {kNaN, kNaN},
     {{1.5, 0.06, 3.0, 6.0}, {-1.45, 0.05, 0, 0}, {4.45, 0.05, 0, 0}}, 3, {kNaN, kNaN}},
    // rural: two 3 m lanes, gravel shoulders, no curbs
    {{{-1.75, 4.75}, {0, 0}}, -1.5, 4.5, -2.5, 5.5, -2.6, 5.6, Surface::gravel, false, {kNaN, kNaN},
     {{1.5, 0.06, 6.0, 12.0}, {-1.5, 0.06, 0, 0}, {4.5, 0.06, 0, 0}}, 3, {kNaN, kNaN}},
    // highway: three 3.75 m lanes each way (car in the middle one), shoulder, grass median with a
    // guard rail, opposite carriageway
    {{{-8.1, 6.2}, {8.6, 22.9}}, -8.1, 22.9, -9.5, 24.3, -9.6, 24.4, Surface::gravel, false, {kNaN, kNaN},
     {{-5.625, 0.15, 0, 0},
      {-1.875, 0.075, 6.0, 12.0},
      {1.875, 0.075, 6.0, 12.0},
      {5.625, 0.075, 0, 0},
      {9.175, 0.075, 0, 0},
      {12.925, 0.075, 6.0, 12.0},
      {16.675, 0.075, 6.0, 12.0},
      {20.425, 0.15, 0, 0}},
     8, {-8.8, 7.4}},
    // side street: two 3 m lanes centred on its line, curbs, 2.5 m sidewalks
    {{{-3.0, 3.0}, {0, 0}}, -3.0, 3.0, -5.5, 5.5, -5.6, 5.6, Surface::sidewalk, true, {kNaN, kNaN},
     {{0.0, 0.06, 3.0, 6.0}}, 1, {kNaN, kNaN}},
};

// Ray against an oriented box; returns t (or kInf) and the face.
inline double hit_box(const Primitive& p, const Ray& r, int& face) {
  const double px = r.o.x() - p.cx, py = r.o.y() - p.cy;
  const double ox = p.cos_yaw * px + p.sin_yaw * py, oy = -p.sin_yaw * px + p.cos_yaw * py;
  const double dx = p.cos_yaw * r.d.x() + p.sin_yaw * r.d.y(), dy = -p.sin_yaw * r.d.x() + p.cos_yaw * r.d.y();
  const double oz = r.o.z() - 0.5 * (p.z0 + p.z1), dz = r.d.z(), hz = 0.5 * (p.z1 - p.z0);
  double t_near = -kInf, t_far = kInf;
  int f_near = 0, f_far = 0;
  const double o[3] = {ox, oy, oz}, d[3] = {dx, dy, dz}, h[3] = {p.hx, p.hy, hz};
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (std::abs(o[a]) > h[a]) return kInf;
      continue;
    }
    const double inv = 1.0 / d[a];
    double t1 = (-h[a] - o[a]) * inv, t2 = (h[a] - o[a]) * inv;
    int f1 = 2 * a, f2 = 2 * a + 1;  // entering through the -side when d > 0
    if (t1 > t2) {
      std::swap(t1, t2);
      std::swap(f1, f2);
    }
    if (t1 > t_near) t_near = t1, f_near = f1;
    if (t2 < t_far) t_far = t2, f_far = f2;
    if (t_near > t_far) return kInf;
  }
  if (t_far <= kEps) return kInf;
  if (t_near > kEps) {
    face = f_near;
    return t_near;
  }
  face = f_far;
  return t_far;
}

inline double hit_cylinder(const Primitive& p, const Ray& r, int& face) {
  const double ox = r.o.x() - p.cx, oy = r.o.y() - p.cy;
  const double a = r.d.x() * r.d.x() + r.d.y() * r.d.y();
  const double b = ox * r.d.x() + oy * r.d.y();
  const double c = ox * ox + oy * oy - p.hx * p.hx;
  double best = kInf;
  if (a > 1e-14) {
    const double disc = b * b - a * c;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      const double ts[2] = {(-b - sq) / a, (-b + sq) / a};
      for (double t : ts) {
        if (t <= kEps) continue;
        const double z = r.o.z() + r.d.z() * t;
        if (z >= p.z0 && z <= p.z1) {
          best = t;
          face = 0;
          break;
        }
      }
    }
  }
  if (std::abs(r.d.z()) > 1e-14) {
    const double t = (p.z1 - r.o.z()) / r.d.z();
    if (t > kEps && t < best) {
      const double x = ox + r.d.x() * t, y = oy + r.d.y() * t;
      if (x * x + y * y <= p.hx * p.hx) {
        best = t;
        face = 5;
      }
    }
  }
  return best;
}

inline double hit_ellipsoid(const Primitive& p, const Ray& r) {
  const double zc = 0.5 * (p.z0 + p.z1), k = p.hx / (0.5 * (p.z1 - p.z0));
  const double ox = r.o.x() - p.cx, oy = r.o.y() - p.cy, oz = (r.o.z() - zc) * k;
  const double dx = r.d.x(), dy = r.d.y(), dz = r.d.z() * k;
  const double a = dx * dx + dy * dy + dz * dz, b = ox * dx + oy * dy + oz * dz;
  const double c = ox * ox + oy * oy + oz * oz - p.hx * p.hx;
  const double disc = b * b - a * c;
  if (disc < 0.0) return kInf;
  const double sq = std::sqrt(disc);
  double t = (-b - sq) / a;
  if (t <= kEps) t = (-b + sq) / a;
  return t > kEps ? t : kInf;
}

inline double hit_primitive(const Primitive& p, const Ray& r, int& face) {
  switch (p.shape) {
    case Shape::box: return hit_box(p, r, face);
    case Shape::cylinder: return hit_cylinder(p, r, face);
    case Shape::ellipsoid: face = 0; return hit_ellipsoid(p, r);
  }
  return kInf;
}

Eigen::Vector3d primitive_normal(const Primitive& p, int face, const Eigen::Vector3d& x) {
  switch (p.shape) {
    case Shape::box: {
      const double sign = (face & 1) ? 1.0 : -1.0;
      if (face >= 4) return Eigen::Vector3d(0, 0, sign);
      if (face < 2) return Eigen::Vector3d(sign * p.cos_yaw, sign * p.sin_yaw, 0);
      return Eigen::Vector3d(-sign * p.sin_yaw, sign * p.cos_yaw, 0);
    }
    case Shape::cylinder: {
      if (face == 5) return Eigen::Vector3d::UnitZ();
      return Eigen::Vector3d(x.x() - p.cx, x.y() - p.cy, 0).normalized();
    }
    case Shape::ellipsoid: {
      const double zc = 0.5 * (p.z0 + p.z1), k = p.hx / (0.5 * (p.z1 - p.z0));
      return Eigen::Vector3d(x.x() - p.cx, x.y() - p.cy, (x.z() - zc) * k * k).normalized();
    }
  }
  return Eigen::Vector3d::UnitZ();
}

// xy bounding box of a primitive.
void primitive_bounds(const Primitive& p, double& x0, double& y0, double& x1, double& y1) {
  double ex = p.hx, ey = p.hx;
  if (p.shape == Shape::box) {
    ex = std::abs(p.cos_yaw) * p.hx + std::abs(p.sin_yaw) * p.hy;
    ey = std::abs(p.sin_yaw) * p.hx + std::abs(p.cos_yaw) * p.hy;
  }
  x0 = p.cx - ex, x1 = p.cx + ex, y0 = p.cy - ey, y1 = p.cy + ey;
}

// Coverage (0..1) of a band |x - c| <= hw filtered by a box of width w.
inline double band_coverage(double x, double c, double hw, double w) {
  w = std::max(w, 1e-4);
  const double lo = std::clamp((x - (c - hw)) / w + 0.5, 0.0, 1.0);
  const double hi = std::clamp(((c + hw) - x) / w + 0.5, 0.0, 1.0);
  return std::max(0.0, lo + hi - 1.0);
}

// Coverage of the dashes of a dashed line at arc length s (period dash + gap), filtered by w.
inline double dash_coverage(double s, double dash, double gap, double w) {
  const double period = dash + gap;
  if (w > 0.5 * period) return dash / period;
  const double u = s - std::floor(s / period) * period;  // 0..period, dash on [0, dash)
  return std::max(band_coverage(u, 0.5 * dash, 0.5 * dash, w), band_coverage(u - period, 0.5 * dash, 0.5 * dash, w));
}

struct SegmentFrame {
  double s_along, l;
};
inline SegmentFrame segment_frame(const RoadSegment& g, double x, double y) {
  const double px = x - g.x0, py = y - g.y0;
  return {px * g.dx + py * g.dy, g.dx * py - g.dy * px};
}

}  // namespace

const char* scene_name(SceneType scene) {
  switch (scene) {
    case SceneType::urban: return "urban";
    case SceneType::suburban: return "suburban";
    case SceneType::rural: return "rural";
    case SceneType::highway: return "highway";
  }
  return "?";
}

const RoadProfile& road_profile(std::uint8_t index) { return kProfiles[std::min<std::uint8_t>(index, 4)]; }
std::uint8_t profile_for(SceneType scene) { return static_cast<std::uint8_t>(scene); }

World World::flat(double half_extent, double ground_z) {
  if (!(half_extent > 0.0) || half_extent > 4000.0) throw std::invalid_argument("World::flat: half extent out of range");
  World w;
  w.init_grid(-half_extent, -half_extent, half_extent, half_extent);
  std::fill(w.heights_.begin(), w.heights_.end(), float(ground_z));
  w.index_roads();
  w.build_index();
  return w;
}

void World::init_grid(double min_x, double min_y, double max_x, double max_y) {
  origin_x_ = std::floor(min_x / kCell) * kCell;
  origin_y_ = std::floor(min_y / kCell) * kCell;
  nx_ = long(std::ceil((max_x - origin_x_) / kCell)) + 1;
  ny_ = long(std::ceil((max_y - origin_y_) / kCell)) + 1;
  const double cells = double(nx_) * double(ny_);
  if (cells > 6.0e6)
    throw std::runtime_error("world: the trajectory spans " + std::to_string(long((max_x - min_x))) + " x " +
                             std::to_string(long(max_y - min_y)) + " m, more than the grid limit (6 M cells of 4 m, about 9.8 x 9.8 km)");
  heights_.assign(std::size_t((nx_ + 1) * (ny_ + 1)), 0.0f);
  stats_.cells_x = std::size_t(nx_);
  stats_.cells_y = std::size_t(ny_);
}

std::uint32_t World::add_style(const Style& style) {
  styles_.push_back(style);
  return std::uint32_t(styles_.size() - 1);
}

void World::add_box(double cx, double cy, double yaw, double half_x, double half_y, double z0, double z1,
                    std::uint32_t style) {
  Primitive p;
  p.shape = Shape::box;
  p.style = style;
  p.cx = cx, p.cy = cy, p.z0 = z0, p.z1 = z1, p.hx = half_x, p.hy = half_y;
  p.cos_yaw = std::cos(yaw), p.sin_yaw = std::sin(yaw);
  p.zref = z0;
  prims_.push_back(p);
}

void World::add_cylinder(double cx, double cy, double radius, double z0, double z1, std::uint32_t style) {
  Primitive p;
  p.shape = Shape::cylinder;
  p.style = style;
  p.cx = cx, p.cy = cy, p.z0 = z0, p.z1 = z1, p.hx = p.hy = radius;
  p.zref = z0;
  prims_.push_back(p);
}

void World::add_ellipsoid(double cx, double cy, double cz, double radius, double half_height, std::uint32_t style) {
  Primitive p;
  p.shape = Shape::ellipsoid;
  p.style = style;
  p.cx = cx, p.cy = cy, p.z0 = cz - half_height, p.z1 = cz + half_height, p.hx = p.hy = radius;
  p.zref = p.z0;
  prims_.push_back(p);
}

double World::height_at_vertex(long ix, long iy) const {
  ix = std::clamp(ix, 0L, nx_);
  iy = std::clamp(iy, 0L, ny_);
  return heights_[std::size_t(iy * (nx_ + 1) + ix)];
}

double World::ground_height(double x, double y) const {
  const double gx = (x - origin_x_) / kCell, gy = (y - origin_y_) / kCell;
  const double fx = std::floor(gx), fy = std::floor(gy);
  const long ix = long(fx), iy = long(fy);
  const double u = std::clamp(gx - fx, 0.0, 1.0), v = std::clamp(gy - fy, 0.0, 1.0);
  const double h00 = height_at_vertex(ix, iy), h10 = height_at_vertex(ix + 1, iy);
  const double h01 = height_at_vertex(ix, iy + 1), h11 = height_at_vertex(ix + 1, iy + 1);
  if (u >= v) return h00 + (h10 - h00) * u + (h11 - h10) * v;  // triangle A
  return h00 + (h11 - h01) * u + (h01 - h00) * v;               // triangle B
}

void World::index_roads() {
  const std::size_t cells = std::size_t(nx_ * ny_);
  std::vector<std::uint32_t> counts(cells + 1, 0);
  auto for_cells = [&](const RoadSegment& g, auto&& fn) {
    const RoadProfile& pr = road_profile(g.profile);
    const double lo = pr.verge_lo - 1.0, hi = pr.verge_hi + 1.0, s_lo = -1.5, s_hi = g.length + 1.5;
    const double nx = -g.dy, ny = g.dx;
    double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf;
    for (double s : {s_lo, s_hi})
      for (double l : {lo, hi}) {
        const double x = g.x0 + g.dx * s + nx * l, y = g.y0 + g.dy * s + ny * l;
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    const long ix0 = std::max(0L, long(std::floor((x0 - origin_x_) / kCell)));
    const long ix1 = std::min(nx_ - 1, long(std::floor((x1 - origin_x_) / kCell)));
    const long iy0 = std::max(0L, long(std::floor((y0 - origin_y_) / kCell)));
    const long iy1 = std::min(ny_ - 1, long(std::floor((y1 - origin_y_) / kCell)));
    for (long iy = iy0; iy <= iy1; ++iy)
      for (long ix = ix0; ix <= ix1; ++ix) fn(std::size_t(iy * nx_ + ix));
  };
  for (const RoadSegment& g : roads_) for_cells(g, [&](std::size_t c) { ++counts[c + 1]; });
  for (std::size_t c = 0; c < cells; ++c) counts[c + 1] += counts[c];
  cell_road_start_ = counts;
  cell_roads_.assign(counts.back(), 0);
  std::vector<std::uint32_t> fill(counts.begin(), counts.end() - 1);
  for (std::uint32_t i = 0; i < roads_.size(); ++i) for_cells(roads_[i], [&](std::size_t c) { cell_roads_[fill[c]++] = i; });
  stats_.road_segments = roads_.size();
}

void World::build_index() {
  const std::size_t cells = std::size_t(nx_ * ny_);
  std::vector<std::uint32_t> counts(cells + 1, 0);
  cell_prim_top_.assign(cells, -std::numeric_limits<float>::infinity());
  auto range = [&](const Primitive& p, long& ix0, long& ix1, long& iy0, long& iy1) {
    double x0, y0, x1, y1;
    primitive_bounds(p, x0, y0, x1, y1);
    ix0 = std::max(0L, long(std::floor((x0 - origin_x_) / kCell)));
    ix1 = std::min(nx_ - 1, long(std::floor((x1 - origin_x_) / kCell)));
    iy0 = std::max(0L, long(std::floor((y0 - origin_y_) / kCell)));
    iy1 = std::min(ny_ - 1, long(std::floor((y1 - origin_y_) / kCell)));
  };
  for (const Primitive& p : prims_) {
    long ix0, ix1, iy0, iy1;
    range(p, ix0, ix1, iy0, iy1);
    for (long iy = iy0; iy <= iy1; ++iy)
      for (long ix = ix0; ix <= ix1; ++ix) {
        const std::size_t c = std::size_t(iy * nx_ + ix);
        ++counts[c + 1];
        cell_prim_top_[c] = std::max(cell_prim_top_[c], float(p.z1));
      }
  }
  for (std::size_t c = 0; c < cells; ++c) counts[c + 1] += counts[c];
  cell_prim_start_ = counts;
  cell_prims_.assign(counts.back(), 0);
  std::vector<std::uint32_t> fill(counts.begin(), counts.end() - 1);
  for (std::uint32_t i = 0; i < prims_.size(); ++i) {
    long ix0, ix1, iy0, iy1;
    range(prims_[i], ix0, ix1, iy0, iy1);
    for (long iy = iy0; iy <= iy1; ++iy)
      for (long ix = ix0; ix <= ix1; ++ix) cell_prims_[fill[std::size_t(iy * nx_ + ix)]++] = i;
  }
  cell_ground_max_.assign(cells, 0.0f);
  z_top_ = -kInf;
  for (long iy = 0; iy < ny_; ++iy)
    for (long ix = 0; ix < nx_; ++ix) {
      const float m = float(std::max({height_at_vertex(ix, iy), height_at_vertex(ix + 1, iy), height_at_vertex(ix, iy + 1),
                                      height_at_vertex(ix + 1, iy + 1)}));
      cell_ground_max_[std::size_t(iy * nx_ + ix)] = m;
      z_top_ = std::max(z_top_, double(m));
    }
  for (const Primitive& p : prims_) z_top_ = std::max(z_top_, p.z1);
  nbx_ = (nx_ + kBlock - 1) / kBlock;
  nby_ = (ny_ + kBlock - 1) / kBlock;
  block_top_.assign(std::size_t(nbx_ * nby_), -std::numeric_limits<float>::infinity());
  for (long iy = 0; iy < ny_; ++iy)
    for (long ix = 0; ix < nx_; ++ix) {
      const std::size_t c = std::size_t(iy * nx_ + ix);
      float& b = block_top_[std::size_t((iy / kBlock) * nbx_ + ix / kBlock)];
      b = std::max({b, cell_ground_max_[c], cell_prim_top_[c]});
    }
  stats_.primitives = prims_.size();
  stats_.styles = styles_.size();
}

bool World::trace(const Ray& ray, double t_max, Hit& hit, bool with_ground) const {
  return trace_impl(ray, t_max, hit, with_ground, false);
}

bool World::occluded(const Ray& ray, double t_max) const {
  Hit hit;
  return trace_impl(ray, t_max, hit, false, true);
}

bool World::trace_impl(const Ray& r, double t_max, Hit& hit, bool with_ground, bool any_hit) const {
  hit = Hit{};
  double best = t_max;
  const double gx = (r.o.x() - origin_x_) / kCell, gy = (r.o.y() - origin_y_) / kCell;
  long ix = long(std::floor(gx)), iy = long(std::floor(gy));
  if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return false;  // sensors live inside the grid
  const double dx = r.d.x(), dy = r.d.y(), dz = r.d.z();
  const long step_x = dx > 0 ? 1 : -1, step_y = dy > 0 ? 1 : -1;
  const double t_delta_x = std::abs(dx) > 1e-15 ? kCell / std::abs(dx) : kInf;
  const double t_delta_y = std::abs(dy) > 1e-15 ? kCell / std::abs(dy) : kInf;
  double t_next_x = std::abs(dx) > 1e-15 ? ((origin_x_ + double(ix + (dx > 0 ? 1 : 0)) * kCell) - r.o.x()) / dx : kInf;
  double t_next_y = std::abs(dy) > 1e-15 ? ((origin_y_ + double(iy + (dy > 0 ? 1 : 0)) * kCell) - r.o.y()) / dy : kInf;
  double t_enter = 0.0;
  bool found = false;
  const std::size_t row = std::size_t(nx_ + 1);
  // Leaving the grid at cell (ix, iy): beyond it lies an endless flat ground at the edge height.
  auto hit_edge_ground = [&] {
    if (!with_ground || dz >= 0.0) return;
    const double t = (height_at_vertex(ix, iy) - r.o.z()) / dz;
    if (t > t_enter && t < best) {
      best = t;
      found = true;
      hit.prim = kGroundHit;
      hit.face = 2;
      hit.n = Eigen::Vector3d::UnitZ();
    }
  };
  while (true) {
    // Skip the whole block when the ray passes above everything in it.
    {
      const long bx = ix / kBlock, by = iy / kBlock;
      const double top = double(block_top_[std::size_t(by * nbx_ + bx)]);
      const double z_in = r.o.z() + dz * t_enter;
      if (z_in > top) {
        const double x_lo = origin_x_ + double(bx * kBlock) * kCell, y_lo = origin_y_ + double(by * kBlock) * kCell;
        const double t_bx = dx > 1e-15 ? (x_lo + kBlock * kCell - r.o.x()) / dx : dx < -1e-15 ? (x_lo - r.o.x()) / dx : kInf;
        const double t_by = dy > 1e-15 ? (y_lo + kBlock * kCell - r.o.y()) / dy : dy < -1e-15 ? (y_lo - r.o.y()) / dy : kInf;
        const double t_out = std::min(t_bx, t_by);
        if (r.o.z() + dz * t_out > top && t_out > t_enter) {
          if (found && best <= t_out) break;
          if (t_out >= t_max) break;
          if (dz >= 0.0 && r.o.z() + dz * t_out > z_top_) break;
          const double px = r.o.x() + dx * t_out, py = r.o.y() + dy * t_out;
          if (t_bx <= t_by) {
            ix = dx > 0 ? (bx + 1) * kBlock : bx * kBlock - 1;
            iy = std::clamp(long(std::floor((py - origin_y_) / kCell)), by * kBlock, by * kBlock + kBlock - 1);
          } else {
            iy = dy > 0 ? (by + 1) * kBlock : by * kBlock - 1;
            ix = std::clamp(long(std::floor((px - origin_x_) / kCell)), bx * kBlock, bx * kBlock + kBlock - 1);
          }
          t_enter = t_out;
          t_next_x = std::abs(dx) > 1e-15 ? ((origin_x_ + double(ix + (dx > 0 ? 1 : 0)) * kCell) - r.o.x()) / dx : kInf;
          t_next_y = std::abs(dy) > 1e-15 ? ((origin_y_ + double(iy + (dy > 0 ? 1 : 0)) * kCell) - r.o.y()) / dy : kInf;
          if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) {
            hit_edge_ground();
            break;
          }
          continue;
        }
      }
    }
    const double t_exit = std::min(t_next_x, t_next_y);
    const double t_hi = std::min(t_exit, best);
    const double z_a = r.o.z() + dz * t_enter, z_b = r.o.z() + dz * t_hi;
    const double z_lo = std::min(z_a, z_b);
    const std::size_t c = std::size_t(iy * nx_ + ix);
    if (with_ground && z_lo <= double(cell_ground_max_[c]) + 1e-6) {
      // Two triangles of the cell, in cell-local coordinates u, v in [0, 1].
      const float* hv = heights_.data() + std::size_t(iy) * row + std::size_t(ix);
      const double h00 = hv[0], h10 = hv[1], h01 = hv[row], h11 = hv[row + 1];
      const double u0 = (r.o.x() - (origin_x_ + double(ix) * kCell)) / kCell;
      const double v0 = (r.o.y() - (origin_y_ + double(iy) * kCell)) / kCell;
      const double du = dx / kCell, dv = dy / kCell;
      for (int tri = 0; tri < 2; ++tri) {
        const double bu = tri == 0 ? h10 - h00 : h11 - h01;
        const double bv = tri == 0 ? h11 - h10 : h01 - h00;
        const double denom = dz - bu * du - bv * dv;
        if (denom >= -1e-15) continue;  // parallel or from below
        const double t = (h00 + bu * u0 + bv * v0 - r.o.z()) / denom;
        if (t <= kEps || t >= best || t < t_enter - 1e-9 || t > t_exit + 1e-9) continue;
        const double u = u0 + du * t, v = v0 + dv * t;
        if (tri == 0 ? (u + 1e-9 < v) : (v + 1e-9 < u)) continue;
        best = t;
        found = true;
        hit.prim = kGroundHit;
        hit.face = tri;
        hit.n = Eigen::Vector3d(-bu / kCell, -bv / kCell, 1.0).normalized();
      }
    }
    if (z_lo <= double(cell_prim_top_[c])) {
      for (std::uint32_t k = cell_prim_start_[c]; k < cell_prim_start_[c + 1]; ++k) {
        const std::uint32_t i = cell_prims_[k];
        int face = 0;
        const double t = hit_primitive(prims_[i], r, face);
        if (t < best) {
          if (any_hit) return true;
          best = t;
          found = true;
          hit.prim = std::int32_t(i);
          hit.face = face;
        }
      }
    }
    if (found && best <= t_exit) break;
    if (t_exit >= t_max) break;
    if (dz >= 0.0 && z_b > z_top_) break;  // above everything from here on
    t_enter = t_exit;
    if (t_next_x < t_next_y) {
      ix += step_x;
      t_next_x += t_delta_x;
    } else {
      iy += step_y;
      t_next_y += t_delta_y;
    }
    if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) {
      hit_edge_ground();
      break;
    }
  }
  if (!found) return false;
  hit.t = best;
  if (hit.prim >= 0) hit.n = primitive_normal(prims_[std::size_t(hit.prim)], hit.face, r.o + r.d * best);
  return true;
}

bool World::trace_reference(const Ray& r, double t_max, Hit& hit, bool with_ground) const {
  hit = Hit{};
  double best = t_max;
  for (std::size_t i = 0; i < prims_.size(); ++i) {
    int face = 0;
    const double t = hit_primitive(prims_[i], r, face);
    if (t < best) best = t, hit.prim = std::int32_t(i), hit.face = face;
  }
  if (with_ground) {
    const Eigen::Vector3d e = r.o + r.d * t_max;
    const long ix0 = std::max(0L, long(std::floor((std::min(r.o.x(), e.x()) - origin_x_) / kCell)));
    const long ix1 = std::min(nx_ - 1, long(std::floor((std::max(r.o.x(), e.x()) - origin_x_) / kCell)));
    const long iy0 = std::max(0L, long(std::floor((std::min(r.o.y(), e.y()) - origin_y_) / kCell)));
    const long iy1 = std::min(ny_ - 1, long(std::floor((std::max(r.o.y(), e.y()) - origin_y_) / kCell)));
    for (long iy = iy0; iy <= iy1; ++iy)
      for (long ix = ix0; ix <= ix1; ++ix) {
        // Triangles as 3D points, Moller-Trumbore.
        const double x0 = origin_x_ + double(ix) * kCell, y0 = origin_y_ + double(iy) * kCell;
        const Eigen::Vector3d p00(x0, y0, height_at_vertex(ix, iy)), p10(x0 + kCell, y0, height_at_vertex(ix + 1, iy));
        const Eigen::Vector3d p01(x0, y0 + kCell, height_at_vertex(ix, iy + 1)), p11(x0 + kCell, y0 + kCell, height_at_vertex(ix + 1, iy + 1));
        const Eigen::Vector3d tris[2][3] = {{p00, p10, p11}, {p00, p11, p01}};
        for (int k = 0; k < 2; ++k) {
          const Eigen::Vector3d e1 = tris[k][1] - tris[k][0], e2 = tris[k][2] - tris[k][0];
          const Eigen::Vector3d pv = r.d.cross(e2);
          const double det = e1.dot(pv);
          if (std::abs(det) < 1e-14) continue;
          const Eigen::Vector3d tv = r.o - tris[k][0];
          const double u = tv.dot(pv) / det;
          if (u < -1e-9 || u > 1 + 1e-9) continue;
          const Eigen::Vector3d qv = tv.cross(e1);
          const double v = r.d.dot(qv) / det;
          if (v < -1e-9 || u + v > 1 + 1e-9) continue;
          const double t = e2.dot(qv) / det;
          if (t > kEps && t < best) {
            best = t, hit.prim = kGroundHit, hit.face = k;
            Eigen::Vector3d n = e1.cross(e2).normalized();
            hit.n = n.z() < 0 ? Eigen::Vector3d(-n) : n;
          }
        }
      }
  }
  if (hit.prim == -1) return false;
  hit.t = best;
  if (hit.prim >= 0) hit.n = primitive_normal(prims_[std::size_t(hit.prim)], hit.face, r.o + r.d * best);
  return true;
}

bool World::in_road_zone(double x, double y, Zone zone, double margin) const {
  if (cell_road_start_.empty()) return false;
  const long ix = long(std::floor((x - origin_x_) / kCell)), iy = long(std::floor((y - origin_y_) / kCell));
  if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return false;
  const std::size_t c = std::size_t(iy * nx_ + ix);
  for (std::uint32_t k = cell_road_start_[c]; k < cell_road_start_[c + 1]; ++k) {
    const RoadSegment& g = roads_[cell_roads_[k]];
    const SegmentFrame f = segment_frame(g, x, y);
    if (f.s_along < -1.5 - margin || f.s_along > g.length + 1.5 + margin) continue;
    const RoadProfile& pr = road_profile(g.profile);
    switch (zone) {
      case Zone::asphalt:
        for (const auto& a : pr.asphalt)
          if (a[0] < a[1] && f.l > a[0] - margin && f.l < a[1] + margin) return true;
        break;
      case Zone::driving:
        if (f.l > pr.driving_lo - margin && f.l < pr.driving_hi + margin) return true;
        break;
      case Zone::keep:
        if (f.l > pr.keep_lo - margin && f.l < pr.keep_hi + margin) return true;
        break;
    }
  }
  return false;
}

SceneType World::scene_at(double x, double y) const {
  const long ix = long(std::floor((x - origin_x_) / kCell)), iy = long(std::floor((y - origin_y_) / kCell));
  if (!cell_road_start_.empty() && ix >= 0 && iy >= 0 && ix < nx_ && iy < ny_) {
    const std::size_t c = std::size_t(iy * nx_ + ix);
    double best = kInf;
    SceneType scene = SceneType::rural;
    for (std::uint32_t k = cell_road_start_[c]; k < cell_road_start_[c + 1]; ++k) {
      const RoadSegment& g = roads_[cell_roads_[k]];
      const double d = std::abs(segment_frame(g, x, y).l);
      if (d < best) best = d, scene = g.scene;
    }
    if (best < kInf) return scene;
  }
  const double n = value_noise2(x / 300.0, y / 300.0, region_seed_);
  return n < -0.15 ? SceneType::urban : n < 0.25 ? SceneType::suburban : SceneType::rural;
}

GroundSample World::ground_at(double x, double y, double footprint_lateral, double footprint_long) const {
  GroundSample out;
  const long ix = long(std::floor((x - origin_x_) / kCell)), iy = long(std::floor((y - origin_y_) / kCell));
  bool any_segment = false;
  if (!cell_road_start_.empty() && ix >= 0 && iy >= 0 && ix < nx_ && iy < ny_) {
    const std::size_t c = std::size_t(iy * nx_ + ix);
    // The asphalt candidate closest to its own reference line is the road the point belongs to;
    // another asphalt candidate at an angle means a junction (no markings there).
    const RoadSegment* primary = nullptr;
    SegmentFrame primary_f{0, 0};
    double primary_d = kInf;
    const RoadSegment* verge = nullptr;
    SegmentFrame verge_f{0, 0};
    double verge_d = kInf, nearest_d = kInf;
    for (std::uint32_t k = cell_road_start_[c]; k < cell_road_start_[c + 1]; ++k) {
      const RoadSegment& g = roads_[cell_roads_[k]];
      const SegmentFrame f = segment_frame(g, x, y);
      if (f.s_along < -1.0 || f.s_along > g.length + 1.0) continue;
      const RoadProfile& pr = road_profile(g.profile);
      any_segment = true;
      if (std::abs(f.l) < nearest_d) nearest_d = std::abs(f.l), out.scene = g.scene;
      bool on_asphalt = false;
      for (const auto& a : pr.asphalt)
        if (a[0] < a[1] && f.l >= a[0] && f.l <= a[1]) on_asphalt = true;
      if (on_asphalt) {
        if (std::abs(f.l) < primary_d) primary_d = std::abs(f.l), primary = &g, primary_f = f;
      } else if (f.l >= pr.verge_lo && f.l <= pr.verge_hi) {
        const double d = std::min(std::abs(f.l - pr.verge_lo), std::abs(f.l - pr.verge_hi));
        if (d < verge_d) verge_d = d, verge = &g, verge_f = f;
      }
    }
    if (primary) {
      bool junction = false;
      for (std::uint32_t k = cell_road_start_[c]; k < cell_road_start_[c + 1] && !junction; ++k) {
        const RoadSegment& g = roads_[cell_roads_[k]];
        if (std::abs(g.dx * primary->dx + g.dy * primary->dy) > 0.866) continue;  // parallel: same street
        const SegmentFrame f = segment_frame(g, x, y);
        if (f.s_along < -1.0 || f.s_along > g.length + 1.0) continue;
        for (const auto& a : road_profile(g.profile).asphalt)
          if (a[0] < a[1] && f.l >= a[0] - 0.5 && f.l <= a[1] + 0.5) junction = true;
      }
      out.surface = Surface::asphalt;
      out.scene = primary->scene;
      out.s = primary->s0 + primary_f.s_along;
      out.l = primary_f.l;
      if (!junction) {
        const RoadProfile& pr = road_profile(primary->profile);
        double cover = 0.0;
        for (int m = 0; m < pr.marking_count; ++m) {
          const RoadMarking& mk = pr.markings[m];
          double c1 = band_coverage(out.l, mk.offset, mk.half_width, footprint_lateral);
          if (c1 > 0.0 && mk.dash > 0.0) c1 *= dash_coverage(out.s, mk.dash, mk.gap, footprint_long);
          cover = std::max(cover, c1);
        }
        out.marking = cover;
        if (cover > 0.5) out.surface = Surface::marking;
      }
      return out;
    }
    if (verge) {
      out.surface = road_profile(verge->profile).verge;
      out.scene = verge->scene;
      out.s = verge->s0 + verge_f.s_along;
      out.l = verge_f.l;
      return out;
    }
  }
  if (!any_segment) out.scene = scene_at(x, y);
  out.surface = out.scene == SceneType::urban ? Surface::dirt : Surface::grass;
  return out;
}

}  // namespace fusion::sim
