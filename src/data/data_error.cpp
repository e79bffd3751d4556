// DataError (see data_error.hpp): "FILE: WHERE: expected E, found F".
#include "fusion/data/data_error.hpp"

namespace fusion {

DataError::DataError(const std::string& file, const std::string& where, const std::string& expected,
                     const std::string& found)
    : std::runtime_error(file + ": " + where + ": expected " + expected + ", found " + found), file_(file), where_(where) {}

}  // namespace fusion
