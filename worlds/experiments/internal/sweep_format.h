// Number and text helpers of the sweep's files. Internal: included by
// worlds/experiments/sweep_*.cpp only.
#pragma once

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "engine/format.h"

namespace raven::worlds::internal {

// A number as the sweep writes it; "" for a non-finite one.
inline std::string Fmt(double x, const char* f = "%.10g") {
  if (!std::isfinite(x)) return "";
  return engine::FormatNumber(x, f);
}

// `s` without leading and trailing white space.
inline std::string Trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  size_t i = 0;
  while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  return s.substr(i);
}

// A field read back as a number; `dflt` for "" or text that is not one.
inline double NumOr(const std::string& s, double dflt) {
  if (s.empty()) return dflt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return *end ? dflt : v;
}

}  // namespace raven::worlds::internal
