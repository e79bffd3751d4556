// Reader of the fusion-v1 weight file (docs/weight-format.md).
//
// `WeightFile::parse` checks everything before anything is used, in this order: header size,
// magic, version, file size, checksum, model kind and every size field (they must chain), the
// tensor table (names, dtypes, shapes, offsets, alignment, overlaps), the tensor set the model
// kind needs with its exact shapes, and finally that every value is finite. The first problem is
// thrown as a WeightFileError naming the file, the field, what was expected and what was found.
// Whatever the bytes, it never crashes, hangs or allocates more than the file's own size allows.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "fusion/model/model_config.hpp"
#include "fusion/model/weight_layout.hpp"

namespace fusion {

// The layout itself (offsets, sizes, version) is weight_layout.def, shared with the Python tools.
inline constexpr char kWeightMagic[8] = {'F', 'U', 'S', 'I', 'O', 'N', 'W', 'T'};
inline constexpr std::uint32_t kWeightFormatVersion = weight_layout::format_version;
inline constexpr std::size_t kWeightHeaderBytes = weight_layout::header_bytes;
inline constexpr std::size_t kTensorEntryBytes = weight_layout::entry_bytes;
inline constexpr std::size_t kTensorNameBytes = weight_layout::entry::name.count;
static_assert(sizeof kWeightMagic == weight_layout::header::magic.count);
// head_translation.log_prior: |sum of exp - 1| allowed (f16 rounds a log of -15 by ~0.008).
inline constexpr double kLogPriorSumTolerance = 0.02;

class WeightFileError : public std::runtime_error {
 public:
  WeightFileError(const std::string& source, const std::string& field, const std::string& expected,
                  const std::string& found);
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

enum class TensorDtype : std::uint32_t { f32 = 1, f16 = 2 };

struct TensorInfo {
  std::string name;
  TensorDtype dtype = TensorDtype::f32;
  std::vector<std::size_t> shape;
  std::uint64_t offset = 0;
  std::uint64_t nbytes = 0;
  std::size_t elements() const;
};

struct ParseOptions {
  bool verify_checksum = true;  // the fuzz target turns it off to reach the deeper checks
};

class WeightFile {
 public:
  // Reads and parses a file; `path` names it in every error.
  static WeightFile load(const std::string& path, const ParseOptions& options = {});
  // Parses bytes already in memory; `source` names them in errors.
  static WeightFile parse(std::span<const std::uint8_t> bytes, const std::string& source,
                          const ParseOptions& options = {});

  const ModelConfig& config() const { return config_; }
  std::uint32_t format_version() const { return format_version_; }
  std::uint32_t checksum() const { return checksum_; }
  std::uint64_t file_size() const { return file_size_; }
  const std::string& source() const { return source_; }
  const std::vector<TensorInfo>& tensors() const { return tensors_; }  // in file order
  // The tensor's values converted to f32; throws std::out_of_range for an unknown name (cannot
  // happen for a name from expected_tensors() once parsed).
  const std::vector<float>& values(const std::string& name) const;
  // The dtypes present: "f32", "f16" or "f32+f16".
  std::string dtype_summary() const;

 private:
  ModelConfig config_;
  std::uint32_t format_version_ = 0, checksum_ = 0;
  std::uint64_t file_size_ = 0;
  std::string source_;
  std::vector<TensorInfo> tensors_;
  std::map<std::string, std::vector<float>> values_;
};

}  // namespace fusion
