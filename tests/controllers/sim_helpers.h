// Closed-loop helper for the controller tests: one law on a DelayedPlantSim.
#pragma once

#include <functional>

#include "controllers/adaptive.h"
#include "controllers/plant.h"

namespace raven::control::testing {

struct Loop {
  AdaptiveConfig config;
  AdaptiveModel model;
  AdaptiveState state;
  DelayedPlantSim sim;
  DelayedPlantSim::State plant;
  Loop(const AdaptiveConfig& c, const DelayedPlant& nominal, const PlantTruth& truth, const Eigen::MatrixXd& K_x,
       double dT, const Eigen::VectorXd& x0)
      : config(c),
        model(CompileAdaptive(c, nominal, K_x, dT)),
        state(MakeState(c, model, x0)),
        sim(nominal, truth, dT),
        plant(sim.initial_state(x0)) {}
  // One step with reference r; returns the control issued.
  Eigen::VectorXd step(const Eigen::VectorXd& r) {
    Eigen::VectorXd u(model.m);
    Update(config, model, state, plant.x, r, model.dT, u);
    sim.step(plant, u, r);
    return u;
  }
};

inline Eigen::MatrixXd Mat(std::initializer_list<std::initializer_list<double>> rows) {
  Eigen::MatrixXd M(rows.size(), rows.begin()->size());
  Eigen::Index i = 0;
  for (auto& r : rows) {
    Eigen::Index j = 0;
    for (double v : r) M(i, j++) = v;
    ++i;
  }
  return M;
}

// Two-input plant of the open-loop law tests: a stable, coupled A, B = B_c = C = I.
inline DelayedPlant TwoInputPlant(double tau) {
  DelayedPlant P;
  P.A = Mat({{-1.0, 0.5}, {0.0, -2.0}});
  P.B = Eigen::MatrixXd::Identity(2, 2);
  P.B_c = Eigen::MatrixXd::Identity(2, 2);
  P.C = Eigen::MatrixXd::Identity(2, 2);
  P.tau = tau;
  return P;
}

// Scalar plant xdot = a x + Lambda (u + k_pert x) + r(t - tau).
inline DelayedPlant ScalarPlant(double tau, double a = 1.0) {
  DelayedPlant P;
  P.A = Mat({{a}});
  P.B = Mat({{1.0}});
  P.B_c = Mat({{1.0}});
  P.C = Mat({{1.0}});
  P.tau = tau;
  return P;
}

}  // namespace raven::control::testing
