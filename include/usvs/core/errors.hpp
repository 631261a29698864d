#pragma once
#include <stdexcept>
#include <string>

namespace usvs::core {

/// Bad input: an unreadable or malformed file, a malformed pose, an open mesh, a plane that
/// misses the object. The message names what and where; the CLI prints it as one line and
/// exits with status 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace usvs::core
