// The circle law's evaluation (6.9)-(6.15) over the vehicles one knows:
// formation::Step runs it over the active vehicles, formation::StepLimited
// (communication.cpp) once per vehicle over what that vehicle has heard.
// One copy, so that all-to-all links are the centralised law by construction.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "formation/circle.h"

namespace raven::formation::internal {

struct CircleView {
  Eigen::VectorXd theta_des, e_form, theta_cmd, e_track;
  double bias_raw = 0.0, bias = 0.0, cost = 0.0, g = 0.0;
  int unbiased = -1;  // the vehicle whose command keeps its unbiased slot (CircleConfig::bias_self false), or -1
  // What that vehicle's command moves by instead of f: the offset every
  // vehicle shares, where the bias source counts it (the median slot offset
  // for kSlotOffsets; 0 where the bias is relative to it).
  double unbiased_shift = 0.0;
};

// th_i,des(eta) of (6.9), the slots' phases or 2 pi i / N.
Eigen::VectorXd ThetaDes(const CircleConfig& cfg, const CircleSlots& sl, double eta);

// (6.10) over the ring of the known vehicles (K sorted by index, closing
// over the others), each pair against its slots' phase difference; 0 for
// the vehicles not known.
Eigen::VectorXd RingFormErrors(const Eigen::VectorXd& theta, const Eigen::VectorXd& theta_des,
                               const std::vector<char>& known, bool custom_phase);

// Bias (6.13)-(6.14), commands (6.12), tracking errors (6.11), cost and g
// (6.15) from the phases theta of the known vehicles (other entries unread),
// at `eta` with the bias chart `chart` (the previous bias, from which the
// bias moves at most cfg.bias_rate_radps * dt_s). With nobody known
// (adaptive), the bias stays the chart.
CircleView EvaluateCircle(const CircleConfig& cfg, const CircleSlots& sl, const Eigen::VectorXd& theta,
                          const std::vector<char>& known, double eta, double chart, double dt_s);

}  // namespace raven::formation::internal
