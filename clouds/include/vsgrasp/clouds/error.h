#pragma once
// The one exception type vsgrasp throws for bad input, bad configuration and
// failed devices. Its message always names the file, field or device at fault,
// so a command-line front end can print it as it is and exit non-zero.
#include <stdexcept>
#include <string>

namespace vsgrasp {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace vsgrasp
