// Dense design tools for the adaptive laws: Lyapunov (4.58)/(3.15) and
// continuous algebraic Riccati (LQR) solvers, and zero-order-hold
// discretisation. Accurate for the sizes used in Raven (up to ~20 states).
#pragma once

#include <Eigen/Dense>

namespace raven::control {

// Solves A^T X + X A + Q = 0 for X (eq. 4.58 with Q given), by Bartels-Stewart
// on the complex Schur form of A. A must have no pair of eigenvalues with
// lambda_i + conj(lambda_j) = 0 (e.g. A Hurwitz); throws std::invalid_argument
// on non-square or mismatched inputs and std::runtime_error if singular.
Eigen::MatrixXd SolveLyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q);

// Relative residual ||A^T X + X A + Q||_F / (2||A||_F||X||_F + ||Q||_F).
double LyapunovResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& X, const Eigen::MatrixXd& Q);

struct CareOptions {
  int max_sign_iterations = 100;      // Newton iterations for the matrix sign function
  double sign_tolerance = 1e-13;      // relative change that stops the sign iteration
  int max_newton_refinements = 10;    // Newton-Kleinman refinement steps after the sign step
  double residual_tolerance = 1e-13;  // relative residual that stops refinement
};

struct CareSummary {
  int sign_iterations = 0;       // iterations taken by the sign function
  int newton_refinements = 0;    // Newton-Kleinman steps taken
  double relative_residual = 0;  // CareResidual() of the returned X
};

// Solves A^T X + X A - X B R^{-1} B^T X + Q = 0 for the stabilising X = X^T >= 0:
// matrix sign function of the Hamiltonian (determinant scaling), then
// Newton-Kleinman refinement. Requires (A,B) stabilisable and no Hamiltonian
// eigenvalue on the imaginary axis; throws std::runtime_error otherwise.
Eigen::MatrixXd SolveCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                          const Eigen::MatrixXd& R, const CareOptions& options = {}, CareSummary* summary = nullptr);

// Relative residual ||Ric(X)||_F / (2||A||_F||X||_F + ||X B R^-1 B^T X||_F + ||Q||_F).
double CareResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                    const Eigen::MatrixXd& R, const Eigen::MatrixXd& X);

// LQR design for xdot = A x + B u, J = int x^T Q x + u^T R u.
struct LqrResult {
  Eigen::MatrixXd X;    // n x n Riccati solution
  Eigen::MatrixXd K_x;  // m x n gain in the thesis sign convention u = K_x x (3.10): K_x = -R^-1 B^T X
  Eigen::MatrixXd A_m;  // n x n closed loop A + B K_x (3.11)
  CareSummary care;     // solver report
};
LqrResult Lqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R);

// Exact zero-order-hold discretisation over dt of xdot = A x + G w:
// x+ = Phi x + Gamma w with Phi = e^{A dt}, Gamma = int_0^dt e^{A s} ds G.
struct Zoh {
  Eigen::MatrixXd Phi;    // n x n
  Eigen::MatrixXd Gamma;  // n x k
};
Zoh DiscretizeZoh(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G, double dt);

}  // namespace raven::control
