// Camera pre-processing (see camera_image.hpp): PNG decoding through OpenCV imgcodecs and the
// project's own area-averaging resize.
//
// Resize, per axis: output index o covers source interval [o·s, (o+1)·s) with s = in / out; source
// pixel i in it gets weight |[i, i+1) ∩ [o·s, (o+1)·s)| / s. Pass 1 applies the x weights to every
// source row ([H][W][3] -> [H][out_w][3]); pass 2 the y weights ([H][out_w][3] -> [out_h][out_w][3]).
#include "fusion/data/camera_image.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "data/text_lines.hpp"
#include "fusion/data/data_error.hpp"
#include "fusion/model/crc32.hpp"

namespace fusion {

namespace {

constexpr std::uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
constexpr std::size_t kMaxPngBytes = std::size_t{256} << 20;

std::string hex_bytes(std::span<const std::uint8_t> b) {
  std::string s;
  char buf[4];
  for (std::size_t i = 0; i < b.size(); ++i) {
    std::snprintf(buf, sizeof buf, i == 0 ? "%02x" : " %02x", b[i]);
    s += buf;
  }
  return s.empty() ? "no bytes" : s;
}

std::uint32_t be32(std::span<const std::uint8_t> b, std::size_t at) {
  return (std::uint32_t(b[at]) << 24) | (std::uint32_t(b[at + 1]) << 16) | (std::uint32_t(b[at + 2]) << 8) | std::uint32_t(b[at + 3]);
}

std::string chunk_name(std::span<const std::uint8_t> b, std::size_t at) {
  std::string s;
  for (std::size_t i = at; i < at + 4; ++i) s += (b[i] >= 0x20 && b[i] < 0x7f) ? static_cast<char>(b[i]) : '?';
  return "\"" + s + "\"";
}

// Walks the chunks (length, type, data, CRC) before OpenCV sees the bytes, so that a truncated or
// corrupt file gets an error naming the byte offset (and libpng prints nothing): IHDR first, with a
// size within kMaxImagePixels; every chunk inside the file; the CRC of every critical chunk (libpng
// rejects those too; ancillary ones only warn there); IEND present.
std::string size_list(std::span<const ImageSize> sizes) {
  std::string s;
  for (std::size_t i = 0; i < sizes.size(); ++i)
    s += (i == 0 ? "" : i + 1 == sizes.size() ? " or " : ", ") + std::to_string(sizes[i].width) + " x " + std::to_string(sizes[i].height);
  return s;
}

void check_png_structure(std::span<const std::uint8_t> b, const std::string& source, std::span<const ImageSize> accepted) {
  std::size_t at = 8;
  bool first = true;
  while (true) {
    if (b.size() - at < 12)
      throw DataError(source, "byte " + std::to_string(at), first ? "the IHDR chunk" : "another chunk (up to IEND)",
                      "the end of the file after " + std::to_string(b.size()) + " bytes (truncated)");
    const std::uint32_t length = be32(b, at);
    const std::string name = chunk_name(b, at + 4);
    if (length > 0x7fffffffu || b.size() - at - 12 < length)
      throw DataError(source, "byte " + std::to_string(at) + " (chunk " + name + ")",
                      "a chunk of " + std::to_string(length) + " data bytes and its CRC",
                      std::to_string(b.size() - at - 8) + " bytes left in the file (truncated)");
    for (std::size_t i = at + 4; i < at + 8; ++i)
      if (!((b[i] >= 'A' && b[i] <= 'Z') || (b[i] >= 'a' && b[i] <= 'z')))
        throw DataError(source, "byte " + std::to_string(at + 4), "a chunk type of 4 ASCII letters", "chunk " + name + " (corrupt)");
    if (first) {
      if (name != "\"IHDR\"" || length != 13)
        throw DataError(source, "byte 8", "the IHDR chunk (13 bytes) first", "chunk " + name + " of " + std::to_string(length) + " bytes");
      const std::uint64_t w = be32(b, 16), h = be32(b, 20);
      if (w == 0 || h == 0 || w * h > kMaxImagePixels)
        throw DataError(source, "byte 16 (IHDR)", "an image of 1 to " + std::to_string(kMaxImagePixels) + " pixels",
                        std::to_string(w) + " x " + std::to_string(h));
      if (!accepted.empty() && std::find(accepted.begin(), accepted.end(), ImageSize{w, h}) == accepted.end())
        throw DataError(source, "byte 16 (IHDR)", "an image of " + size_list(accepted) + " pixels",
                        std::to_string(w) + " x " + std::to_string(h) + " (not decoded)");
      first = false;
    }
    const bool critical = b[at + 4] >= 'A' && b[at + 4] <= 'Z';
    if (critical) {
      const std::uint32_t stored = be32(b, at + 8 + length);
      const std::uint32_t computed = crc32(b.data() + at + 4, length + 4);
      if (stored != computed) {
        char found[64];
        std::snprintf(found, sizeof found, "0x%08x (the data is corrupt)", stored);
        char expected[64];
        std::snprintf(expected, sizeof expected, "the CRC of its type and data, 0x%08x", computed);
        throw DataError(source, "byte " + std::to_string(at + 8 + length) + " (CRC of chunk " + name + ")", expected, found);
      }
    }
    if (name == "\"IEND\"") return;
    at += 12 + length;
  }
}

}  // namespace

RgbImage decode_png(std::span<const std::uint8_t> bytes, const std::string& source, DecodedFormat* format,
                    std::span<const ImageSize> accepted) {
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kPngSignature, 8) != 0)
    throw DataError(source, "byte 0", "the PNG signature 89 50 4e 47 0d 0a 1a 0a",
                    hex_bytes(bytes.subspan(0, std::min<std::size_t>(8, bytes.size()))));
  check_png_structure(bytes, source, accepted);
  cv::Mat m;
  try {
    const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<std::uint8_t*>(bytes.data()));
    m = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw DataError(source, "file", "a decodable PNG", std::string("an OpenCV error: ") + e.what());
  }
  if (m.empty() || m.dims != 2 || m.rows <= 0 || m.cols <= 0)
    throw DataError(source, "file", "a decodable PNG", "data OpenCV cannot decode (" + std::to_string(bytes.size()) +
                                                           " bytes; truncated or corrupt?)");
  const int depth = m.depth(), channels = m.channels();
  if ((depth != CV_8U && depth != CV_16U) || channels < 1 || channels > 4)
    throw DataError(source, "file", "an 8- or 16-bit PNG with 1 to 4 channels",
                    "OpenCV type depth " + std::to_string(depth) + " with " + std::to_string(channels) + " channels");
  if (std::size_t(m.rows) * std::size_t(m.cols) > kMaxImagePixels)
    throw DataError(source, "file", "at most " + std::to_string(kMaxImagePixels) + " pixels",
                    std::to_string(m.cols) + " x " + std::to_string(m.rows));
  if (format) *format = DecodedFormat{channels, depth == CV_8U ? 8 : 16};

  RgbImage img;
  img.height = static_cast<std::size_t>(m.rows);
  img.width = static_cast<std::size_t>(m.cols);
  img.pixels.resize(img.height * img.width * 3);
  const std::size_t c = static_cast<std::size_t>(channels);
  for (std::size_t y = 0; y < img.height; ++y) {
    std::uint8_t* dst = img.pixels.data() + y * img.width * 3;
    for (std::size_t x = 0; x < img.width; ++x) {
      std::uint8_t v[4];
      if (depth == CV_8U) {
        const std::uint8_t* s = m.ptr<std::uint8_t>(static_cast<int>(y)) + x * c;
        for (std::size_t k = 0; k < c; ++k) v[k] = s[k];
      } else {
        const std::uint16_t* s = m.ptr<std::uint16_t>(static_cast<int>(y)) + x * c;
        for (std::size_t k = 0; k < c; ++k) v[k] = static_cast<std::uint8_t>(s[k] >> 8);
      }
      if (c <= 2) {  // grey (+ alpha): replicate
        dst[3 * x] = dst[3 * x + 1] = dst[3 * x + 2] = v[0];
      } else {       // BGR (+ alpha): swap, drop alpha
        dst[3 * x] = v[2];
        dst[3 * x + 1] = v[1];
        dst[3 * x + 2] = v[0];
      }
    }
  }
  return img;
}

RgbImage read_png(const std::string& path, DecodedFormat* format, std::span<const ImageSize> accepted) {
  return decode_png(detail::read_binary_file(path, kMaxPngBytes), path, format, accepted);
}

ImageSize read_png_size(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path, "file", "a readable PNG file", "it cannot be opened");
  std::uint8_t b[24] = {};
  in.read(reinterpret_cast<char*>(b), sizeof b);
  const std::span<const std::uint8_t> bytes(b, std::size_t(in.gcount()));
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kPngSignature, 8) != 0)
    throw DataError(path, "byte 0", "the PNG signature 89 50 4e 47 0d 0a 1a 0a", hex_bytes(bytes.subspan(0, std::min<std::size_t>(8, bytes.size()))));
  if (bytes.size() < 24 || be32(bytes, 8) != 13 || chunk_name(bytes, 12) != "\"IHDR\"")
    throw DataError(path, "byte 8", "the IHDR chunk (13 bytes) first", bytes.size() < 24 ? "the end of the file (truncated)" : "chunk " + chunk_name(bytes, 12));
  return {be32(bytes, 16), be32(bytes, 20)};
}

}  // namespace fusion
