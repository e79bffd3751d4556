// Weight-file parsing and validation (see weight_file.hpp and docs/weight-format.md).
#include "fusion/weights/weight_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <limits>
#include <sstream>

#include "fusion/weights/crc32.hpp"
#include "fusion/weights/half.hpp"

namespace fusion {
namespace {

// Little-endian field readers over a bounds-checked byte span (the header is checked to be 512
// bytes before any field is read; table entries before their fields are read).
std::uint32_t u32_at(std::span<const std::uint8_t> b, std::size_t off) {
  return std::uint32_t(b[off]) | std::uint32_t(b[off + 1]) << 8 | std::uint32_t(b[off + 2]) << 16 |
         std::uint32_t(b[off + 3]) << 24;
}
std::uint64_t u64_at(std::span<const std::uint8_t> b, std::size_t off) {
  return std::uint64_t(u32_at(b, off)) | std::uint64_t(u32_at(b, off + 4)) << 32;
}
float f32_at(std::span<const std::uint8_t> b, std::size_t off) {
  const std::uint32_t v = u32_at(b, off);
  float f;
  std::memcpy(&f, &v, 4);
  return f;
}
double f64_at(std::span<const std::uint8_t> b, std::size_t off) {
  const std::uint64_t v = u64_at(b, off);
  double d;
  std::memcpy(&d, &v, 8);
  return d;
}

std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

std::string shape_string(const std::vector<std::size_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

std::string printable(std::span<const std::uint8_t> bytes) {
  std::string s;
  for (std::uint8_t c : bytes) {
    if (c >= 0x20 && c < 0x7f) s += static_cast<char>(c);
    else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      s += buf;
    }
  }
  return "\"" + s + "\"";
}

ModelConfig read_config(std::span<const std::uint8_t> b) {
  ModelConfig c;
  c.kind = static_cast<ModelKind>(u32_at(b, 24));
  c.laser_channels = u32_at(b, 48);
  c.laser_length = u32_at(b, 52);
  c.camera_channels = u32_at(b, 60);
  c.camera_height = u32_at(b, 64);
  c.camera_width = u32_at(b, 68);
  c.laser_features = u32_at(b, 76);
  c.camera_features = u32_at(b, 80);
  c.head_hidden = u32_at(b, 84);
  c.laser_scale = f32_at(b, 88);
  for (std::size_t j = 0; j < 3; ++j) {
    c.camera_mean[j] = f32_at(b, 92 + 4 * j);
    c.camera_std[j] = f32_at(b, 104 + 4 * j);
  }
  c.rotation = {u32_at(b, 116), f64_at(b, 120), f64_at(b, 128)};
  c.translation = {u32_at(b, 136), f64_at(b, 144), f64_at(b, 152)};
  for (std::size_t i = 0; i < kLaserConvCount; ++i) {
    const std::size_t o = 160 + 20 * i;
    c.laser_convs[i] = {u32_at(b, o), u32_at(b, o + 4), u32_at(b, o + 8), u32_at(b, o + 12), u32_at(b, o + 16)};
  }
  for (std::size_t i = 0; i < kCameraConvCount; ++i) {
    const std::size_t o = 280 + 16 * i;
    c.camera_convs[i] = {u32_at(b, o), u32_at(b, o + 4), u32_at(b, o + 8), u32_at(b, o + 12)};
  }
  return c;
}

}  // namespace

WeightFileError::WeightFileError(const std::string& source, const std::string& field, const std::string& expected,
                                 const std::string& found)
    : std::runtime_error(source + ": " + field + ": expected " + expected + ", found " + found), field_(field) {}

std::size_t TensorInfo::elements() const {
  std::size_t n = 1;
  for (std::size_t d : shape) n *= d;
  return n;
}

const std::vector<float>& WeightFile::values(const std::string& name) const { return values_.at(name); }

std::string WeightFile::dtype_summary() const {
  bool f32 = false, f16 = false;
  for (const TensorInfo& t : tensors_) (t.dtype == TensorDtype::f32 ? f32 : f16) = true;
  return f32 && f16 ? "f32+f16" : f16 ? "f16" : "f32";
}

WeightFile WeightFile::load(const std::string& path, const ParseOptions& options) {
  // Mapped, not read: the bytes are checked and converted straight from the page cache.
  // O_NONBLOCK: a FIFO given as the path must not block the open; no effect on a regular file.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw WeightFileError(path, "file", "a readable weight file", std::string("cannot open (") + std::strerror(errno) + ")");
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw WeightFileError(path, "file", "a regular file", "something else");
  }
  const std::size_t size = static_cast<std::size_t>(st.st_size);
  if (size == 0) {
    ::close(fd);
    return parse({}, path, options);
  }
  void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (map == MAP_FAILED) throw WeightFileError(path, "file", "a mappable file", std::string("mmap failed (") + std::strerror(errno) + ")");
  struct Unmap {
    void* p;
    std::size_t n;
    ~Unmap() { ::munmap(p, n); }
  } unmap{map, size};
  return parse({static_cast<const std::uint8_t*>(map), size}, path, options);
}

