// Private text and file helpers of the data library (see text_lines.hpp).
#include "data/text_lines.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "fusion/data/data_error.hpp"

namespace fusion::detail {

namespace {

std::size_t checked_size(const std::string& path, std::size_t max_bytes) {
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) throw DataError(path, "file", "an existing file", "no such file");
  if (!std::filesystem::is_regular_file(st))
    throw DataError(path, "file", "a regular file", std::filesystem::is_directory(st) ? "a directory" : "not a regular file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw DataError(path, "file", "a readable file size", ec.message());
  if (size > max_bytes)
    throw DataError(path, "file", "at most " + std::to_string(max_bytes) + " bytes", std::to_string(size) + " bytes");
  return static_cast<std::size_t>(size);
}

template <class Buffer>
Buffer read_all(const std::string& path, std::size_t max_bytes) {
  const std::size_t size = checked_size(path, max_bytes);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path, "file", "a readable file", std::string("cannot open (") + std::strerror(errno) + ")");
  Buffer data(size, 0);
  if (size > 0 && !in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(size)))
    throw DataError(path, "file", std::to_string(size) + " readable bytes", std::to_string(in.gcount()) + " (read error)");
  return data;
}

}  // namespace

std::vector<std::uint8_t> read_binary_file(const std::string& path, std::size_t max_bytes) {
  return read_all<std::vector<std::uint8_t>>(path, max_bytes);
}

std::string read_text_file(const std::string& path, std::size_t max_bytes) { return read_all<std::string>(path, max_bytes); }

bool is_blank(std::string_view line) {
  for (char c : line)
    if (c != ' ' && c != '\t' && c != '\r') return false;
  return true;
}

std::vector<TextLine> split_lines(std::string_view text) {
  std::vector<TextLine> lines;
  std::size_t start = 0, number = 1;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back({number++, line});
    start = end + 1;
  }
  while (!lines.empty() && is_blank(lines.back().text)) lines.pop_back();
  return lines;
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

bool parse_double(std::string_view field, double& value) {
  if (!field.empty() && field.front() == '+') {
    field.remove_prefix(1);
    if (field.empty() || field.front() == '+' || field.front() == '-') return false;  // "+", "+-1"
  }
  const char* first = field.data();
  const char* last = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(first, last, value);
  return ec == std::errc() && ptr == last;
}

std::string quoted(std::string_view field) {
  std::string out = "\"";
  const std::size_t limit = 40;
  for (std::size_t i = 0; i < field.size() && i < limit; ++i) {
    const unsigned char c = static_cast<unsigned char>(field[i]);
    if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\') {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  if (field.size() > limit) out += "...";
  out += "\"";
  return out;
}

std::string line_where(std::size_t line) { return "line " + std::to_string(line); }
std::string field_where(std::size_t line, std::size_t field) {
  return "line " + std::to_string(line) + ", field " + std::to_string(field);
}

std::vector<double> parse_finite_numbers(const std::string& file, const TextLine& line,
                                         const std::vector<std::string_view>& fields, std::size_t count,
                                         const std::string& what, std::size_t first_field) {
  if (fields.size() != count) {
    const std::string after = first_field > 1 ? " after the key" : "";
    throw DataError(file, line_where(line.number), std::to_string(count) + " numbers (" + what + ")",
                    fields.empty() && first_field == 1 ? std::string("an empty line")
                                                       : std::to_string(fields.size()) + " fields" + after + " in " +
                                                             quoted(line.text));
  }
  std::vector<double> values(count);
  for (std::size_t k = 0; k < count; ++k) {
    double v = 0.0;
    if (!parse_double(fields[k], v))
      throw DataError(file, field_where(line.number, first_field + k), "a number", quoted(fields[k]));
    if (!std::isfinite(v))
      throw DataError(file, field_where(line.number, first_field + k), "a finite number", quoted(fields[k]));
    values[k] = v;
  }
  return values;
}

}  // namespace fusion::detail
