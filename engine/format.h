// Numbers as text, the one formatter of the project: printf semantics, so
// that tables, CSV files, plot scripts and messages print a number the same
// way wherever they come from.
#pragma once

#include <cstdio>
#include <string>

namespace raven::engine {

// `v` through a printf format with one double conversion, e.g. "%.10g".
inline std::string FormatNumber(double v, const char* fmt) {
  char b[64];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}
// `digits` after the decimal point ("%.*f").
inline std::string Fixed(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}
// `digits` significant digits ("%.*g"; what std::ostream prints with that precision).
inline std::string Significant(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

}  // namespace raven::engine