WeightFile WeightFile::parse(std::span<const std::uint8_t> b, const std::string& source, const ParseOptions& options) {
  auto fail = [&](const std::string& field, const std::string& expected, const std::string& found) {
    throw WeightFileError(source, field, expected, found);
  };
  const std::uint64_t actual = b.size();
  if (actual < 16) fail("header", "at least 512 bytes", std::to_string(actual) + " bytes (truncated)");
  if (std::memcmp(b.data(), kWeightMagic, 8) != 0)
    fail("magic (byte 0)", "\"FUSIONWT\"", printable(b.subspan(0, 8)));
  const std::uint32_t version = u32_at(b, 8);
  if (version != kWeightFormatVersion)
    fail("format_version (byte 8)", std::to_string(kWeightFormatVersion), std::to_string(version));
  if (actual < kWeightHeaderBytes) fail("header", "at least 512 bytes", std::to_string(actual) + " bytes (truncated)");
  const std::uint64_t file_size = u64_at(b, 16);
  if (file_size != actual)
    fail("file_size (byte 16)", std::to_string(file_size) + " bytes as the header says",
         std::to_string(actual) + " bytes" + (actual < file_size ? " (truncated)" : " (trailing bytes)"));
  const std::uint32_t stored_crc = u32_at(b, 12);
  if (options.verify_checksum) {
    const std::uint32_t crc = crc32(b.data() + 16, b.size() - 16);
    if (crc != stored_crc) fail("checksum (byte 12)", hex32(stored_crc) + " as stored", hex32(crc) + " computed over bytes 16..end");
  }
  if (u32_at(b, 140) != 0) fail("reserved (byte 140)", "0", std::to_string(u32_at(b, 140)));
  for (std::size_t off = 424; off < kWeightHeaderBytes; ++off)
    if (b[off] != 0) fail("reserved (byte " + std::to_string(off) + ")", "0", std::to_string(b[off]));

  WeightFile wf;
  wf.source_ = source;
  wf.format_version_ = version;
  wf.checksum_ = stored_crc;
  wf.file_size_ = file_size;
  wf.config_ = read_config(b);
  const std::uint32_t laser_conv_count = u32_at(b, 56), camera_conv_count = u32_at(b, 72);
  const ModelConfig& c = wf.config_;
  if (c.has_laser() && laser_conv_count != kLaserConvCount)
    fail("laser_conv_count (byte 56)", std::to_string(kLaserConvCount), std::to_string(laser_conv_count));
  if (!c.has_laser() && laser_conv_count != 0)
    fail("laser_conv_count (byte 56)", "0 (camera model)", std::to_string(laser_conv_count));
  if (c.has_camera() && camera_conv_count != kCameraConvCount)
    fail("camera_conv_count (byte 72)", std::to_string(kCameraConvCount), std::to_string(camera_conv_count));
  if (!c.has_camera() && camera_conv_count != 0)
    fail("camera_conv_count (byte 72)", "0 (laser model)", std::to_string(camera_conv_count));
  if (const auto problems = validate(c); !problems.empty())
    fail(problems[0].field, problems[0].expected, problems[0].found);

  // Tensor table.
  const std::uint32_t count = u32_at(b, 28);
  const std::uint64_t table_offset = u64_at(b, 32);
  const std::uint64_t data_offset = u64_at(b, 40);
  if (table_offset != kWeightHeaderBytes) fail("table_offset (byte 32)", "512", std::to_string(table_offset));
  const std::vector<TensorSpec> expected = expected_tensors(c);
  if (count != expected.size())
    fail("tensor_count (byte 28)", std::to_string(expected.size()) + " for a " + std::string(model_kind_name(c.kind)) + " model",
         std::to_string(count));
  const std::uint64_t table_end = table_offset + std::uint64_t(count) * kTensorEntryBytes;
  if (data_offset % 64 != 0 || data_offset < table_end || data_offset > file_size)
    fail("data_offset (byte 40)", "a multiple of 64 in [" + std::to_string(table_end) + ", " + std::to_string(file_size) + "]",
         std::to_string(data_offset));
  for (std::uint64_t off = table_end; off < data_offset; ++off)
    if (b[off] != 0) fail("padding (byte " + std::to_string(off) + ")", "0", std::to_string(b[off]));

  for (std::uint32_t i = 0; i < count; ++i) {
    const std::size_t e = table_offset + std::size_t(i) * kTensorEntryBytes;
    const std::string where = "tensor table entry " + std::to_string(i) + " (byte " + std::to_string(e) + ")";
    const auto name_bytes = b.subspan(e, kTensorNameBytes);
    const auto nul = std::find(name_bytes.begin(), name_bytes.end(), std::uint8_t{0});
    if (nul == name_bytes.begin() || nul == name_bytes.end())
      fail(where + " name", "1 to 55 characters, NUL-padded", printable(name_bytes));
    if (std::any_of(nul, name_bytes.end(), [](std::uint8_t ch) { return ch != 0; }))
      fail(where + " name", "NUL padding after the name", printable(name_bytes));
    if (std::any_of(name_bytes.begin(), nul, [](std::uint8_t ch) { return ch < 0x21 || ch > 0x7e; }))
      fail(where + " name", "printable ASCII without spaces", printable(name_bytes.first(std::size_t(nul - name_bytes.begin()))));
    TensorInfo t;
    t.name.assign(name_bytes.begin(), nul);
    const std::string tf = "tensor '" + t.name + "'";
    const std::uint32_t dtype = u32_at(b, e + 56);
    if (dtype != 1 && dtype != 2) fail(tf + " dtype", "1 (f32) or 2 (f16)", std::to_string(dtype));
    t.dtype = static_cast<TensorDtype>(dtype);
    const std::uint32_t ndim = u32_at(b, e + 60);
    if (ndim < 1 || ndim > 4) fail(tf + " ndim", "1..4", std::to_string(ndim));
    std::uint64_t elements = 1;
    for (std::uint32_t d = 0; d < 4; ++d) {
      const std::uint32_t dim = u32_at(b, e + 64 + 4 * d);
      if (d < ndim) {
        if (dim == 0) fail(tf + " dims[" + std::to_string(d) + "]", "> 0", "0");
        elements *= dim;
        if (elements > file_size) fail(tf + " dims", "at most " + std::to_string(file_size) + " elements (the file size)", "more");
        t.shape.push_back(dim);
      } else if (dim != 0) {
        fail(tf + " dims[" + std::to_string(d) + "]", "0 (past ndim)", std::to_string(dim));
      }
    }
    t.offset = u64_at(b, e + 80);
    t.nbytes = u64_at(b, e + 88);
    const std::uint64_t want_bytes = elements * (dtype == 1 ? 4 : 2);
    if (t.nbytes != want_bytes)
      fail(tf + " nbytes", std::to_string(want_bytes) + " (" + shape_string(t.shape) + " of " + (dtype == 1 ? "f32" : "f16") + ")",
           std::to_string(t.nbytes));
    if (t.offset % 64 != 0 || t.offset < data_offset || t.offset > file_size || t.nbytes > file_size - t.offset)
      fail(tf + " offset", "a multiple of 64 with the tensor inside bytes [" + std::to_string(data_offset) + ", " +
                               std::to_string(file_size) + ")",
           std::to_string(t.offset) + " (" + std::to_string(t.nbytes) + " bytes)");
    for (const TensorInfo& other : wf.tensors_)
      if (other.name == t.name) fail(tf, "a unique name", "a second tensor of that name (entry " + std::to_string(i) + ")");
    wf.tensors_.push_back(std::move(t));
  }
  // No two tensors overlap.
  std::vector<const TensorInfo*> by_offset;
  for (const TensorInfo& t : wf.tensors_) by_offset.push_back(&t);
  std::sort(by_offset.begin(), by_offset.end(), [](auto* x, auto* y) { return x->offset < y->offset; });
  for (std::size_t i = 1; i < by_offset.size(); ++i)
    if (by_offset[i - 1]->offset + by_offset[i - 1]->nbytes > by_offset[i]->offset)
      fail("tensor '" + by_offset[i]->name + "' offset", "no overlap with tensor '" + by_offset[i - 1]->name + "' (ends at byte " +
                                                             std::to_string(by_offset[i - 1]->offset + by_offset[i - 1]->nbytes) + ")",
           std::to_string(by_offset[i]->offset));
  // The tensor set of this model kind, with exact shapes.
  for (const TensorSpec& spec : expected) {
    auto it = std::find_if(wf.tensors_.begin(), wf.tensors_.end(), [&](const TensorInfo& t) { return t.name == spec.name; });
    if (it == wf.tensors_.end()) fail("tensor '" + spec.name + "'", "present with shape " + shape_string(spec.shape), "missing");
    if (it->shape != spec.shape)
      fail("tensor '" + spec.name + "' shape", shape_string(spec.shape), shape_string(it->shape));
  }
  for (const TensorInfo& t : wf.tensors_) {
    const bool known = std::any_of(expected.begin(), expected.end(), [&](const TensorSpec& s) { return s.name == t.name; });
    if (!known) fail("tensor '" + t.name + "'", "only the tensors of a " + std::string(model_kind_name(c.kind)) + " model", "an unexpected tensor");
  }
  // Values: convert to f32 and refuse non-finite ones.
  for (const TensorInfo& t : wf.tensors_) {
    std::vector<float> v;
    const std::uint8_t* p = b.data() + t.offset;
    if (t.dtype == TensorDtype::f32) {
      v.resize(t.elements());
      std::memcpy(v.data(), p, v.size() * sizeof(float));  // x86-64 is little-endian, as the file
    } else {
      v.resize(t.elements());
      for (std::size_t i = 0; i < v.size(); ++i) v[i] = half_to_float(std::uint16_t(p[2 * i] | p[2 * i + 1] << 8));
    }
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i]))
        fail("tensor '" + t.name + "' element " + std::to_string(i), "a finite value", std::isnan(v[i]) ? "NaN" : "infinity");
    wf.values_.emplace(t.name, std::move(v));
  }
  return wf;
}

}  // namespace fusion
