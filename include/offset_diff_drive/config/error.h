// The one exception every configuration check throws (config/schema.h, params.h and the modules'
// validate() functions), so that a process catches one type and exits 2 with its message.
#pragma once

#include <stdexcept>

namespace odd::config {

/// Thrown for any invalid parameter or configuration value; the message names the key and value.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace odd::config
