// Numbers as text, the one formatter of the project: printf semantics, so
// that tables, CSV files, plot scripts and messages print a number the same
// way wherever they come from.
#pragma once

#include <charconv>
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
// Significant(v, digits) appended to `out`, without a temporary string: the
// text printf's %.*g writes (std::to_chars with a precision is specified
// so), at a tenth of its cost, for the files written a number at a time
// (timeseries.csv, plot scripts' datablocks).
inline void AppendSignificant(std::string& out, double v, int digits) {
  char b[64];
  const std::to_chars_result r = std::to_chars(b, b + sizeof b, v, std::chars_format::general, digits);
  out.append(b, r.ptr);
}

}  // namespace raven::engine
