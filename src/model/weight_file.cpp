// Weight-file parsing and validation (see weight_file.hpp and docs/weight-format.md).
#include "fusion/model/weight_file.hpp"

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

#include "fusion/model/crc32.hpp"
#include "fusion/model/half.hpp"
#include "fusion/model/weight_layout.hpp"

namespace fusion {
namespace {

namespace wl = weight_layout;
namespace hdr = weight_layout::header;
namespace ent = weight_layout::entry;
using wl::get_f32;
using wl::get_f64;
using wl::get_u32;
using wl::get_u64;

// "NAME (byte OFFSET)": how errors name a header field.
std::string at_byte(const char* name, const wl::Field& f, std::size_t base = 0) {
  return std::string(name) + " (byte " + std::to_string(base + f.offset) + ")";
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
  c.kind = static_cast<ModelKind>(get_u32(b, hdr::model_kind));
  c.laser_channels = get_u32(b, hdr::laser_channels);
  c.laser_length = get_u32(b, hdr::laser_length);
  c.camera_channels = get_u32(b, hdr::camera_channels);
  c.camera_height = get_u32(b, hdr::camera_height);
  c.camera_width = get_u32(b, hdr::camera_width);
  c.laser_features = get_u32(b, hdr::laser_features);
  c.camera_features = get_u32(b, hdr::camera_features);
  c.head_hidden = get_u32(b, hdr::head_hidden);
  c.laser_scale = get_f32(b, hdr::laser_scale);
  for (std::size_t j = 0; j < 3; ++j) {
    c.camera_mean[j] = get_f32(b, hdr::camera_mean, j);
    c.camera_std[j] = get_f32(b, hdr::camera_std, j);
  }
  c.rotation = {get_u32(b, hdr::rotation_classes), get_f64(b, hdr::rotation_lo), get_f64(b, hdr::rotation_width)};
  c.translation = {get_u32(b, hdr::translation_classes), get_f64(b, hdr::translation_lo), get_f64(b, hdr::translation_width)};
  for (std::size_t i = 0; i < kLaserConvCount; ++i) {
    auto v = [&](std::size_t k) { return get_u32(b, hdr::laser_convs, 5 * i + k); };
    c.laser_convs[i] = {v(0), v(1), v(2), v(3), v(4)};
  }
  for (std::size_t i = 0; i < kCameraConvCount; ++i) {
    auto v = [&](std::size_t k) { return get_u32(b, hdr::camera_convs, 4 * i + k); };
    c.camera_convs[i] = {v(0), v(1), v(2), v(3)};
  }
  for (std::size_t j = 0; j < c.camera_activation_ranges.size(); ++j)
    c.camera_activation_ranges[j] = get_f32(b, hdr::camera_activation_ranges, j);
  c.translation_prior = get_u32(b, hdr::translation_prior) != 0;  // 0 or 1: read_checked_config
  return c;
}
static_assert(hdr::laser_convs.count == 5 * kLaserConvCount && hdr::camera_convs.count == 4 * kCameraConvCount);
static_assert(hdr::camera_activation_ranges.count == ModelConfig{}.camera_activation_ranges.size());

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

namespace {

// Throws the WeightFileError naming the source, the field, what was expected and what was found.
struct Fail {
  const std::string& source;
  [[noreturn]] void operator()(const std::string& field, const std::string& expected, const std::string& found) const {
    throw WeightFileError(source, field, expected, found);
  }
};

// Header size, magic, version, file size, checksum, reserved bytes.
void check_frame(std::span<const std::uint8_t> b, const Fail& fail, const ParseOptions& options) {
  const std::uint64_t actual = b.size();
  const std::string header_size = "at least " + std::to_string(kWeightHeaderBytes) + " bytes";
  if (actual < hdr::file_size.offset) fail("header", header_size, std::to_string(actual) + " bytes (truncated)");
  if (std::memcmp(b.data() + hdr::magic.offset, kWeightMagic, hdr::magic.count) != 0)
    fail(at_byte("magic", hdr::magic), "\"FUSIONWT\"", printable(b.subspan(hdr::magic.offset, hdr::magic.count)));
  const std::uint32_t version = get_u32(b, hdr::format_version);
  if (version < wl::oldest_format_version || version > kWeightFormatVersion)
    fail(at_byte("format_version", hdr::format_version),
         std::to_string(wl::oldest_format_version) + ".." + std::to_string(kWeightFormatVersion), std::to_string(version));
  if (actual < kWeightHeaderBytes) fail("header", header_size, std::to_string(actual) + " bytes (truncated)");
  const std::uint64_t file_size = get_u64(b, hdr::file_size);
  if (file_size != actual)
    fail(at_byte("file_size", hdr::file_size), std::to_string(file_size) + " bytes as the header says",
         std::to_string(actual) + " bytes" + (actual < file_size ? " (truncated)" : " (trailing bytes)"));
  const std::uint32_t stored_crc = get_u32(b, hdr::checksum);
  if (options.verify_checksum) {
    const std::size_t from = hdr::checksum.end();  // the CRC covers everything after itself
    const std::uint32_t crc = crc32(b.data() + from, b.size() - from);
    if (crc != stored_crc)
      fail(at_byte("checksum", hdr::checksum), hex32(stored_crc) + " as stored",
           hex32(crc) + " computed over bytes " + std::to_string(from) + "..end");
  }
  for (std::size_t off = 0; off < kWeightHeaderBytes; ++off)
    if (wl::is_reserved(off) && b[off] != 0) fail("reserved (byte " + std::to_string(off) + ")", "0", std::to_string(b[off]));
  if (version < 2)  // bytes that version 1 reserved
    for (std::size_t off = hdr::camera_activation_ranges.offset; off < hdr::camera_activation_ranges.end(); ++off)
      if (b[off] != 0)
        fail("reserved (byte " + std::to_string(off) + ", format_version 1 has no camera_activation_ranges)", "0",
             std::to_string(b[off]));
  if (version < 3)  // bytes that versions 1 and 2 reserved
    for (std::size_t off = hdr::translation_prior.offset; off < hdr::translation_prior.end(); ++off)
      if (b[off] != 0)
        fail("reserved (byte " + std::to_string(off) + ", format_version " + std::to_string(version) +
                 " has no translation_prior)",
             "0", std::to_string(b[off]));
}

// The model kind and every size field; they must chain (validate()).
ModelConfig read_checked_config(std::span<const std::uint8_t> b, const Fail& fail) {
  const ModelConfig config = read_config(b);
  const std::uint32_t laser_conv_count = get_u32(b, hdr::laser_conv_count);
  const std::uint32_t camera_conv_count = get_u32(b, hdr::camera_conv_count);
  const ModelConfig& c = config;
  const std::string laser_count_field = at_byte("laser_conv_count", hdr::laser_conv_count);
  const std::string camera_count_field = at_byte("camera_conv_count", hdr::camera_conv_count);
  if (c.has_laser() && laser_conv_count != kLaserConvCount)
    fail(laser_count_field, std::to_string(kLaserConvCount), std::to_string(laser_conv_count));
  if (!c.has_laser() && laser_conv_count != 0) fail(laser_count_field, "0 (camera model)", std::to_string(laser_conv_count));
  if (c.has_camera() && camera_conv_count != kCameraConvCount)
    fail(camera_count_field, std::to_string(kCameraConvCount), std::to_string(camera_conv_count));
  if (!c.has_camera() && camera_conv_count != 0) fail(camera_count_field, "0 (laser model)", std::to_string(camera_conv_count));
  if (const std::uint32_t prior = get_u32(b, hdr::translation_prior); prior > 1)
    fail(at_byte("translation_prior", hdr::translation_prior),
         "0 (soft decoding) or 1 (the file holds head_translation.log_prior)", std::to_string(prior));
  if (const auto problems = validate(c); !problems.empty())
    fail(problems[0].field, problems[0].expected, problems[0].found);

  return config;
}

// The tensor table: names, dtypes, shapes, offsets, alignment, no overlaps. [tensor_count] entries.
std::vector<TensorInfo> read_table(std::span<const std::uint8_t> b, const Fail& fail, const ModelConfig& c) {
  // Tensor table.
  const std::uint32_t count = get_u32(b, hdr::tensor_count);
  const std::uint64_t table_offset = get_u64(b, hdr::table_offset);
  const std::uint64_t data_offset = get_u64(b, hdr::data_offset);
  if (table_offset != kWeightHeaderBytes)
    fail(at_byte("table_offset", hdr::table_offset), std::to_string(kWeightHeaderBytes), std::to_string(table_offset));
  const std::vector<TensorSpec> expected = expected_tensors(c);
  const std::uint64_t file_size = get_u64(b, hdr::file_size);
  if (count != expected.size())
    fail(at_byte("tensor_count", hdr::tensor_count), std::to_string(expected.size()) + " for a " + std::string(model_kind_name(c.kind)) + " model",
         std::to_string(count));
  const std::uint64_t table_end = table_offset + std::uint64_t(count) * kTensorEntryBytes;
  if (data_offset % wl::alignment != 0 || data_offset < table_end || data_offset > file_size)
    fail(at_byte("data_offset", hdr::data_offset), "a multiple of " + std::to_string(wl::alignment) + " in [" + std::to_string(table_end) + ", " + std::to_string(file_size) + "]",
         std::to_string(data_offset));
  for (std::uint64_t off = table_end; off < data_offset; ++off)
    if (b[off] != 0) fail("padding (byte " + std::to_string(off) + ")", "0", std::to_string(b[off]));

  std::vector<TensorInfo> tensors;
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::size_t e = table_offset + std::size_t(i) * kTensorEntryBytes;
    const std::string where = "tensor table entry " + std::to_string(i) + " (byte " + std::to_string(e) + ")";
    const auto name_bytes = b.subspan(e + ent::name.offset, ent::name.count);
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
    const std::uint32_t dtype = get_u32(b, ent::dtype, 0, e);
    if (dtype != 1 && dtype != 2) fail(tf + " dtype", "1 (f32) or 2 (f16)", std::to_string(dtype));
    t.dtype = static_cast<TensorDtype>(dtype);
    const std::uint32_t ndim = get_u32(b, ent::ndim, 0, e);
    if (ndim < 1 || ndim > ent::dims.count) fail(tf + " ndim", "1.." + std::to_string(ent::dims.count), std::to_string(ndim));
    std::uint64_t elements = 1;
    for (std::uint32_t d = 0; d < ent::dims.count; ++d) {
      const std::uint32_t dim = get_u32(b, ent::dims, d, e);
      if (d < ndim) {
        if (dim == 0) fail(tf + " dims[" + std::to_string(d) + "]", "> 0", "0");
        elements *= dim;
        if (elements > file_size) fail(tf + " dims", "at most " + std::to_string(file_size) + " elements (the file size)", "more");
        t.shape.push_back(dim);
      } else if (dim != 0) {
        fail(tf + " dims[" + std::to_string(d) + "]", "0 (past ndim)", std::to_string(dim));
      }
    }
    t.offset = get_u64(b, ent::offset, 0, e);
    t.nbytes = get_u64(b, ent::nbytes, 0, e);
    const std::uint64_t want_bytes = elements * (dtype == 1 ? 4 : 2);
    if (t.nbytes != want_bytes)
      fail(tf + " nbytes", std::to_string(want_bytes) + " (" + shape_string(t.shape) + " of " + (dtype == 1 ? "f32" : "f16") + ")",
           std::to_string(t.nbytes));
    if (t.offset % wl::alignment != 0 || t.offset < data_offset || t.offset > file_size || t.nbytes > file_size - t.offset)
      fail(tf + " offset", "a multiple of " + std::to_string(wl::alignment) + " with the tensor inside bytes [" + std::to_string(data_offset) + ", " +
                               std::to_string(file_size) + ")",
           std::to_string(t.offset) + " (" + std::to_string(t.nbytes) + " bytes)");
    for (const TensorInfo& other : tensors)
      if (other.name == t.name) fail(tf, "a unique name", "a second tensor of that name (entry " + std::to_string(i) + ")");
    tensors.push_back(std::move(t));
  }
  // No two tensors overlap.
  std::vector<const TensorInfo*> by_offset;
  for (const TensorInfo& t : tensors) by_offset.push_back(&t);
  std::sort(by_offset.begin(), by_offset.end(), [](auto* x, auto* y) { return x->offset < y->offset; });
  for (std::size_t i = 1; i < by_offset.size(); ++i)
    if (by_offset[i - 1]->offset + by_offset[i - 1]->nbytes > by_offset[i]->offset)
      fail("tensor '" + by_offset[i]->name + "' offset", "no overlap with tensor '" + by_offset[i - 1]->name + "' (ends at byte " +
                                                             std::to_string(by_offset[i - 1]->offset + by_offset[i - 1]->nbytes) + ")",
           std::to_string(by_offset[i]->offset));
  return tensors;
}

// Exactly the tensors this model kind needs, with their shapes.
void check_tensor_set(const std::vector<TensorInfo>& tensors, const Fail& fail, const ModelConfig& c) {
  // The tensor set of this model kind, with exact shapes.
  const std::vector<TensorSpec> expected = expected_tensors(c);
  for (const TensorSpec& spec : expected) {
    auto it = std::find_if(tensors.begin(), tensors.end(), [&](const TensorInfo& t) { return t.name == spec.name; });
    if (it == tensors.end()) fail("tensor '" + spec.name + "'", "present with shape " + shape_string(spec.shape), "missing");
    if (it->shape != spec.shape)
      fail("tensor '" + spec.name + "' shape", shape_string(spec.shape), shape_string(it->shape));
  }
  for (const TensorInfo& t : tensors) {
    const bool known = std::any_of(expected.begin(), expected.end(), [&](const TensorSpec& s) { return s.name == t.name; });
    if (!known) fail("tensor '" + t.name + "'", "only the tensors of a " + std::string(model_kind_name(c.kind)) + " model", "an unexpected tensor");
  }
}

// Every value converted to f32; a non-finite one is refused.
std::map<std::string, std::vector<float>> read_values(std::span<const std::uint8_t> b, const Fail& fail,
                                                      const std::vector<TensorInfo>& tensors) {
  std::map<std::string, std::vector<float>> out;
  // Values: convert to f32 and refuse non-finite ones.
  for (const TensorInfo& t : tensors) {
    std::vector<float> v;
    const std::uint8_t* p = b.data() + t.offset;
    if (t.dtype == TensorDtype::f32) {
      v.resize(t.elements());
      std::memcpy(v.data(), p, v.size() * sizeof(float));  // x86-64 and aarch64 Linux are little-endian, as the file
    } else {
      v.resize(t.elements());
      for (std::size_t i = 0; i < v.size(); ++i) v[i] = half_to_float(std::uint16_t(p[2 * i] | p[2 * i + 1] << 8));
    }
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i]))
        fail("tensor '" + t.name + "' element " + std::to_string(i), "a finite value", std::isnan(v[i]) ? "NaN" : "infinity");
    out.emplace(t.name, std::move(v));
  }
  return out;
}

