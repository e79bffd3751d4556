// Builds the world around a trajectory (World::around). Steps, all deterministic in the seed:
//  1. the driven path: camera centres resampled every 1 m of travel, extended 200 m straight
//     before the first and after the last frame, smoothed (Gaussian, 2 m) into the road's
//     reference line; the ground under it is 1.65 m below the camera;
//  2. scene type per metre: highway where the vehicle averages over kHighwaySceneSpeed (16 m/s,
//     over ±100 m; the procedural driver's city blocks stay below it, its highway above), else a
//     smooth noise field over the map (urban, suburban, rural), runs shorter than 80 m merged;
//  3. the grid over the path's bounding box plus 170 m, ground heights at its corners: a
//     Gaussian-weighted plane fit through nearby path heights (a plane, not a mean: around a tight
//     turn on a slope the samples lie to one side; the straight extensions count little next to
//     driven samples), a diffused far field, gentle hills beyond 40 m;
//  4. roads: 2 m segments of the reference line, plus straight side streets in town;
//  5. objects, walking each side of the road: buildings (front and back rows), lamps, trees,
//     parked cars, curbs, guard rails, signs and gantries, hedges, distant tree lines. Each is
//     placed only where its footprint is clear of every road zone (all passes of a looping
//     trajectory included) and of the footprints placed before it (a 1 m occupancy set).
#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include "fusion/sim/random.hpp"
#include "fusion/sim/trajectory.hpp"
#include "fusion/sim/world.hpp"

namespace fusion::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double smoothstep(double a, double b, double x) {
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

struct PathSample {
  double x, y, z, heading, speed, s;
  SceneType scene;
  bool driven;  // part of the trajectory (not the straight extensions)
};

Style make_style(Surface surface, std::uint8_t variant, std::uint32_t seed, double r, double g, double b, double reflectance) {
  Style st;
  st.surface = surface;
  st.variant = variant;
  st.seed = seed;
  st.color[0] = float(r), st.color[1] = float(g), st.color[2] = float(b);
  st.reflectance = float(reflectance);
  return st;
}

}  // namespace

struct WorldBuilder {
  World& w;
  std::uint64_t seed;
  Rng rng;
  std::vector<PathSample> path;
  std::vector<std::vector<PathSample>> side_lines;  // side streets and junction arms, 1 m samples
  const std::vector<PathSample>* line = &path;      // the line objects are being placed along
  std::uint8_t line_profile = 255;                  // its profile (255: by scene type)
  std::unordered_set<std::uint64_t> occupied;  // 1 m cells taken by footprints
  std::uint32_t curb_style = 0, pole_style = 0, lamp_style = 0, rail_style = 0, white_post_style = 0, gantry_style = 0;

  WorldBuilder(World& world, std::uint64_t s) : w(world), seed(s), rng(hash_of(s, 0x3011Dull)) {}

