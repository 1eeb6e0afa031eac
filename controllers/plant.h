// Linear plants with a known input delay, eqs. (4.17)-(4.24), and an exact
// zero-order-hold simulator for them (used by the F-16 benchmark and tests).
#pragma once

#include <Eigen/Dense>

namespace raven::control {

// Extended open-loop plant xdot = A x + B Lambda u(t - tau) + B_c r(t - tau),
// y = C x (4.21)-(4.23). Nominal model: Lambda = I.
struct DelayedPlant {
  Eigen::MatrixXd A;    // n x n extended state matrix
  Eigen::MatrixXd B;    // n x m input matrix
  Eigen::MatrixXd B_c;  // n x q reference matrix
  Eigen::MatrixXd C;    // q x n controlled output
  double tau = 0.0;     // s, known input delay (>= 0)

  Eigen::Index n() const { return A.rows(); }
  Eigen::Index m() const { return B.cols(); }
  Eigen::Index q() const { return B_c.cols(); }
  // Throws std::invalid_argument naming the field on inconsistent shapes.
  void validate() const;
};

// Augments xdot_p = A_p x_p + B_p Lambda u(t - tau), y = C_p x_p with the
// integrated output error e_yI' = y - r(t - tau): A = [A_p 0; C_p 0],
// B = [B_p; 0], B_c = [0; -I], C = [C_p 0] (4.20)-(4.23).
DelayedPlant AugmentOutputIntegral(const Eigen::MatrixXd& A_p, const Eigen::MatrixXd& B_p, const Eigen::MatrixXd& C_p,
                                   double tau);

// The true (uncertain) plant for simulation:
// xdot = (A + B Lambda K_pert) x + B Lambda u(t - tau) + B_c r(t - tau),
// i.e. the matched uncertainty of (4.77) (K_pert acts on the current state).
struct PlantTruth {
  Eigen::MatrixXd Lambda;  // m x m, diagonal effectiveness (1 = healthy)
  Eigen::MatrixXd K_pert;  // m x n, matched state uncertainty (zero if none)
};

// Exact ZOH simulator at step dT: x_{k+1} = Phi x_k + Gu u_{k-p} + Gr r_{k-p}, p = tau/dT.
// Inputs and references issued before t = 0 are zero.
class DelayedPlantSim {
 public:
  struct State {
    Eigen::VectorXd x;       // n, extended state at the current step
    Eigen::MatrixXd u_hist;  // m x (p+1) ring of issued inputs
    Eigen::MatrixXd r_hist;  // q x (p+1) ring of issued references
    long step = 0;           // steps taken
  };
  DelayedPlantSim(const DelayedPlant& nominal, const PlantTruth& truth, double dT);
  State initial_state(const Eigen::VectorXd& x0) const;
  // Issues u_k, r_k at the current step and advances the plant by dT.
  void step(State& s, const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& r) const;
  Eigen::Index delay_steps() const { return p_; }
  const Eigen::MatrixXd& A_true() const { return A_true_; }
  const Eigen::MatrixXd& B_true() const { return B_true_; }

 private:
  Eigen::MatrixXd A_true_, B_true_, Phi_, Gu_, Gr_;
  Eigen::Index p_ = 0;
};

// tau / dT as an integer; throws std::invalid_argument naming `field` unless tau
// is a non-negative multiple of dT (relative tolerance 1e-9).
Eigen::Index DelaySteps(double tau, double dT, const char* field = "tau");

}  // namespace raven::control
