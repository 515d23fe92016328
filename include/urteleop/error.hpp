#pragma once
// The one base of every error urteleop throws, so that a caller can catch them all at once and
// tell them from the standard library's. Each layer derives its own kind (config::ConfigError,
// device::SpecError, sim::ServerError, ...); what() always names what was wrong and where.

#include <stdexcept>

namespace urteleop {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace urteleop
