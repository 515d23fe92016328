#pragma once
// The one error type of configuration reading, apart from the YAML reader so that layers can
// name it without pulling in yaml-cpp.

#include "urteleop/error.hpp"

#include <stdexcept>

namespace urteleop::config {

/// A bad configuration file or value; what() names file:line and the key.
struct ConfigError : Error {
  using Error::Error;
};

}  // namespace urteleop::config
