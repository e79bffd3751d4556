// The one error type of the data library: a problem with an input file (a KITTI sequence, a scan, an
// image, a pose file, a training cache being written). Like WeightFileError it names the file, where
// in it (a line, a field, a byte offset, or just "file"), what was expected and what was found:
//
//   sequences/00/times.txt: line 12: expected a finite number, found "1.0x3"
//   velodyne/000004.bin: byte 1828448: expected a size that is a multiple of 16 bytes ..., found ...
#pragma once

#include <stdexcept>
#include <string>

namespace fusion {

class DataError : public std::runtime_error {
 public:
  DataError(const std::string& file, const std::string& where, const std::string& expected, const std::string& found);
  const std::string& file() const { return file_; }
  const std::string& where() const { return where_; }

 private:
  std::string file_, where_;
};

}  // namespace fusion