  // ---- 1. path --------------------------------------------------------------------------------
  void prepare_path(const Trajectory& traj) {
    struct Raw {
      double x, y, z, speed;
    };
    std::vector<Raw> raw;
    for (std::size_t i = 0; i < traj.size(); ++i) {
      const Eigen::Vector3d c = traj.world_pose_at(double(i)).translation();
      double speed = 0.0;
      if (traj.size() > 1) {
        const std::size_t a = i == 0 ? 0 : i - 1, b = i == 0 ? 1 : i;
        speed = (traj.world_pose_at(double(b)).translation() - traj.world_pose_at(double(a)).translation()).norm() / kFramePeriod;
      }
      if (!raw.empty() && std::hypot(c.x() - raw.back().x, c.y() - raw.back().y) < 0.05) {
        raw.back().speed = std::max(raw.back().speed, speed);
        continue;
      }
      raw.push_back({c.x(), c.y(), c.z() - kCameraHeight, speed});
    }
    auto heading_of = [&](double frame) {
      const Eigen::Vector3d f = traj.world_pose_at(frame).linear() * Eigen::Vector3d::UnitZ();
      return std::atan2(f.y(), f.x());
    };
    // Resample every 1 m of planar travel.
    std::vector<PathSample> core;
    core.push_back({raw[0].x, raw[0].y, raw[0].z, 0, raw[0].speed, 0, SceneType::urban, true});
    double carry = 0.0;
    for (std::size_t i = 1; i < raw.size(); ++i) {
      const double seg = std::hypot(raw[i].x - raw[i - 1].x, raw[i].y - raw[i - 1].y);
      double at = 1.0 - carry;
      while (at <= seg) {
        const double a = at / seg;
        core.push_back({raw[i - 1].x + a * (raw[i].x - raw[i - 1].x), raw[i - 1].y + a * (raw[i].y - raw[i - 1].y),
                        raw[i - 1].z + a * (raw[i].z - raw[i - 1].z), 0,
                        raw[i - 1].speed + a * (raw[i].speed - raw[i - 1].speed), 0, SceneType::urban, true});
        at += 1.0;
      }
      carry = seg - (at - 1.0);
    }
    // Straight extensions along the first and last headings.
    const double h0 = core.size() > 1 ? std::atan2(core[1].y - core[0].y, core[1].x - core[0].x) : heading_of(0.0);
    const std::size_t m = core.size();
    const double h1 = m > 1 ? std::atan2(core[m - 1].y - core[m - 2].y, core[m - 1].x - core[m - 2].x)
                            : heading_of(double(traj.size() - 1));
    const int ext = 200;
    path.clear();
    for (int k = ext; k >= 1; --k)
      path.push_back({core[0].x - k * std::cos(h0), core[0].y - k * std::sin(h0), core[0].z, 0, core[0].speed, 0,
                      SceneType::urban, false});
    path.insert(path.end(), core.begin(), core.end());
    for (int k = 1; k <= ext; ++k)
      path.push_back({core[m - 1].x + k * std::cos(h1), core[m - 1].y + k * std::sin(h1), core[m - 1].z, 0,
                      core[m - 1].speed, 0, SceneType::urban, false});
    // Smooth into the reference line.
    const std::size_t n = path.size();
    std::vector<PathSample> smooth = path;
    auto gauss = [&](double sigma, int radius, auto get, auto set) {
      for (std::size_t i = 0; i < n; ++i) {
        double sum = 0, wsum = 0;
        for (int k = -radius; k <= radius; ++k) {
          const long j = long(i) + k;
          if (j < 0 || j >= long(n)) continue;
          const double wk = std::exp(-0.5 * k * k / (sigma * sigma));
          sum += wk * get(path[std::size_t(j)]);
          wsum += wk;
        }
        set(smooth[i], sum / wsum);
      }
    };
    gauss(2.0, 6, [](const PathSample& p) { return p.x; }, [](PathSample& p, double v) { p.x = v; });
    gauss(2.0, 6, [](const PathSample& p) { return p.y; }, [](PathSample& p, double v) { p.y = v; });
    gauss(5.0, 15, [](const PathSample& p) { return p.z; }, [](PathSample& p, double v) { p.z = v; });
    gauss(40.0, 100, [](const PathSample& p) { return p.speed; }, [](PathSample& p, double v) { p.speed = v; });
    path = smooth;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t a = i == 0 ? 0 : i - 1, b = i + 1 < n ? i + 1 : n - 1;
      path[i].heading = a == b ? h0 : std::atan2(path[b].y - path[a].y, path[b].x - path[a].x);
      path[i].s = i == 0 ? 0.0 : path[i - 1].s + std::hypot(path[i].x - path[i - 1].x, path[i].y - path[i - 1].y);
    }
  }

  // ---- 2. scenes ------------------------------------------------------------------------------
  void assign_scenes() {
    for (auto& p : path) p.scene = p.speed > kHighwaySceneSpeed ? SceneType::highway : w.scene_at(p.x, p.y);
    // Merge runs shorter than 80 m into the run before them.
    std::size_t i = 0;
    while (i < path.size()) {
      std::size_t j = i;
      while (j < path.size() && path[j].scene == path[i].scene) ++j;
      if (j - i < 80 && i > 0)
        for (std::size_t k = i; k < j; ++k) path[k].scene = path[i - 1].scene;
      i = j;
    }
    for (const auto& p : path)
      if (p.driven) w.stats_.road_length[int(p.scene)] += 1.0;
  }

  // ---- 3. grid and ground ---------------------------------------------------------------------
  void make_grid_and_ground() {
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const auto& p : path) x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    const double margin = 170.0;
    w.init_grid(x0 - margin, y0 - margin, x1 + margin, y1 + margin);
    // Path samples bucketed in 16 m cells.
    const double bucket = 16.0;
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> buckets;
    auto key = [](long bx, long by) { return (std::uint64_t(std::uint32_t(bx)) << 32) | std::uint32_t(by); };
    for (std::uint32_t i = 0; i < path.size(); ++i)
      buckets[key(long(std::floor(path[i].x / bucket)), long(std::floor(path[i].y / bucket)))].push_back(i);
    // Far field: mean path height per 32 m coarse cell, holes filled by diffusion.
    const double coarse = 32.0;
    const long cx = long(std::ceil((w.nx_ + 1) * World::kCell / coarse)) + 1, cy = long(std::ceil((w.ny_ + 1) * World::kCell / coarse)) + 1;
    std::vector<double> far_sum(std::size_t(cx * cy), 0.0), far(std::size_t(cx * cy), 0.0);
    std::vector<int> far_n(std::size_t(cx * cy), 0);
    for (const auto& p : path) {
      const long i = std::clamp(long((p.x - w.origin_x_) / coarse), 0L, cx - 1), j = std::clamp(long((p.y - w.origin_y_) / coarse), 0L, cy - 1);
      far_sum[std::size_t(j * cx + i)] += p.z;
      ++far_n[std::size_t(j * cx + i)];
    }
    double mean_z = 0.0;
    for (const auto& p : path) mean_z += p.z;
    mean_z /= double(path.size());
    std::vector<char> fixed(std::size_t(cx * cy), 0);
    std::vector<double> dist(std::size_t(cx * cy), 1e9);
    for (std::size_t k = 0; k < far.size(); ++k) {
      if (far_n[k]) far[k] = far_sum[k] / far_n[k], fixed[k] = 1, dist[k] = 0.0;
      else far[k] = mean_z;
    }
    for (int it = 0; it < 400; ++it) {
      std::vector<double> next = far;
      for (long j = 0; j < cy; ++j)
        for (long i = 0; i < cx; ++i) {
          const std::size_t k = std::size_t(j * cx + i);
          if (fixed[k]) continue;
          double s = 0;
          int c = 0;
          const long di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
          for (int q = 0; q < 4; ++q) {
            const long a = i + di[q], b = j + dj[q];
            if (a < 0 || b < 0 || a >= cx || b >= cy) continue;
            s += far[std::size_t(b * cx + a)];
            ++c;
            dist[k] = std::min(dist[k], dist[std::size_t(b * cx + a)] + coarse);
          }
          next[k] = s / c;
        }
      far.swap(next);
    }
    auto far_at = [&](double x, double y, double& d) {
      const double gx = std::clamp((x - w.origin_x_) / coarse - 0.5, 0.0, double(cx - 1)), gy = std::clamp((y - w.origin_y_) / coarse - 0.5, 0.0, double(cy - 1));
      const long i = std::min(long(gx), cx - 2 < 0 ? 0 : cx - 2), j = std::min(long(gy), cy - 2 < 0 ? 0 : cy - 2);
      const double u = std::clamp(gx - double(i), 0.0, 1.0), v = std::clamp(gy - double(j), 0.0, 1.0);
      auto F = [&](long a, long b) { return far[std::size_t(std::min(b, cy - 1) * cx + std::min(a, cx - 1))]; };
      d = dist[std::size_t(std::min(long(std::round(gy)), cy - 1) * cx + std::min(long(std::round(gx)), cx - 1))];
      return (1 - u) * (1 - v) * F(i, j) + u * (1 - v) * F(i + 1, j) + (1 - u) * v * F(i, j + 1) + u * v * F(i + 1, j + 1);
    };
    const std::uint32_t hill_seed = std::uint32_t(hash_of(seed, 0x41115ull));
    const double sigma = 7.0, radius = 21.0;
    const double kExtensionWeight = 0.01;
    for (long iy = 0; iy <= w.ny_; ++iy)
      for (long ix = 0; ix <= w.nx_; ++ix) {
        const double x = w.origin_x_ + double(ix) * World::kCell, y = w.origin_y_ + double(iy) * World::kCell;
        const long bx = long(std::floor(x / bucket)), by = long(std::floor(y / bucket));
        // Weighted moments of the nearby path samples (positions relative to the corner).
        double wsum = 0, zsum = 0, dmin = 1e9;
        double mx = 0, my = 0, mxx = 0, mxy = 0, myy = 0, mxz = 0, myz = 0;
        bool any_driven = false;
        for (long b = by - 2; b <= by + 2; ++b)
          for (long a = bx - 2; a <= bx + 2; ++a) {
            auto it = buckets.find(key(a, b));
            if (it == buckets.end()) continue;
            for (std::uint32_t i : it->second) {
              const double dx = path[i].x - x, dy = path[i].y - y;
              const double d2 = dx * dx + dy * dy;
              if (d2 > radius * radius) continue;
              // The straight extensions past the ends run at the end heights and may cut across
              // the drive: where driven samples are near, they decide.
              const double wk = std::exp(-0.5 * d2 / (sigma * sigma)) * (path[i].driven ? 1.0 : kExtensionWeight);
              any_driven = any_driven || path[i].driven;
              wsum += wk;
              zsum += wk * path[i].z;
              mx += wk * dx, my += wk * dy;
              mxx += wk * dx * dx, mxy += wk * dx * dy, myy += wk * dy * dy;
              mxz += wk * dx * path[i].z, myz += wk * dy * path[i].z;
              dmin = std::min(dmin, std::sqrt(d2));
            }
          }
        double dfar = 0.0;
        const double hfar = far_at(x, y, dfar);
        const double w0 = 0.02 * (any_driven ? 1.0 : kExtensionWeight);  // the far field's pull
        double h = (zsum + w0 * hfar) / (wsum + w0);
        if (wsum > 0.05 * (any_driven ? 1.0 : kExtensionWeight)) {
          // A plane through the samples (weighted least squares, ridge-regularised so that a
          // straight road fixes no slope across itself): where the path curls around a tight turn
          // its samples lie to one side and their mean would sit at the height of the inside.
          const double cx_ = mx / wsum, cy_ = my / wsum, cz = zsum / wsum;
          const double sxx = mxx / wsum - cx_ * cx_ + 1.0, sxy = mxy / wsum - cx_ * cy_, syy = myy / wsum - cy_ * cy_ + 1.0;
          const double sxz = mxz / wsum - cx_ * cz, syz = myz / wsum - cy_ * cz;
          const double det = sxx * syy - sxy * sxy;
          const double gx = std::clamp((syy * sxz - sxy * syz) / det, -0.15, 0.15);
          const double gy = std::clamp((sxx * syz - sxy * sxz) / det, -0.15, 0.15);
          const double plane = cz - gx * cx_ - gy * cy_;  // the plane at the corner
          h = (wsum * plane + w0 * hfar) / (wsum + w0);
        }
        const double droad = dmin < radius ? dmin : std::max(radius, dfar);
        const SceneType region = w.scene_at(x, y);
        // Gentle hills away from the roads; beyond 40 m so that on open roads the horizontal laser
        // layer finds little within its range (as in KITTI 01).
        const double amp = region == SceneType::urban ? 0.6 : region == SceneType::suburban ? 2.0 : 3.0;
        h += amp * smoothstep(40.0, 150.0, droad) * fbm2(x / 160.0, y / 160.0, hill_seed, 3);
        w.heights_[std::size_t(iy * (w.nx_ + 1) + ix)] = float(h);
      }
  }

  // ---- 4. roads -------------------------------------------------------------------------------
  void add_road_polyline(const std::vector<std::array<double, 3>>& pts, SceneType scene, std::uint8_t profile, std::uint32_t road,
                         const std::vector<SceneType>* scenes = nullptr) {
    double s = 0.0;
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
      RoadSegment g;
      g.x0 = pts[i][0], g.y0 = pts[i][1];
      const double dx = pts[i + 1][0] - pts[i][0], dy = pts[i + 1][1] - pts[i][1];
      g.length = std::hypot(dx, dy);
      if (g.length < 1e-6) continue;
      g.dx = dx / g.length, g.dy = dy / g.length;
      g.s0 = s;
      g.scene = scenes ? (*scenes)[i] : scene;
      g.profile = scenes ? profile_for(g.scene) : profile;
      g.road = road;
      w.roads_.push_back(g);
      s += g.length;
    }
  }

  void make_roads() {
    std::vector<std::array<double, 3>> pts;
    std::vector<SceneType> scenes;
    for (std::size_t i = 0; i < path.size(); i += 2) {
      pts.push_back({path[i].x, path[i].y, path[i].s});
      scenes.push_back(path[i].scene);
    }
    add_road_polyline(pts, SceneType::urban, 0, 0, &scenes);
    w.index_roads();
    // Side streets: straight, perpendicular, from the asphalt edge, where the road is straight.
    Rng r(hash_of(seed, 0x51DE5ull));
    std::uint32_t road_id = 1;
    std::vector<RoadSegment> stubs;
    double next = r.uniform(40, 120);
    for (std::size_t i = 20; i + 20 < path.size(); ++i) {
      if (path[i].s < next) continue;
      next = path[i].s + r.uniform(70, 180);
      const SceneType sc = path[i].scene;
      if (sc != SceneType::urban && sc != SceneType::suburban) continue;
      const double turn = std::abs(std::remainder(path[i + 15].heading - path[i - 15].heading, 2 * kPi));
      if (turn > 10.0 * kPi / 180.0) continue;
      const RoadProfile& pr = road_profile(profile_for(sc));
      const double choice = r.uniform();  // < 0.35 left only, < 0.7 right only, else both
      for (int side : {1, -1}) {
        if ((side == 1 && choice >= 0.35 && choice < 0.7) || (side == -1 && choice < 0.35)) continue;
        const double edge = side > 0 ? pr.asphalt[0][1] : pr.asphalt[0][0];
        const double nx = -std::sin(path[i].heading) * side, ny = std::cos(path[i].heading) * side;
        const double sx = path[i].x - std::sin(path[i].heading) * edge, sy = path[i].y + std::cos(path[i].heading) * edge;
        const double length = r.uniform(40, 80);
        std::vector<std::array<double, 3>> stub;
        for (double a = 0.0; a <= length; a += 2.0) {
          const double x = sx + nx * a, y = sy + ny * a;
          if (a > 12.0 && w.in_road_zone(x, y, World::Zone::keep, 2.0)) break;  // ran into another street
          stub.push_back({x, y, a});
        }
        if (stub.size() < 6) continue;
        add_side_line(stub, sc, road_id++, stubs);
      }
    }
    // Junctions: where the path turns by more than 50° in town, the streets it leaves and joins
    // go on (the incoming one straight ahead, the outgoing one back behind the corner).
    double last_junction = -1e9;
    for (std::size_t i = 25; i + 25 < path.size(); ++i) {
      const SceneType sc = path[i].scene;
      if ((sc != SceneType::urban && sc != SceneType::suburban) || path[i].s < last_junction + 60.0) continue;
      const double h1 = path[i - 20].heading, h2 = path[i + 20].heading;
      if (std::abs(std::remainder(h2 - h1, 2 * kPi)) < 50.0 * kPi / 180.0) continue;
      const double u1x = std::cos(h1), u1y = std::sin(h1), u2x = std::cos(h2), u2y = std::sin(h2);
      const double cr = u1x * u2y - u1y * u2x;
      if (std::abs(cr) < 0.3) continue;  // a U-turn, not a corner
      const double px = path[i + 20].x - path[i - 20].x, py = path[i + 20].y - path[i - 20].y;
      const double a = (px * u2y - py * u2x) / cr;
      const double cx = path[i - 20].x + a * u1x, cy = path[i - 20].y + a * u1y;
      last_junction = path[i].s;
      const RoadProfile& pr = road_profile(profile_for(sc));
      const double centre = 0.5 * (pr.asphalt[0][0] + pr.asphalt[0][1]);  // street centre, left of the lane
      const double arms[2][4] = {{cx - u1y * centre, cy + u1x * centre, u1x, u1y}, {cx - u2y * centre, cy + u2x * centre, -u2x, -u2y}};
      for (const auto& arm : arms) {
        std::vector<std::array<double, 3>> pts;
        const double length = r.uniform(60, 100);
        for (double s = 0.0; s <= length; s += 2.0) {
          const double x = arm[0] + arm[2] * s, y = arm[1] + arm[3] * s;
          if (s > 20.0 && w.in_road_zone(x, y, World::Zone::keep, 2.0)) break;
          pts.push_back({x, y, s});
        }
        if (pts.size() >= 6) add_side_line(pts, sc, road_id++, stubs);
      }
    }
    w.roads_.insert(w.roads_.end(), stubs.begin(), stubs.end());
    w.index_roads();
  }

  // A straight side street: its road segments (into `out`) and its 1 m sample line.
  void add_side_line(const std::vector<std::array<double, 3>>& pts, SceneType sc, std::uint32_t road_id, std::vector<RoadSegment>& out) {
    const std::size_t before = w.roads_.size();
    add_road_polyline(pts, sc, kSideStreetProfile, road_id);
    out.insert(out.end(), w.roads_.begin() + long(before), w.roads_.end());
    w.roads_.resize(before);
    const double x0 = pts.front()[0], y0 = pts.front()[1], x1 = pts.back()[0], y1 = pts.back()[1];
    const double len = std::hypot(x1 - x0, y1 - y0), h = std::atan2(y1 - y0, x1 - x0);
    std::vector<PathSample> samples;
    for (double s = 0.0; s <= len; s += 1.0)
      samples.push_back({x0 + std::cos(h) * s, y0 + std::sin(h) * s, 0.0, h, 0.0, s, sc, false});
    side_lines.push_back(std::move(samples));
  }

  // ---- 5. objects -----------------------------------------------------------------------------
  static std::uint64_t cell_key(long x, long y) { return (std::uint64_t(std::uint32_t(x)) << 32) | std::uint32_t(y); }

  // Sample points of an oriented rectangle (centre, yaw, half extents), every <= 1 m.
  template <class F>
  static bool for_footprint(double cx, double cy, double yaw, double hx, double hy, F&& fn) {
    const double c = std::cos(yaw), s = std::sin(yaw);
    const int nx = std::max(1, int(std::ceil(2 * hx / 1.0))), ny = std::max(1, int(std::ceil(2 * hy / 1.0)));
    for (int i = 0; i <= nx; ++i)
      for (int j = 0; j <= ny; ++j) {
        const double a = -hx + 2 * hx * i / nx, b = -hy + 2 * hy * j / ny;
        if (!fn(cx + c * a - s * b, cy + s * a + c * b)) return false;
      }
    return true;
  }

  bool footprint_free(double cx, double cy, double yaw, double hx, double hy, World::Zone zone, double margin) const {
    return for_footprint(cx, cy, yaw, hx, hy, [&](double x, double y) {
      if (w.in_road_zone(x, y, zone, margin)) return false;
      return occupied.count(cell_key(long(std::floor(x)), long(std::floor(y)))) == 0;
    });
  }

  void occupy(double cx, double cy, double yaw, double hx, double hy) {
    for_footprint(cx, cy, yaw, hx, hy, [&](double x, double y) {
      occupied.insert(cell_key(long(std::floor(x)), long(std::floor(y))));
      return true;
    });
  }

  double min_ground(double cx, double cy, double yaw, double hx, double hy) const {
    double m = 1e300;
    for_footprint(cx, cy, yaw, hx, hy, [&](double x, double y) {
      m = std::min(m, w.ground_height(x, y));
      return true;
    });
    return m;
  }

  // Position at arc-length index i (1 m samples), offset a along and l across (left positive).
  void frame_at(std::size_t i, double a, double l, double& x, double& y, double& yaw) const {
    const PathSample& p = (*line)[std::min(i, line->size() - 1)];
    const double c = std::cos(p.heading), s = std::sin(p.heading);
    x = p.x + c * a - s * l;
    y = p.y + s * a + c * l;
    yaw = p.heading;
  }

  // Outer edges of a profile on one side, as positive distances from the reference line.
  static double asphalt_edge(const RoadProfile& pr, int side) {
    double lo = pr.asphalt[0][0], hi = pr.asphalt[0][1];
    if (pr.asphalt[1][0] < pr.asphalt[1][1]) lo = std::min(lo, pr.asphalt[1][0]), hi = std::max(hi, pr.asphalt[1][1]);
    return side > 0 ? hi : -lo;
  }
  static double keep_edge(const RoadProfile& pr, int side) { return side > 0 ? pr.keep_hi : -pr.keep_lo; }
  static double verge_edge(const RoadProfile& pr, int side) { return side > 0 ? pr.verge_hi : -pr.verge_lo; }

  std::uint32_t facade_style(Rng& r, bool house) {
    static const double plaster[][3] = {{0.55, 0.50, 0.42}, {0.62, 0.60, 0.56}, {0.45, 0.45, 0.44}, {0.60, 0.52, 0.32},
                                        {0.55, 0.40, 0.33}, {0.40, 0.44, 0.48}, {0.50, 0.47, 0.40}, {0.66, 0.63, 0.55}};
    static const double brick[][3] = {{0.35, 0.14, 0.08}, {0.42, 0.20, 0.12}, {0.30, 0.18, 0.14}};
    static const double concrete[][3] = {{0.38, 0.37, 0.35}, {0.30, 0.30, 0.30}, {0.46, 0.44, 0.40}};
    const double v = r.uniform();
    std::uint8_t variant = house ? (v < 0.7 ? 0 : 1) : (v < 0.5 ? 0 : v < 0.7 ? 1 : v < 0.9 ? 2 : 3);
    const double* c = variant == 0 ? r.pick(plaster) : variant == 1 ? r.pick(brick) : variant == 2 ? r.pick(concrete) : nullptr;
    const double glass[3] = {0.10, 0.13, 0.16};
    if (!c) c = glass;
    const double k = r.uniform(0.85, 1.1);
    Style st = make_style(house ? Surface::house : Surface::facade, variant, std::uint32_t(r.next()), c[0] * k, c[1] * k, c[2] * k,
                          variant == 3 ? 0.08 : r.uniform(0.2, 0.5));
    st.param[0] = float(house ? r.uniform(2.6, 3.0) : r.uniform(2.9, 3.6));  // floor height
    st.param[1] = float(r.uniform(2.2, 3.8));                                // window spacing
    st.param[2] = float(r.uniform(0.35, 0.6));                               // window width fraction
    st.param[3] = float(r.uniform(1.2, 1.7));                                // window height
    return w.add_style(st);
  }

  void add_building(std::size_t i, int side, double setback, double frontage, double depth, double height, bool house, Rng& r) {
    double x, y, yaw;
    const RoadProfile& pr = road_profile(line_profile != 255 ? line_profile : profile_for((*line)[i].scene));
    const double l = side * (keep_edge(pr, side) + setback + depth / 2);
    frame_at(i, 0.0, l, x, y, yaw);
    for (double shrink : {1.0, 0.6}) {
      const double hx = frontage * shrink / 2, hy = depth / 2;
      if (!footprint_free(x, y, yaw, hx, hy, World::Zone::keep, 0.2)) continue;
      occupy(x, y, yaw, hx + 0.5, hy + 0.5);
      const double z_ground = w.ground_height(x, y);
      const std::uint32_t st = facade_style(r, house);
      const double z0 = min_ground(x, y, yaw, hx, hy) - 0.5;
      w.add_box(x, y, yaw, hx, hy, z0, z_ground + height, st);
      w.prims_.back().zref = z_ground;
      ++w.stats_.buildings;
      return;
    }
  }

  void add_tree(double x, double y, double trunk_r, double trunk_h, double crown_r, double crown_hh, Rng& r) {
    const double z = w.ground_height(x, y);
    const double g = r.uniform(0.8, 1.2);
    const std::uint32_t trunk = w.add_style(make_style(Surface::trunk, 0, std::uint32_t(r.next()), 0.11 * g, 0.08 * g, 0.055 * g, 0.3));
    const double hue = r.uniform();
    const std::uint32_t leaves = w.add_style(make_style(Surface::foliage, 0, std::uint32_t(r.next()), (0.05 + 0.06 * hue) * g,
                                                        (0.11 + 0.07 * hue) * g, 0.035 * g, r.uniform(0.3, 0.5)));
    if (trunk_h > 0.0) w.add_cylinder(x, y, trunk_r, z - 0.3, z + trunk_h, trunk);
    w.add_ellipsoid(x, y, z + trunk_h + 0.55 * crown_hh, crown_r, crown_hh, leaves);
    occupy(x, y, 0.0, trunk_r + 0.6, trunk_r + 0.6);
    ++w.stats_.trees;
  }

  void add_car(double x, double y, double yaw, Rng& r) {
    static const double paints[][3] = {{0.70, 0.70, 0.70}, {0.45, 0.46, 0.47}, {0.03, 0.03, 0.035}, {0.12, 0.12, 0.13},
                                       {0.05, 0.09, 0.25}, {0.45, 0.05, 0.04}, {0.05, 0.12, 0.07}, {0.50, 0.42, 0.30},
                                       {0.60, 0.60, 0.62}, {0.20, 0.21, 0.22}};
    const double* c = r.pick(paints);
    const double lum = 0.3 * c[0] + 0.6 * c[1] + 0.1 * c[2];
    const double length = r.uniform(4.0, 4.9), width = r.uniform(1.72, 1.86), body_top = r.uniform(0.95, 1.1);
    const double z = w.ground_height(x, y);
    Style body = make_style(Surface::car_body, 0, std::uint32_t(r.next()), c[0], c[1], c[2], 0.08 + 0.5 * lum);
    body.param[0] = float(length), body.param[1] = float(width);
    const std::uint32_t sb = w.add_style(body);
    Style cab = body;
    cab.surface = Surface::car_cabin;
    const std::uint32_t sc = w.add_style(cab);
    w.add_box(x, y, yaw, length / 2, width / 2, z + 0.22, z + body_top, sb);
    w.prims_.back().zref = z;
    const double cab_len = length * r.uniform(0.45, 0.55), back = r.uniform(0.0, 0.3);
    const double cab_h = r.uniform(0.38, 0.5);
    w.add_box(x - std::cos(yaw) * back, y - std::sin(yaw) * back, yaw, cab_len / 2, width / 2 - 0.08, z + body_top - 0.01,
              z + body_top + cab_h, sc);
    w.prims_.back().zref = z + body_top;
    occupy(x, y, yaw, length / 2 + 0.3, width / 2 + 0.2);
    ++w.stats_.cars;
  }

  void add_lamp(std::size_t i, int side, double l_abs, Rng& r) {
    double x, y, yaw;
    frame_at(i, 0.0, side * l_abs, x, y, yaw);
    if (w.in_road_zone(x, y, World::Zone::asphalt, 0.25) || occupied.count(cell_key(long(std::floor(x)), long(std::floor(y))))) return;
    const double z = w.ground_height(x, y), h = r.uniform(7.0, 8.5);
    w.add_cylinder(x, y, 0.075, z - 0.3, z + h, pole_style);
    // Arm with the lamp head over the road.
    const double nx = std::sin(yaw) * side, ny = -std::cos(yaw) * side;  // towards the road centre
    const double arm = 1.6;
    w.add_box(x + nx * arm / 2, y + ny * arm / 2, yaw + kPi / 2, arm / 2 + 0.1, 0.1, z + h - 0.18, z + h, lamp_style);
    occupy(x, y, 0.0, 0.5, 0.5);
    ++w.stats_.poles;
  }

  void add_sign(std::size_t i, int side, double l_abs, Rng& r) {
    double x, y, yaw;
    frame_at(i, 0.0, side * l_abs, x, y, yaw);
    if (w.in_road_zone(x, y, World::Zone::asphalt, 0.25) || occupied.count(cell_key(long(std::floor(x)), long(std::floor(y))))) return;
    const double z = w.ground_height(x, y), h = r.uniform(2.2, 2.9);
    w.add_cylinder(x, y, 0.04, z - 0.2, z + h, pole_style);
    static const double plates[][3] = {{0.05, 0.15, 0.55}, {0.7, 0.7, 0.7}, {0.6, 0.06, 0.05}, {0.7, 0.55, 0.05}};
    const double* c = r.pick(plates);
    const std::uint32_t st = w.add_style(make_style(Surface::sign, std::uint8_t(r.below(3)), std::uint32_t(r.next()), c[0], c[1], c[2], 0.9));
    const double half = r.uniform(0.3, 0.4);
    w.add_box(x - std::cos(yaw) * 0.05, y - std::sin(yaw) * 0.05, yaw, 0.025, half, z + h - 2 * half, z + h, st);
    occupy(x, y, 0.0, 0.4, 0.4);
    ++w.stats_.poles;
  }

  // Buildings along the current line on one side: a front row, and a back row in town.
  void place_buildings(int side, Rng& r) {
    const std::size_t n = line->size();
    for (double s = r.uniform(0, 10); s < double(n);) {
      const std::size_t i = std::size_t(s);
      const SceneType sc = (*line)[i].scene;
      if (sc == SceneType::urban) {
        const double frontage = r.uniform(8, 28), depth = r.uniform(8, 18);
        const double height = r.chance(0.1) ? r.uniform(22, 32) : r.uniform(7, 22);
        const double setback = r.chance(0.5) ? r.uniform(0.05, 0.4) : r.uniform(0.5, 4.0);
        add_building(std::min(n - 1, i + std::size_t(frontage / 2)), side, setback, frontage, depth, height, false, r);
        if (r.chance(0.5))
          add_building(std::min(n - 1, i + std::size_t(frontage / 2)), side, setback + depth + r.uniform(3, 15), r.uniform(10, 30),
                       r.uniform(10, 20), height + r.uniform(0, 12), false, r);
        const double g = r.uniform();
        s += frontage + (g < 0.65 ? 0.0 : g < 0.9 ? r.uniform(2, 8) : r.uniform(10, 25));
      } else if (sc == SceneType::suburban) {
        const double frontage = r.uniform(9, 15), depth = r.uniform(8, 12), setback = r.uniform(4, 12);
        const std::size_t c = std::min(n - 1, i + std::size_t(frontage / 2));
        add_building(c, side, setback, frontage, depth, r.uniform(5.5, 9), true, r);
        const RoadProfile& pr = road_profile(line_profile != 255 ? line_profile : profile_for(sc));
        if (r.chance(0.4)) {  // hedge along the front of the plot
          double x, y, yaw;
          frame_at(c, 0.0, side * (keep_edge(pr, side) + 0.6), x, y, yaw);
          const double len = frontage * r.uniform(0.6, 0.95);
          if (footprint_free(x, y, yaw, len / 2, 0.35, World::Zone::keep, 0.05)) {
            const double z = w.ground_height(x, y);
            const std::uint32_t st = w.add_style(make_style(Surface::hedge, 0, std::uint32_t(r.next()), 0.05, 0.10, 0.035, 0.35));
            w.add_box(x, y, yaw, len / 2, 0.35, z - 0.3, z + r.uniform(0.9, 1.8), st);
            occupy(x, y, yaw, len / 2, 0.4);
          }
        }
        if (setback > 6.5 && r.chance(0.35)) {  // car in the driveway, nose to the house
          double x, y, yaw;
          frame_at(c, r.uniform(-frontage / 3, frontage / 3), side * (keep_edge(pr, side) + 3.2), x, y, yaw);
          if (footprint_free(x, y, yaw + kPi / 2, 2.5, 1.0, World::Zone::keep, 0.1)) add_car(x, y, yaw + side * kPi / 2, r);
        }
        s += frontage + r.uniform(4, 15);
      } else if (sc == SceneType::rural && r.chance(0.15)) {
        add_building(std::min(n - 1, i + 10), side, r.uniform(15, 60), r.uniform(12, 30), r.uniform(10, 20), r.uniform(5, 10), true, r);
        s += r.uniform(80, 300);
      } else {
        s += r.uniform(20, 60);
      }
    }
  }

  // Everything beside the roads, in a fixed order (each part draws from its own seeded stream, the
  // roadside parts of one side from one stream in this order, so a world is the same for a seed).
  void place_objects() {
    make_object_styles();
    place_curbs();
    for (int side : {1, -1}) {
      Rng r(hash_of(seed, 0x0B1Eull, std::uint64_t(side + 5)));
      place_buildings(side, r);
      place_lamps_and_signs(side, r);
      place_trees(side, r);
      place_tree_lines(side, r);
    }
    place_side_street_buildings();
    place_parked_cars();
    place_highway_furniture();
  }

  void make_object_styles() {
    curb_style = w.add_style(make_style(Surface::curb, 0, 7, 0.36, 0.35, 0.33, 0.35));
    pole_style = w.add_style(make_style(Surface::pole, 0, 11, 0.22, 0.23, 0.24, 0.4));
    lamp_style = w.add_style(make_style(Surface::lamp, 0, 13, 0.12, 0.12, 0.13, 0.3));
    rail_style = w.add_style(make_style(Surface::guard_rail, 0, 17, 0.42, 0.43, 0.44, 0.55));
    white_post_style = w.add_style(make_style(Surface::pole, 1, 19, 0.65, 0.65, 0.62, 0.8));
    gantry_style = w.add_style(make_style(Surface::pole, 0, 23, 0.30, 0.31, 0.32, 0.45));
  }

  // Curbs along every road segment that has them, both sides (side streets included).
  void place_curbs() {
    for (const RoadSegment& g : w.roads_) {
      const RoadProfile& pr = road_profile(g.profile);
      if (!pr.curbs) continue;
      for (int side : {1, -1}) {
        const double l = side > 0 ? pr.asphalt[0][1] + 0.125 : pr.asphalt[0][0] - 0.125;
        const double cx = g.x0 + g.dx * g.length / 2 - g.dy * l, cy = g.y0 + g.dy * g.length / 2 + g.dx * l;
        const double yaw = std::atan2(g.dy, g.dx);
        bool clear = true;
        for (double a : {-g.length / 2, 0.0, g.length / 2}) {
          const double x = cx + g.dx * a, y = cy + g.dy * a;
          if (w.in_road_zone(x, y, World::Zone::asphalt, -0.06)) clear = false;
        }
        if (!clear) continue;
        const double z = w.ground_height(cx, cy);
        w.add_box(cx, cy, yaw, g.length / 2 + 0.03, 0.125, z - 0.25, z + 0.13, curb_style);
        ++w.stats_.curbs;
      }
    }

  }

  // Street lamps (urban, suburban) and signs (not on highways).
  void place_lamps_and_signs(int side, Rng& r) {
    const std::size_t n = path.size();
    for (double s = r.uniform(0, 30); s < double(n);) {
      const std::size_t i = std::size_t(s);
      const SceneType sc = path[i].scene;
      const RoadProfile& pr = road_profile(profile_for(sc));
      if (sc == SceneType::urban || sc == SceneType::suburban) {
        add_lamp(i, side, asphalt_edge(pr, side) + 0.55, r);
        s += sc == SceneType::urban ? r.uniform(25, 38) : r.uniform(35, 50);
      } else {
        s += 30;
      }
    }
    for (double s = r.uniform(20, 150); s < double(n); s += r.uniform(60, 200)) {
      const std::size_t i = std::size_t(s);
      const SceneType sc = path[i].scene;
      if (sc == SceneType::highway) continue;
      add_sign(i, side, asphalt_edge(road_profile(profile_for(sc)), side) + 0.7, r);
    }
  }

  // Trees: lined or scattered by scene type.
  void place_trees(int side, Rng& r) {
    const std::size_t n = path.size();
    for (double s = r.uniform(0, 20); s < double(n);) {
      const std::size_t i = std::size_t(s);
      const SceneType sc = path[i].scene;
      const RoadProfile& pr = road_profile(profile_for(sc));
      const double chunk_end = s + r.uniform(60, 160);
      const bool lined = r.chance(sc == SceneType::urban ? 0.4 : sc == SceneType::rural ? 0.35 : 0.2);
      while (s < chunk_end && s < double(n)) {
        const std::size_t k = std::size_t(s);
        double x, y, yaw;
        if (sc == SceneType::urban) {
          if (!lined) { s += 10; continue; }
          frame_at(k, 0.0, side * (asphalt_edge(pr, side) + 1.4), x, y, yaw);
          if (!w.in_road_zone(x, y, World::Zone::asphalt, 0.6) && !occupied.count(cell_key(long(std::floor(x)), long(std::floor(y)))))
            add_tree(x, y, r.uniform(0.12, 0.2), r.uniform(2.5, 3.5), r.uniform(1.6, 2.6), r.uniform(1.8, 3.0), r);
          s += r.uniform(8, 14);
        } else if (sc == SceneType::suburban) {
          frame_at(k, 0.0, side * (keep_edge(pr, side) + r.uniform(0.5, 16)), x, y, yaw);
          if (footprint_free(x, y, 0.0, 0.6, 0.6, World::Zone::keep, 0.3))
            add_tree(x, y, r.uniform(0.15, 0.3), r.uniform(1.8, 3.2), r.uniform(2.0, 4.0), r.uniform(2.0, 4.0), r);
          s += r.uniform(6, 18);
        } else if (sc == SceneType::rural) {
          const double l = lined ? verge_edge(pr, side) + r.uniform(0.5, 1.5) : keep_edge(pr, side) + r.uniform(4, 70);
          frame_at(k, 0.0, side * l, x, y, yaw);
          if (footprint_free(x, y, 0.0, 0.6, 0.6, World::Zone::keep, 0.3))
            add_tree(x, y, r.uniform(0.18, 0.35), r.uniform(2.0, 3.5), r.uniform(2.5, 4.5), r.uniform(2.5, 4.5), r);
          s += lined ? r.uniform(9, 16) : r.uniform(12, 50);
        } else {  // highway: scattered trees and bushes well off the road
          frame_at(k, 0.0, side * (keep_edge(pr, side) + r.uniform(8, 90)), x, y, yaw);
          if (footprint_free(x, y, 0.0, 0.6, 0.6, World::Zone::keep, 1.0)) {
            if (r.chance(0.4)) add_tree(x, y, 0.0, 0.0, r.uniform(1.0, 2.5), r.uniform(0.9, 1.8), r);
            else add_tree(x, y, r.uniform(0.2, 0.35), r.uniform(2.0, 3.5), r.uniform(2.5, 4.5), r.uniform(2.5, 4.5), r);
          }
          s += r.uniform(20, 60);
        }
      }
    }
  }

  // Distant tree lines (camera background; mostly beyond the laser's reach).
  void place_tree_lines(int side, Rng& r) {
    const std::size_t n = path.size();
    for (double s = r.uniform(0, 100); s < double(n);) {
      const std::size_t i = std::size_t(s);
      const SceneType sc = path[i].scene;
      const double len = r.uniform(40, 160);
      if (sc != SceneType::urban && r.chance(0.6)) {
        const RoadProfile& pr = road_profile(profile_for(sc));
        const double l0 = keep_edge(pr, side) + r.uniform(sc == SceneType::highway ? 60 : 35, 150);
        const std::uint32_t st = w.add_style(make_style(Surface::forest, 0, std::uint32_t(r.next()), 0.04, 0.08, 0.03, 0.35));
        for (double a = 0; a < len; a += r.uniform(5, 8)) {
          double x, y, yaw;
          frame_at(std::min(n - 1, std::size_t(s + a)), 0.0, side * (l0 + r.uniform(-4, 4)), x, y, yaw);
          const double rad = r.uniform(4, 7), hh = r.uniform(6, 10);
          if (w.in_road_zone(x, y, World::Zone::keep, rad + 1.0)) continue;
          w.add_ellipsoid(x, y, w.ground_height(x, y) + hh * 0.8, rad, hh, st);
        }
      }
      s += len + r.uniform(30, 200);
    }
  }

  // Buildings along side streets and junction arms.
  void place_side_street_buildings() {
    for (std::size_t k = 0; k < side_lines.size(); ++k) {
      line = &side_lines[k];
      line_profile = kSideStreetProfile;
      for (int side : {1, -1}) {
        Rng r(hash_of(seed, 0x51DEull, k, std::uint64_t(side + 5)));
        place_buildings(side, r);
      }
    }
    line = &path;
    line_profile = 255;

  }

  // Parked cars in urban parking lanes.
  void place_parked_cars() {
    const std::size_t n = path.size();
    for (int side : {1, -1}) {
      Rng r(hash_of(seed, 0xCA25ull, std::uint64_t(side + 5)));
      for (double s = r.uniform(0, 6); s < double(n); s += r.uniform(5.6, 7.2)) {
        const std::size_t i = std::size_t(s);
        if (path[i].scene != SceneType::urban || !r.chance(0.6)) continue;
        const RoadProfile& pr = road_profile(profile_for(SceneType::urban));
        const double l = side > 0 ? pr.parking[1] : pr.parking[0];
        double x, y, yaw;
        frame_at(i, 0.0, l + r.uniform(-0.12, 0.12), x, y, yaw);
        yaw += r.uniform(-0.03, 0.03) + (side > 0 && r.chance(0.5) ? kPi : 0.0);
        if (!footprint_free(x, y, yaw, 2.5, 0.95, World::Zone::driving, 0.1)) continue;
        add_car(x, y, yaw, r);
      }
    }

  }

  // Highway: guard rails with posts, gantries; rural: white delineator posts.
  void place_highway_furniture() {
    const std::size_t n = path.size();
    {
      Rng r(hash_of(seed, 0x6A11ull));
      double next_gantry = r.uniform(200, 800), next_post = 0.0;
      for (std::size_t i = 0; i + 4 < n; i += 4) {
        const SceneType sc = path[i].scene;
        const RoadProfile& pr = road_profile(profile_for(sc));
        if (sc == SceneType::highway) {
          for (double l : pr.guard_rails) {
            if (std::isnan(l)) continue;
            double x, y, yaw, x2, y2, yaw2;
            frame_at(i, 0.0, l, x, y, yaw);
            frame_at(i + 4, 0.0, l, x2, y2, yaw2);
            const double mx = (x + x2) / 2, my = (y + y2) / 2, len = std::hypot(x2 - x, y2 - y);
            // Not across another road (a later pass of the drive crossing the highway).
            if (w.in_road_zone(x, y, World::Zone::asphalt, 0.3) || w.in_road_zone(mx, my, World::Zone::asphalt, 0.3) ||
                w.in_road_zone(x2, y2, World::Zone::asphalt, 0.3))
              continue;
            const double z = w.ground_height(mx, my);
            w.add_box(mx, my, std::atan2(y2 - y, x2 - x), len / 2 + 0.02, 0.05, z + 0.45, z + 0.78, rail_style);
            w.add_cylinder(x, y, 0.06, z - 0.2, z + 0.76, rail_style);
            ++w.stats_.rails;
          }
          double xa, ya, yaw, xb, yb;
          frame_at(i, 0.0, pr.guard_rails[0] - 0.6, xa, ya, yaw);
          frame_at(i, 0.0, pr.guard_rails[1], xb, yb, yaw);
          // Not with a post on another road; then a later sample tries again.
          if (path[i].s > next_gantry && !w.in_road_zone(xa, ya, World::Zone::asphalt, 0.5) &&
              !w.in_road_zone(xb, yb, World::Zone::asphalt, 0.5)) {
            next_gantry = path[i].s + r.uniform(600, 1200);
            const double za = w.ground_height(xa, ya), zb = w.ground_height(xb, yb);
            w.add_cylinder(xa, ya, 0.25, za - 0.3, za + 7.2, gantry_style);
            w.add_cylinder(xb, yb, 0.25, zb - 0.3, zb + 7.2, gantry_style);
            const double mx = (xa + xb) / 2, my = (ya + yb) / 2, span = std::hypot(xb - xa, yb - ya);
            w.add_box(mx, my, yaw + kPi / 2, span / 2, 0.2, std::max(za, zb) + 6.6, std::max(za, zb) + 7.1, gantry_style);
            const std::uint32_t st = w.add_style(make_style(Surface::sign, 3, std::uint32_t(r.next()), 0.05, 0.25, 0.12, 0.9));
            for (double l : {-3.75, 0.0, 3.75}) {
              double x, y, yw;
              frame_at(i, -0.3, l, x, y, yw);
              w.add_box(x, y, yw, 0.08, 1.6, std::max(za, zb) + 4.9, std::max(za, zb) + 6.9, st);
            }
            w.stats_.poles += 2;
          }
        } else if (sc == SceneType::rural && path[i].s > next_post) {
          next_post = path[i].s + 50.0;
          for (int side : {1, -1}) {
            double x, y, yaw;
            frame_at(i, 0.0, side * (verge_edge(pr, side) - 0.2), x, y, yaw);
            if (w.in_road_zone(x, y, World::Zone::asphalt, 0.2)) continue;
            const double z = w.ground_height(x, y);
            w.add_cylinder(x, y, 0.06, z - 0.2, z + 1.0, white_post_style);
          }
        }
      }
    }
  }

  void make_environment() {
    Rng r(hash_of(seed, 0xE4Aull));
    const double elevation = r.uniform(25, 60) * kPi / 180.0, azimuth = r.uniform(-kPi, kPi);
    w.env_.sun = Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
    w.env_.sun_intensity = r.uniform(2.2, 2.8);
    w.env_.cloud_cover = r.uniform(0.0, 0.7);
    w.env_.haze_distance = r.uniform(500, 1100);
    w.env_.cloud_seed = std::uint32_t(r.next());
  }
};

World World::around(const Trajectory& trajectory, std::uint64_t seed) {
  if (trajectory.size() == 0) throw std::invalid_argument("World::around: empty trajectory");
  World w;
  w.region_seed_ = std::uint32_t(hash_of(seed, 0x2E610Eull));
  WorldBuilder b(w, seed);
  b.prepare_path(trajectory);
  b.assign_scenes();
  b.make_grid_and_ground();
  b.make_roads();
  b.place_objects();
  b.make_environment();
  w.build_index();
  return w;
}

}  // namespace fusion::sim
