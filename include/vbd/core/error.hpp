/// \file
/// Error types. Bad input is reported with an exception that names what was wrong and where.
#pragma once

#include <stdexcept>
#include <string>

namespace vbd {

/// Malformed or out-of-range input: meshes, materials, settings, files.
class InvalidInput : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace vbd
