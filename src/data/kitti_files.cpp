// Readers of KITTI times, calibration, raw timestamps and Velodyne scans (see kitti_files.hpp).
#include "fusion/data/kitti_files.hpp"

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>

#include "data/text_lines.hpp"
#include "fusion/data/data_error.hpp"

namespace fusion {

namespace {

constexpr std::size_t kMaxTextBytes = std::size_t{64} << 20;

std::string number_text(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// Days from 1970-01-01 to a civil date (proleptic Gregorian; H. Hinnant's algorithm).
long long days_from_civil(long long y, unsigned m, unsigned d) {
  y -= m <= 2;
  const long long era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<long long>(doe) - 719468;
}

bool parse_digits(std::string_view s, std::size_t pos, std::size_t n, unsigned& out) {
  if (pos + n > s.size()) return false;
  out = 0;
  for (std::size_t i = pos; i < pos + n; ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
    out = out * 10 + static_cast<unsigned>(s[i] - '0');
  }
  return true;
}

// "YYYY-MM-DD HH:MM:SS[.f...]" -> seconds since 1970 (long double: x87's 64-bit mantissa keeps
// nanoseconds; the caller subtracts the first line's before narrowing to double).
std::optional<long double> parse_timestamp(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  unsigned y, mo, d, h, mi, sec;
  if (s.size() < 19 || !parse_digits(s, 0, 4, y) || s[4] != '-' || !parse_digits(s, 5, 2, mo) || s[7] != '-' ||
      !parse_digits(s, 8, 2, d) || s[10] != ' ' || !parse_digits(s, 11, 2, h) || s[13] != ':' ||
      !parse_digits(s, 14, 2, mi) || s[16] != ':' || !parse_digits(s, 17, 2, sec))
    return std::nullopt;
  if (mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 || sec > 60) return std::nullopt;
  long double frac = 0.0L;
  if (s.size() > 19) {
    if (s[19] != '.' || s.size() == 20) return std::nullopt;
    long double scale = 0.1L;
    for (std::size_t i = 20; i < s.size(); ++i) {
      if (s[i] < '0' || s[i] > '9') return std::nullopt;
      frac += scale * (s[i] - '0');
      scale *= 0.1;
    }
  }
  const long double day = static_cast<long double>(days_from_civil(y, mo, d));
  return day * 86400.0L + h * 3600.0L + mi * 60.0L + sec + frac;
}

}  // namespace

std::vector<double> parse_kitti_times(const std::string& text, const std::string& source) {
  std::vector<double> times;
  for (const detail::TextLine& line : detail::split_lines(text)) {
    const auto fields = detail::split_fields(line.text);
    const double t = detail::parse_finite_numbers(source, line, fields, 1, "a time in seconds")[0];
    if (!times.empty() && t < times.back())
      throw DataError(source, detail::line_where(line.number),
                      "a time >= the previous line's " + number_text(times.back()) + " s", number_text(t) + " s");
    times.push_back(t);
  }
  return times;
}

std::vector<double> read_kitti_times(const std::string& path) {
  return parse_kitti_times(detail::read_text_file(path, kMaxTextBytes), path);
}

KittiCalib parse_kitti_calib(const std::string& text, const std::string& source) {
  KittiCalib calib;
  static const char* const keys[5] = {"P0", "P1", "P2", "P3", "Tr"};
  std::size_t seen_line[5] = {0, 0, 0, 0, 0};
  const auto lines = detail::split_lines(text);
  for (const detail::TextLine& line : lines) {
    if (detail::is_blank(line.text)) continue;
    auto fields = detail::split_fields(line.text);
    const std::string_view head = fields.front();
    const std::size_t colon = head.find(':');
    if (colon == std::string_view::npos || colon == 0)
      throw DataError(source, detail::line_where(line.number), "\"KEY: 12 numbers\" (KEY one of P0, P1, P2, P3, Tr)",
                      detail::quoted(line.text));
    const std::string_view key = head.substr(0, colon);
    int which = -1;
    for (int k = 0; k < 5; ++k)
      if (key == keys[k]) which = k;
    if (which < 0) continue;  // other keys (e.g. a raw calib's) are not used
    if (seen_line[which] != 0)
      throw DataError(source, detail::line_where(line.number), std::string("one line \"") + keys[which] + ":\"",
                      "a second one (the first on line " + std::to_string(seen_line[which]) + ")");
    seen_line[which] = line.number;
    // "P0: 1 2 ..." or "P0:1 2 ..." (no space after the colon).
    std::vector<std::string_view> numbers(fields.begin() + 1, fields.end());
    const bool glued = colon + 1 < head.size();
    if (glued) numbers.insert(numbers.begin(), head.substr(colon + 1));
    const std::vector<double> v = detail::parse_finite_numbers(
        source, line, numbers, 12, std::string(keys[which]) + ": a 3x4 row-major matrix", glued ? 1 : 2);
    if (which < 4) {
      for (std::size_t i = 0; i < 12; ++i) calib.P[which][i] = v[i];
    } else {
      for (std::size_t i = 0; i < 12; ++i) calib.Tr.m[i] = v[i];
    }
  }
  for (int k = 0; k < 5; ++k)
    if (seen_line[k] == 0)
      throw DataError(source, "file", std::string("a line \"") + keys[k] + ": 12 numbers\"",
                      "none in " + std::to_string(lines.size()) + " lines");
  return calib;
}

KittiCalib read_kitti_calib(const std::string& path) {
  return parse_kitti_calib(detail::read_text_file(path, kMaxTextBytes), path);
}

std::vector<double> parse_kitti_raw_timestamps(const std::string& text, const std::string& source) {
  std::vector<double> times;
  long double first = 0.0L;
  for (const detail::TextLine& line : detail::split_lines(text)) {
    const std::optional<long double> t = parse_timestamp(line.text);
    if (!t)
      throw DataError(source, detail::line_where(line.number), "a timestamp \"YYYY-MM-DD HH:MM:SS.fffffffff\"",
                      line.text.empty() ? std::string("an empty line") : detail::quoted(line.text));
    if (times.empty()) first = *t;
    const double rel = static_cast<double>(*t - first);
    if (!times.empty() && rel < times.back())
      throw DataError(source, detail::line_where(line.number),
                      "a timestamp not before the previous line's (" + number_text(times.back()) + " s after line 1)",
                      number_text(rel) + " s after line 1");
    times.push_back(rel);
  }
  return times;
}

std::vector<double> read_kitti_raw_timestamps(const std::string& path) {
  return parse_kitti_raw_timestamps(detail::read_text_file(path, kMaxTextBytes), path);
}

PointCloud parse_velodyne_bin(std::span<const std::uint8_t> bytes, const std::string& source) {
  const std::size_t n = bytes.size();
  if (n % kVelodynePointBytes != 0) {
    const std::size_t whole = n / kVelodynePointBytes;
    throw DataError(source, "byte " + std::to_string(whole * kVelodynePointBytes),
                    "a size that is a multiple of 16 bytes (points of 4 float32: x, y, z, reflectance)",
                    std::to_string(n) + " bytes: " + std::to_string(whole) + " points and " +
                        std::to_string(n % kVelodynePointBytes) + " trailing bytes");
  }
  PointCloud cloud;
  cloud.xyzr.resize(n / 4);
  if (n > 0) std::memcpy(cloud.xyzr.data(), bytes.data(), n);
  if constexpr (std::endian::native == std::endian::big) {
    for (float& f : cloud.xyzr) {
      std::uint32_t u;
      std::memcpy(&u, &f, 4);
      u = (u >> 24) | ((u >> 8) & 0xff00u) | ((u << 8) & 0xff0000u) | (u << 24);
      std::memcpy(&f, &u, 4);
    }
  }
  return cloud;
}

PointCloud read_velodyne_bin(const std::string& path) {
  return parse_velodyne_bin(detail::read_binary_file(path, kMaxVelodyneBytes), path);
}

}  // namespace fusion
