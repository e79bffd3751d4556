// Private helpers of the data library: whole-file reads with a size limit, splitting text into
// numbered lines and whitespace-separated fields, strict number parsing, and quoting what was found
// for an error message. Every failure is a DataError naming the file and the line or field.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace fusion::detail {

// The whole file; DataError if it is missing, not a regular file, unreadable or over `max_bytes`.
std::vector<std::uint8_t> read_binary_file(const std::string& path, std::size_t max_bytes);
std::string read_text_file(const std::string& path, std::size_t max_bytes);

struct TextLine {
  std::size_t number = 0;  // 1-based
  std::string_view text;   // without the line ending (\n or \r\n)
};
// Every line, numbered; trailing lines that hold only whitespace are dropped (a final newline or
// blank lines at the end are fine), blank lines before the last non-blank one are kept.
std::vector<TextLine> split_lines(std::string_view text);
// Fields separated by spaces and tabs.
std::vector<std::string_view> split_fields(std::string_view line);
bool is_blank(std::string_view line);

// Strict: the whole field must be a number (an optional leading '+' is accepted); inf and nan parse
// (the callers reject them with their own message).
bool parse_double(std::string_view field, double& value);

// `field` quoted for an error message, cut to 40 characters, non-printable bytes as \xNN.
std::string quoted(std::string_view field);

// `fields` (taken from `line`) as `count` finite numbers; throws DataError(file, "line N[, field K]",
// ...). `first_field` is the 1-based field number of fields[0] on the line (2 after a "KEY:" field).
std::vector<double> parse_finite_numbers(const std::string& file, const TextLine& line,
                                         const std::vector<std::string_view>& fields, std::size_t count,
                                         const std::string& what, std::size_t first_field = 1);

std::string line_where(std::size_t line);
std::string field_where(std::size_t line, std::size_t field);  // field 1-based

}  // namespace fusion::detail
