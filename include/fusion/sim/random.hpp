// Deterministic randomness for the simulator, independent of thread count and standard library.
// Two kinds: a counter-based hash (`hash_of(seed, a, b, ...)` -> 64 random bits) used per pixel and
// per laser shot, so a value depends only on what it is for, never on which thread computed it or
// in which order; and a small sequential generator (`Rng`, splitmix64) for building the world.
// Neither uses <random>'s distributions, whose output differs between standard libraries.
// Value noise and fBm (`value_noise2/3`, `fbm2/3`) are lattice noise over the same hash: procedural
// textures are functions of world position, so the camera and the laser see the same world.
#pragma once

#include <cmath>
#include <cstdint>

namespace fusion::sim {

constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

constexpr std::uint64_t hash_combine(std::uint64_t h, std::uint64_t v) {
  return splitmix64(h ^ (v * 0xD6E8FEB86659FD93ull));
}

template <class... T>
constexpr std::uint64_t hash_of(std::uint64_t seed, T... values) {
  std::uint64_t h = splitmix64(seed);
  ((h = hash_combine(h, static_cast<std::uint64_t>(values))), ...);
  return h;
}

// [0, 1) from the top 53 bits.
inline double unit_from(std::uint64_t h) { return double(h >> 11) * 0x1.0p-53; }

// One standard normal deviate from 64 bits (Box-Muller on the two 32-bit halves).
inline double gaussian_from(std::uint64_t h) {
  const double u1 = (double(h >> 32) + 0.5) * 0x1.0p-32;
  const double u2 = double(h & 0xffffffffull) * 0x1.0p-32;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

// Sequential generator for world building: the world is built once, on one thread.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(splitmix64(seed ^ 0x5EED5EED5EED5EEDull)) {}
  std::uint64_t next() { return splitmix64(state_++); }
  double uniform() { return unit_from(next()); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double normal() { return gaussian_from(next()); }
  bool chance(double p) { return uniform() < p; }
  std::uint32_t below(std::uint32_t n) { return std::uint32_t(uniform() * n) % (n == 0 ? 1 : n); }
  template <class T, std::size_t N>
  const T& pick(const T (&items)[N]) { return items[below(N)]; }

 private:
  std::uint64_t state_;
};

namespace detail {
inline std::uint32_t lattice_hash(std::int64_t x, std::int64_t y, std::int64_t z, std::uint32_t seed) {
  std::uint32_t h = seed * 0x9E3779B1u;
  h ^= std::uint32_t(x) * 0x85EBCA77u;
  h = (h ^ (h >> 15)) * 0x2C1B3C6Du;
  h ^= std::uint32_t(y) * 0xC2B2AE3Du;
  h = (h ^ (h >> 12)) * 0x297A2D39u;
  h ^= std::uint32_t(z) * 0x27D4EB2Fu;
  h = (h ^ (h >> 15)) * 0x165667B1u;
  return h ^ (h >> 16);
}
inline double lattice_value(std::int64_t x, std::int64_t y, std::int64_t z, std::uint32_t seed) {
  return double(lattice_hash(x, y, z, seed)) * (2.0 / 4294967295.0) - 1.0;  // [-1, 1]
}
inline double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }
}  // namespace detail

// Value noise in [-1, 1], smooth (quintic), unit lattice.
inline double value_noise2(double x, double y, std::uint32_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = std::int64_t(fx), iy = std::int64_t(fy);
  const double u = detail::fade(x - fx), v = detail::fade(y - fy);
  const double a = detail::lattice_value(ix, iy, 0, seed), b = detail::lattice_value(ix + 1, iy, 0, seed);
  const double c = detail::lattice_value(ix, iy + 1, 0, seed), d = detail::lattice_value(ix + 1, iy + 1, 0, seed);
  return a + (b - a) * u + (c - a) * v + (a - b - c + d) * u * v;
}

inline double value_noise3(double x, double y, double z, std::uint32_t seed) {
  const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const auto ix = std::int64_t(fx), iy = std::int64_t(fy), iz = std::int64_t(fz);
  const double u = detail::fade(x - fx), v = detail::fade(y - fy), w = detail::fade(z - fz);
  auto L = [&](int dx, int dy, int dz) { return detail::lattice_value(ix + dx, iy + dy, iz + dz, seed); };
  const double x00 = L(0, 0, 0) + (L(1, 0, 0) - L(0, 0, 0)) * u, x10 = L(0, 1, 0) + (L(1, 1, 0) - L(0, 1, 0)) * u;
  const double x01 = L(0, 0, 1) + (L(1, 0, 1) - L(0, 0, 1)) * u, x11 = L(0, 1, 1) + (L(1, 1, 1) - L(0, 1, 1)) * u;
  const double y0 = x00 + (x10 - x00) * v, y1 = x01 + (x11 - x01) * v;
  return y0 + (y1 - y0) * w;
}

// Band-limited fBm: octaves whose wavelength is below twice `footprint` (metres per pixel at the
// hit, in the noise's own units) fade out, so distant textures do not alias. Result about [-1, 1].
inline double fbm2(double x, double y, std::uint32_t seed, int octaves, double footprint = 0.0) {
  double sum = 0.0, amp = 0.5, freq = 1.0;
  const double norm = 1.0 - std::ldexp(1.0, -octaves);  // all octaves, so faded detail lowers contrast
  for (int o = 0; o < octaves; ++o) {
    const double wavelength = 1.0 / freq;
    const double keep = footprint <= 0.0 ? 1.0 : std::fmin(1.0, std::fmax(0.0, wavelength / footprint - 1.0));
    if (keep <= 0.0) break;
    sum += keep * amp * value_noise2(x * freq + 17.0 * o, y * freq - 31.0 * o, seed + std::uint32_t(o));
    amp *= 0.5;
    freq *= 2.0;
  }
  return octaves > 0 ? sum / norm * 1.3 : 0.0;
}

inline double fbm3(double x, double y, double z, std::uint32_t seed, int octaves, double footprint = 0.0) {
  double sum = 0.0, amp = 0.5, freq = 1.0;
  const double norm = 1.0 - std::ldexp(1.0, -octaves);  // all octaves, so faded detail lowers contrast
  for (int o = 0; o < octaves; ++o) {
    const double wavelength = 1.0 / freq;
    const double keep = footprint <= 0.0 ? 1.0 : std::fmin(1.0, std::fmax(0.0, wavelength / footprint - 1.0));
    if (keep <= 0.0) break;
    sum += keep * amp * value_noise3(x * freq + 17.0 * o, y * freq - 31.0 * o, z * freq + 7.0 * o, seed + std::uint32_t(o));
    amp *= 0.5;
    freq *= 2.0;
  }
  return octaves > 0 ? sum / norm * 1.3 : 0.0;
}

}  // namespace fusion::sim
