// The parameter search shared by the tuner (f16.cpp) and the margin
// candidates (f16_margin.cpp): NLopt LN_BOBYQA on log10 of each free
// parameter within ParameterBounds(). Internal to raven_f16.
#pragma once

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <nlopt.hpp>

#include "worlds/experiments/f16/f16.h"

namespace raven::f16 {

// A start point and its box, in log10 of each parameter.
struct LogBox {
  std::vector<double> x, lb, ub;
};

// The box of `names` with the start point taken from `start` (else
// `defaults`), clamped into the box.
inline LogBox MakeLogBox(const std::vector<std::string>& names, const std::map<std::string, double>& start,
                         const std::map<std::string, double>& defaults) {
  LogBox b;
  b.x.resize(names.size());
  b.lb.resize(names.size());
  b.ub.resize(names.size());
  for (size_t i = 0; i < names.size(); ++i) {
    std::tie(b.lb[i], b.ub[i]) = ParameterBounds(names[i]);
    const auto it = start.find(names[i]);
    b.x[i] = std::clamp(std::log10(it != start.end() ? it->second : defaults.at(names[i])), b.lb[i], b.ub[i]);
  }
  return b;
}

// Parameter values from a point in log10.
inline std::map<std::string, double> FromLog10(const std::vector<std::string>& names, const double* v, size_t n) {
  std::map<std::string, double> p;
  for (size_t i = 0; i < n; ++i) p[names[i]] = std::pow(10.0, v[i]);
  return p;
}

// Sets an LN_BOBYQA optimiser's box, objective and evaluation budget; the
// first step is one decade, the x tolerance 1e-3 decades.
inline void ConfigureBobyqa(nlopt::opt& o, const LogBox& box, nlopt::func objective, void* data, int max_evaluations) {
  o.set_lower_bounds(box.lb);
  o.set_upper_bounds(box.ub);
  o.set_min_objective(objective, data);
  o.set_maxeval(max_evaluations);
  o.set_initial_step(std::vector<double>(box.x.size(), 1.0));  // one decade
  o.set_xtol_abs(1e-3);
}

}  // namespace raven::f16
