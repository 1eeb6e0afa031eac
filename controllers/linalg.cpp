#include "controllers/linalg.h"

#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>

#include <unsupported/Eigen/MatrixFunctions>

namespace raven::control {
namespace {

void RequireSquare(const Eigen::MatrixXd& M, const char* name) {
  if (M.rows() != M.cols() || M.rows() == 0)
    throw std::invalid_argument(std::string(name) + " must be square and non-empty, got " + std::to_string(M.rows()) +
                                "x" + std::to_string(M.cols()));
}

void RequireShape(const Eigen::MatrixXd& M, Eigen::Index r, Eigen::Index c, const char* name) {
  if (M.rows() != r || M.cols() != c)
    throw std::invalid_argument(std::string(name) + " must be " + std::to_string(r) + "x" + std::to_string(c) +
                                ", got " + std::to_string(M.rows()) + "x" + std::to_string(M.cols()));
}

Eigen::MatrixXd RiccatiMap(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G, const Eigen::MatrixXd& Q,
                           const Eigen::MatrixXd& X) {
  return A.transpose() * X + X * A - X * G * X + Q;
}

}  // namespace

Eigen::MatrixXd SolveLyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q) {
  RequireSquare(A, "A");
  RequireShape(Q, A.rows(), A.rows(), "Q");
  const Eigen::Index n = A.rows();
  // Bartels-Stewart: A = U T U^H, Y = U^H X U solves T^H Y + Y T = -U^H Q U.
  Eigen::ComplexSchur<Eigen::MatrixXd> schur(A);
  const Eigen::MatrixXcd& T = schur.matrixT();
  const Eigen::MatrixXcd& U = schur.matrixU();
  const Eigen::MatrixXcd C = U.adjoint() * Q.cast<std::complex<double>>() * U;
  const Eigen::MatrixXcd TH = T.adjoint();
  Eigen::MatrixXcd Y(n, n);
  const double scale = A.norm() + 1.0;
  for (Eigen::Index j = 0; j < n; ++j) {
    Eigen::VectorXcd rhs = -C.col(j);
    for (Eigen::Index k = 0; k < j; ++k) rhs -= T(k, j) * Y.col(k);
    Eigen::MatrixXcd M = TH;
    M.diagonal().array() += T(j, j);
    if (M.diagonal().cwiseAbs().minCoeff() < 1e-14 * scale)
      throw std::runtime_error("solve_lyapunov: A has eigenvalues lambda_i + conj(lambda_j) = 0");
    Y.col(j) = M.triangularView<Eigen::Lower>().solve(rhs);
  }
  Eigen::MatrixXd X = (U * Y * U.adjoint()).real();
  return 0.5 * (X + X.transpose());
}

double LyapunovResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& X, const Eigen::MatrixXd& Q) {
  const double num = (A.transpose() * X + X * A + Q).norm();
  const double den = 2.0 * A.norm() * X.norm() + Q.norm();
  return den > 0 ? num / den : num;
}

double CareResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                    const Eigen::MatrixXd& R, const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd G = B * R.ldlt().solve(B.transpose());
  const double num = RiccatiMap(A, G, Q, X).norm();
  const double den = 2.0 * A.norm() * X.norm() + (X * G * X).norm() + Q.norm();
  return den > 0 ? num / den : num;
}

