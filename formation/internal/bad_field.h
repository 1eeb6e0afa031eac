// The configurations' validate() helpers: an error message that starts
// with the field's name and a colon (formation/README.md, API), so the
// scenario loader can put the file and line before it.
#pragma once

#include <cstdio>
#include <stdexcept>
#include <string>

namespace raven::formation::internal {

[[noreturn]] inline void Bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument(field + ": " + why);
}

// A number as %g writes it.
inline std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace raven::formation::internal
