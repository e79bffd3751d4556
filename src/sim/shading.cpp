// Procedural textures and the sky (src/sim/shading.hpp). Every texture is a function of the
// hit's position on its primitive (facade coordinates, car body coordinates, world position for
// ground and foliage) so it moves rigidly with the world; detail finer than the pixel footprint is
// filtered out (band-limited fBm, coverage of lines and windows), which keeps distant surfaces
// from aliasing and the PNGs compact. Values are linear albedo; the camera applies light and gamma.
#include "shading.hpp"

#include <algorithm>
#include <cmath>

#include "fusion/sim/random.hpp"

namespace fusion::sim {
namespace {

using V3 = Eigen::Vector3d;

inline double clamp01(double x) { return std::clamp(x, 0.0, 1.0); }
inline double smoothstep(double a, double b, double x) {
  const double t = clamp01((x - a) / (b - a));
  return t * t * (3 - 2 * t);
}
// Coverage of |x - c| <= hw filtered by a box of width w.
inline double band(double x, double c, double hw, double w) {
  w = std::max(w, 1e-4);
  const double lo = clamp01((x - (c - hw)) / w + 0.5), hi = clamp01(((c + hw) - x) / w + 0.5);
  return std::max(0.0, lo + hi - 1.0);
}
// Position inside a periodic cell of size p, in [0, p).
inline double wrap(double x, double p) { return x - std::floor(x / p) * p; }
inline V3 color_of(const Style& st) { return V3(st.color[0], st.color[1], st.color[2]); }
inline double unit_hash(std::uint32_t seed, long a, long b) {
  return double(detail::lattice_hash(a, b, 7, seed)) * (1.0 / 4294967295.0);
}

// Local coordinates of a point on a box: along its x, along its y, height.
inline void box_local(const Primitive& p, const V3& x, double& lx, double& ly) {
  const double px = x.x() - p.cx, py = x.y() - p.cy;
  lx = p.cos_yaw * px + p.sin_yaw * py;
  ly = -p.sin_yaw * px + p.cos_yaw * py;
}

SurfacePoint facade(const Primitive& p, const Style& st, int face, const V3& x, double fp) {
  SurfacePoint out;
  double lx, ly;
  box_local(p, x, lx, ly);
  const double v = x.z() - p.zref, height = p.z1 - p.zref;
  if (face == 5) {  // roof
    const bool tiles = st.surface == Surface::house && (st.seed & 3) != 0;
    const V3 base = tiles ? V3(0.30, 0.11, 0.07) : V3(0.13, 0.13, 0.13);
    out.albedo = base * (1.0 + 0.15 * fbm2(lx / 2.0, ly / 2.0, st.seed + 5, 4, fp / 2.0));
    out.reflectance = 0.2;
    return out;
  }
  const double u = (face < 2) ? ly + p.hy : lx + p.hx;  // metres along the wall
  const double stains = fbm2(u / 5.0, v / 5.0, st.seed, 3, fp / 5.0);
  V3 wall = color_of(st) * (1.0 + 0.10 * stains - 0.06 * smoothstep(0.0, 1.0, 1.0 - v));  // darker at the foot
  const double fh = st.param[0], ws = st.param[1], ww = st.param[2] * ws, wh = st.param[3];
  if (st.variant == 1) {  // brick, 24 x 7.5 cm with 1.2 cm joints
    const double row = std::floor(v / 0.075);
    const double bu = wrap(u + (long(row) & 1) * 0.12, 0.24), bv = wrap(v, 0.075);
    const double detail = clamp01(1.0 - fp / 0.03);
    const double mortar = std::max(band(bu, 0.0, 0.006, fp), band(bu, 0.24, 0.006, fp));
    const double mortar_v = std::max(band(bv, 0.0, 0.006, fp), band(bv, 0.075, 0.006, fp));
    const double m = std::max(mortar, mortar_v);
    const double jitter = 0.85 + 0.3 * unit_hash(st.seed, long(std::floor((u + (long(row) & 1) * 0.12) / 0.24)), long(row));
    const V3 mortar_c(0.45, 0.43, 0.40);
    const V3 fine = (wall * jitter) * (1 - m) + mortar_c * m;
    const V3 avg = wall * 0.88 + mortar_c * 0.12;
    wall = fine * detail + avg * (1 - detail);
  } else if (st.variant == 2) {  // concrete panels
    const double j = std::max(band(wrap(u, 1.5), 0.0, 0.015, fp), band(wrap(v, fh), 0.0, 0.02, fp));
    wall = wall * (1.0 - 0.35 * j) * (1.0 + 0.06 * fbm2(u * 2, v * 2, st.seed + 3, 3, fp * 2));
  } else if (st.variant == 3) {  // glass curtain wall with mullions
    const double mull = std::max(band(wrap(u, 1.5), 0.75, 0.05, fp), band(wrap(v, fh), 0.0, 0.12, fp));
    out.albedo = color_of(st) * (1 - mull) + V3(0.22, 0.23, 0.24) * mull;
    out.glass = 0.85 * (1 - mull);
    out.reflectance = 0.05 + 0.25 * mull;
    return out;
  }
  // Windows: a grid of ws-wide columns per floor, the ground floor of town buildings as shop fronts.
  double win = 0.0;
  bool curtain = false;
  if (v > 0.2 && v < height - 0.7) {
    const double k = std::floor(v / fh), fv = v - k * fh;
    const double cu = wrap(u, ws), col = std::floor(u / ws);
    const bool shop = k == 0 && st.surface == Surface::facade && (st.seed & 4) != 0;
    if (shop) win = band(cu, ws / 2, 0.42 * ws, fp) * band(fv, 1.5, 1.15, fp);
    else win = band(cu, ws / 2, ww / 2, fp) * band(fv, 0.9 + wh / 2, wh / 2, fp);
    // Window frames and sills, lighter than the wall.
    const double frame = band(cu, ws / 2, ww / 2 + 0.07, fp) * band(fv, 0.9 + wh / 2, wh / 2 + 0.07, fp) - win;
    if (!shop && frame > 0.0) wall = wall * (1 - frame) + V3(0.6, 0.6, 0.58) * frame;
    curtain = unit_hash(st.seed + 1, long(col), long(k)) < 0.25;
  }
  const V3 glass_c = curtain ? V3(0.35, 0.32, 0.28) : V3(0.035, 0.045, 0.055);
  out.albedo = wall * (1 - win) + glass_c * win;
  out.glass = curtain ? 0.0 : 0.9 * win;
  out.reflectance = st.reflectance * (1.0 + 0.15 * stains) * (1 - win) + 0.04 * win;
  return out;
}

SurfacePoint car(const Primitive& p, const Style& st, int face, const V3& x, double fp) {
  SurfacePoint out;
  double lx, ly;
  box_local(p, x, lx, ly);
  const double v = x.z() - p.zref;
  const V3 paint = color_of(st);
  out.albedo = paint;
  out.glass = 0.12;
  out.reflectance = st.reflectance;
  if (st.surface == Surface::car_cabin) {
    const double h = p.z1 - p.zref;
    double g = 0.0;
    if (face == 0 || face == 1) g = band(ly, 0.0, p.hy - 0.08, fp) * band(v, h / 2, h / 2 - 0.05, fp);  // wind screens
    else if (face == 2 || face == 3) g = band(lx, 0.0, p.hx - 0.12, fp) * band(v, h / 2 - 0.01, h / 2 - 0.07, fp);
    out.albedo = paint * (1 - g) + V3(0.03, 0.035, 0.04) * g;
    out.glass = 0.12 + 0.7 * g;
    out.reflectance = st.reflectance * (1 - g) + 0.04 * g;
    return out;
  }
  if (face == 5) return out;
  const double length = st.param[0];
  if (face == 2 || face == 3) {  // sides: tyres and a dark sill
    const double axle = length / 2 - 0.85;
    const double tyre = std::max(band(lx, axle, 0.33, fp), band(lx, -axle, 0.33, fp)) * band(v, 0.3, 0.33, fp);
    const double sill = band(v, 0.2, 0.12, fp);
    const double dark = std::max(tyre, 0.6 * sill);
    out.albedo = paint * (1 - dark) + V3(0.02, 0.02, 0.02) * dark;
    out.glass *= 1 - dark;
  } else {  // ends: lights and plate
    const bool rear = face == 0;
    const double lights = std::max(band(ly, 0.65, 0.15, fp), band(ly, -0.65, 0.15, fp)) * band(v, 0.78, 0.08, fp);
    const double plate = band(ly, 0.0, 0.26, fp) * band(v, 0.5, 0.06, fp);
    const double bumper = band(v, 0.33, 0.1, fp);
    const V3 light_c = rear ? V3(0.5, 0.02, 0.02) : V3(0.7, 0.7, 0.65);
    out.albedo = paint * (1 - lights) + light_c * lights;
    out.albedo = out.albedo * (1 - plate) + V3(0.7, 0.7, 0.62) * plate;
    out.albedo = out.albedo * (1 - 0.7 * bumper * (1 - plate)) + V3(0.04, 0.04, 0.04) * (0.7 * bumper * (1 - plate));
    out.reflectance = st.reflectance * (1 - plate) + 0.9 * plate;
  }
  return out;
}

SurfacePoint ground(const World& world, const V3& x, double fp_lat, double fp_long) {
  SurfacePoint out;
  const GroundSample g = world.ground_at(x.x(), x.y(), fp_lat, fp_long);
  const double fp = std::sqrt(std::max(fp_lat, 1e-4) * std::max(fp_long, 1e-4));
  switch (g.surface) {
    case Surface::asphalt:
    case Surface::marking: {
      const double patches = fbm2(x.x() / 7.0, x.y() / 7.0, 101, 3, fp / 7.0);
      const double grain = fbm2(x.x() * 6.0, x.y() * 6.0, 103, 2, fp * 6.0);
      double base = 0.085 * (1.0 + 0.18 * patches + 0.12 * grain);
      base *= 1.0 - 0.25 * smoothstep(0.5, 0.6, value_noise2(x.x() / 3.0, x.y() / 3.0, 107));  // repairs
      // Tyre polish along the driven lane (road 0's lane centre at l = 0).
      if (g.scene != SceneType::highway) base *= 1.0 - 0.08 * (band(g.l, 0.8, 0.3, fp) + band(g.l, -0.8, 0.3, fp));
      const double wear = g.marking > 0.0 ? 0.85 + 0.15 * value_noise2(x.x() * 2, x.y() * 2, 109) : 1.0;
      const V3 asphalt(base, base, base * 1.03);
      const V3 paint = V3(0.62, 0.62, 0.6) * wear;
      out.albedo = asphalt * (1 - g.marking) + paint * g.marking;
      out.reflectance = 0.28 * (1.0 + 0.3 * patches) * (1 - g.marking) + 0.75 * g.marking;
      break;
    }
    case Surface::sidewalk: {
      const double tu = wrap(g.s, 0.4), tv = wrap(g.l, 0.4);
      const double joint = std::max(band(tu, 0.0, 0.008, fp), band(tv, 0.0, 0.008, fp));
      const double tile = 0.9 + 0.2 * unit_hash(211, long(std::floor(g.s / 0.4)), long(std::floor(g.l / 0.4)));
      const double detail = clamp01(1.0 - fp / 0.15);
      const double t = 1.0 + (tile - 1.0) * detail;
      const double base = 0.26 * t * (1.0 + 0.1 * fbm2(x.x() / 2, x.y() / 2, 213, 3, fp / 2)) * (1 - 0.4 * joint);
      out.albedo = V3(base, base * 0.98, base * 0.95);
      out.reflectance = 0.3;
      break;
    }
    case Surface::gravel: {
      const double n = fbm2(x.x() * 3, x.y() * 3, 223, 4, fp * 3);
      out.albedo = V3(0.22, 0.2, 0.17) * (1.0 + 0.2 * n);
      out.reflectance = 0.3;
      break;
    }
    case Surface::dirt: {
      const double n = fbm2(x.x() / 4, x.y() / 4, 227, 4, fp / 4);
      out.albedo = V3(0.17, 0.155, 0.13) * (1.0 + 0.25 * n);
      out.reflectance = 0.28;
      break;
    }
    default: {  // grass and fields
      const double big = fbm2(x.x() / 25, x.y() / 25, 229, 3, fp / 25);
      const double fine = fbm2(x.x() * 1.5, x.y() * 1.5, 233, 4, fp * 1.5);
      const V3 green(0.075, 0.12, 0.035), dry(0.19, 0.16, 0.085);
      const double m = smoothstep(-0.3, 0.6, big);
      out.albedo = (green * (1 - m) + dry * m) * (1.0 + 0.25 * fine);
      out.reflectance = 0.4 * (1.0 + 0.15 * fine);
      break;
    }
  }
  return out;
}

}  // namespace

Eigen::Vector3d haze_color(const Environment& env, const Eigen::Vector3d& d) {
  const double c = std::max(0.0, d.dot(env.sun)), c2 = c * c, c4 = c2 * c2;
  return V3(0.74, 0.79, 0.86) + V3(0.25, 0.2, 0.12) * (c4 * c4 * 0.5);
}

Eigen::Vector3d sky_radiance(const Environment& env, const Eigen::Vector3d& d, double pixel_angle) {
  const double e = std::max(d.z(), 0.0);
  const V3 horizon = haze_color(env, d), zenith(0.20, 0.38, 0.78);
  V3 col = horizon + (zenith - horizon) * std::sqrt(e);
  const double c = std::max(0.0, d.dot(env.sun));
  const double c3 = c * c * c, c6 = c3 * c3;
  col += V3(1.0, 0.9, 0.75) * (0.25 * c6 * c6 + 4.0 * smoothstep(0.99985, 0.99995, c));
  if (d.z() > 0.01 && env.cloud_cover > 0.0) {
    const double k = 0.7 / d.z();
    const double px = d.x() * k, py = d.y() * k;
    const double fp = pixel_angle / (d.z() * d.z()) * 0.7;  // footprint on the cloud layer
    const double n = fbm2(px * 1.6 + 5.3, py * 1.6 - 2.1, env.cloud_seed, 6, fp * 1.6);
    const double cover = env.cloud_cover;
    const double density = smoothstep(0.6 - 0.9 * cover, 1.0 - 0.9 * cover, 0.5 + 0.5 * n) * smoothstep(0.01, 0.2, d.z());
    const V3 cloud = V3(0.82, 0.83, 0.86) * (0.78 + 0.22 * n) + V3(0.2, 0.18, 0.14) * c6;
    col = col * (1 - density) + cloud * density;
  }
  return col;
}

SurfacePoint shade_surface(const World& world, const Ray& ray, const Hit& hit, double fp_lat, double fp_long) {
  const V3 x = ray.o + ray.d * hit.t;
  const double fp = std::sqrt(std::max(fp_lat, 1e-5) * std::max(fp_long, 1e-5));
  if (hit.prim == kGroundHit) return ground(world, x, fp_lat, fp_long);
  const Primitive& p = world.primitives()[std::size_t(hit.prim)];
  const Style& st = world.styles()[p.style];
  SurfacePoint out;
  out.albedo = color_of(st);
  out.reflectance = st.reflectance;
  switch (st.surface) {
    case Surface::facade:
    case Surface::house: return facade(p, st, hit.face, x, fp);
    case Surface::car_body:
    case Surface::car_cabin: return car(p, st, hit.face, x, fp);
    case Surface::trunk: {
      const double a = std::atan2(x.y() - p.cy, x.x() - p.cx) * p.hx;
      const double n = fbm2(a * 6.0, (x.z() - p.zref) * 1.2, st.seed, 4, fp * 6.0);
      out.albedo *= 0.8 + 0.35 * n;
      break;
    }
    case Surface::foliage:
    case Surface::forest:
    case Surface::hedge: {
      const double scale = st.surface == Surface::forest ? 0.5 : 1.6;
      const double n1 = fbm3(x.x() * scale, x.y() * scale, x.z() * scale, st.seed, 4, fp * scale);
      const double n2 = fbm3(x.x() * 4.0 * scale, x.y() * 4.0 * scale, x.z() * 4.0 * scale, st.seed + 9, 3, fp * 4.0 * scale);
      out.albedo *= std::max(0.2, 0.75 + 0.45 * n1 + 0.2 * n2);
      out.albedo.x() *= 1.0 + 0.25 * n2;
      out.reflectance = st.reflectance * (0.85 + 0.3 * (0.5 + 0.5 * n1));
      out.foliage = true;
      break;
    }
    case Surface::pole:
      if (st.variant == 1 && p.z1 - x.z() < 0.25) out.albedo = V3(0.03, 0.03, 0.03), out.reflectance = 0.9;  // delineator
      out.albedo *= 1.0 + 0.05 * fbm2(x.z() * 2, x.x() + x.y(), st.seed, 2, fp * 2);
      break;
    case Surface::sign: {
      double lx, ly;
      box_local(p, x, lx, ly);
      if (hit.face == 0) {  // the face towards traffic
        const double hz = 0.5 * (p.z1 - p.z0), lz = x.z() - 0.5 * (p.z0 + p.z1);
        const double inner = band(ly, 0.0, p.hy - 0.05, fp) * band(lz, 0.0, hz - 0.05, fp);
        const double symbol = band(ly, 0.0, 0.35 * p.hy, fp) * band(lz, 0.0, 0.35 * hz, fp);
        const V3 c = color_of(st), white(0.72, 0.72, 0.7);
        out.albedo = white * (1 - inner) + c * inner;
        if (st.variant == 1) out.albedo = out.albedo * (1 - symbol) + V3(0.02, 0.02, 0.02) * symbol;
      } else {
        out.albedo = V3(0.25, 0.25, 0.26);
        out.reflectance = 0.3;
      }
      break;
    }
    case Surface::curb:
    case Surface::guard_rail:
    case Surface::lamp:
    default: {
      const double n = fbm2(x.x() * 2 + x.z(), x.y() * 2 - x.z(), st.seed, 3, fp * 2);
      out.albedo *= 1.0 + 0.08 * n;
      if (st.surface == Surface::guard_rail) out.glass = 0.15;
      break;
    }
  }
  return out;
}

}  // namespace fusion::sim