Eigen::MatrixXd SolveCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                          const Eigen::MatrixXd& R, const CareOptions& options, CareSummary* summary) {
  RequireSquare(A, "A");
  const Eigen::Index n = A.rows();
  if (B.rows() != n || B.cols() == 0)
    throw std::invalid_argument("B must have " + std::to_string(n) + " rows and >= 1 column, got " +
                                std::to_string(B.rows()) + "x" + std::to_string(B.cols()));
  RequireShape(Q, n, n, "Q");
  RequireShape(R, B.cols(), B.cols(), "R");
  Eigen::LLT<Eigen::MatrixXd> Rllt(R);
  if (Rllt.info() != Eigen::Success) throw std::invalid_argument("R must be symmetric positive definite");
  const Eigen::MatrixXd G = B * Rllt.solve(B.transpose());

  // Hamiltonian H = [A -G; -Q -A^T]; its stable invariant subspace is span [I; X].
  Eigen::MatrixXd Z(2 * n, 2 * n);
  Z << A, -G, -Q, -A.transpose();
  CareSummary sum;
  for (int it = 0; it < options.max_sign_iterations; ++it) {
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(Z);
    const double logdet = lu.matrixLU().diagonal().array().abs().log().sum();
    if (!std::isfinite(logdet))
      throw std::runtime_error("solve_care: Hamiltonian has eigenvalues on the imaginary axis");
    const double c = std::exp(-logdet / static_cast<double>(2 * n));  // determinant scaling
    Eigen::MatrixXd Znew = 0.5 * (c * Z + lu.inverse() / c);
    const double change = (Znew - Z).norm() / Znew.norm();
    Z = std::move(Znew);
    sum.sign_iterations = it + 1;
    if (change < options.sign_tolerance) break;
  }
  // (W + I)[I; X] = 0  ->  [W12; W22 + I] X = -[W11 + I; W21].
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd lhs(2 * n, n), rhs(2 * n, n);
  lhs << Z.topRightCorner(n, n), Z.bottomRightCorner(n, n) + I;
  rhs << -(Z.topLeftCorner(n, n) + I), -Z.bottomLeftCorner(n, n);
  Eigen::MatrixXd X = lhs.colPivHouseholderQr().solve(rhs);
  X = 0.5 * (X + X.transpose());
  if (!X.allFinite()) throw std::runtime_error("solve_care: sign-function step failed (not stabilisable?)");

  // Newton-Kleinman refinement in correction form:
  // (A - G X)^T D + D (A - G X) + Ric(X) = 0, X <- X + D.
  double res = CareResidual(A, B, Q, R, X);
  for (int k = 0; k < options.max_newton_refinements && res > options.residual_tolerance; ++k) {
    const Eigen::MatrixXd Ak = A - G * X;
    Eigen::MatrixXd D = SolveLyapunov(Ak, RiccatiMap(A, G, Q, X));
    Eigen::MatrixXd Xn = X + D;
    Xn = 0.5 * (Xn + Xn.transpose());
    const double resn = CareResidual(A, B, Q, R, Xn);
    if (!(resn < res)) break;
    X = std::move(Xn);
    res = resn;
    sum.newton_refinements = k + 1;
  }
  sum.relative_residual = res;
  const Eigen::VectorXcd eig = (A - G * X).eigenvalues();
  if (eig.real().maxCoeff() >= 0)
    throw std::runtime_error("solve_care: no stabilising solution (is (A,B) stabilisable?)");
  if (summary) *summary = sum;
  return X;
}

LqrResult Lqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  LqrResult out;
  out.X = SolveCare(A, B, Q, R, {}, &out.care);
  out.K_x = -R.ldlt().solve(B.transpose() * out.X);
  out.A_m = A + B * out.K_x;
  return out;
}

Zoh DiscretizeZoh(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G, double dt) {
  RequireSquare(A, "A");
  if (G.rows() != A.rows()) throw std::invalid_argument("G must have as many rows as A");
  if (!(dt > 0)) throw std::invalid_argument("dt must be > 0");
  const Eigen::Index n = A.rows(), k = G.cols();
  // exp([A G; 0 0] dt) = [Phi Gamma; 0 I].
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + k, n + k);
  M.topLeftCorner(n, n) = A * dt;
  M.topRightCorner(n, k) = G * dt;
  const Eigen::MatrixXd E = M.exp();
  return {E.topLeftCorner(n, n), E.topRightCorner(n, k)};
}

}  // namespace raven::control