// head_translation.log_prior, when present: the log of a distribution (every value <= 0, and the
// exponentials sum to 1 within the rounding of an f16 file).
void check_log_prior(const std::map<std::string, std::vector<float>>& values, const Fail& fail) {
  const auto it = values.find("head_translation.log_prior");
  if (it == values.end()) return;
  double sum = 0.0;
  for (std::size_t i = 0; i < it->second.size(); ++i) {
    const float v = it->second[i];
    if (v > 0.0f)
      fail("tensor 'head_translation.log_prior' element " + std::to_string(i), "a log probability (<= 0)", std::to_string(v));
    sum += std::exp(double(v));
  }
  if (!(std::fabs(sum - 1.0) <= kLogPriorSumTolerance))
    fail("tensor 'head_translation.log_prior'", "exponentials summing to 1 (within " + std::to_string(kLogPriorSumTolerance) + ")",
         "a sum of " + std::to_string(sum));
}

}  // namespace

WeightFile WeightFile::parse(std::span<const std::uint8_t> b, const std::string& source, const ParseOptions& options) {
  const Fail fail{source};
  check_frame(b, fail, options);
  WeightFile wf;
  wf.source_ = source;
  wf.format_version_ = get_u32(b, hdr::format_version);
  wf.checksum_ = get_u32(b, hdr::checksum);
  wf.file_size_ = get_u64(b, hdr::file_size);
  wf.config_ = read_checked_config(b, fail);
  wf.tensors_ = read_table(b, fail, wf.config_);
  check_tensor_set(wf.tensors_, fail, wf.config_);
  wf.values_ = read_values(b, fail, wf.tensors_);
  check_log_prior(wf.values_, fail);
  return wf;
}

}  // namespace fusion
