#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "controllers/linalg.h"

namespace rc = raven::control;

namespace {
Eigen::MatrixXd RandomMatrix(int r, int c, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> d;
  Eigen::MatrixXd M(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) M(i, j) = d(gen);
  return M;
}
}  // namespace

TEST(Lyapunov, ScalarClosedForm) {
  Eigen::MatrixXd A(1, 1), Q(1, 1);
  A << -3.0;
  Q << 2.0;
  EXPECT_NEAR(rc::SolveLyapunov(A, Q)(0, 0), 2.0 / 6.0, 1e-15);
}

TEST(Lyapunov, DiagonalClosedForm) {
  // A = diag(a), X_ij = -Q_ij / (a_i + a_j).
  Eigen::VectorXd a(3);
  a << -1.0, -2.5, -0.3;
  Eigen::MatrixXd Q = RandomMatrix(3, 3, 1);
  Q = Q * Q.transpose() + Eigen::MatrixXd::Identity(3, 3);
  Eigen::MatrixXd X = rc::SolveLyapunov(a.asDiagonal(), Q);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(X(i, j), -Q(i, j) / (a(i) + a(j)), 1e-12);
}

TEST(Lyapunov, TwentyStatesResidualAndPositiveDefinite) {
  Eigen::MatrixXd A = RandomMatrix(20, 20, 7);
  // Shift to Hurwitz with complex eigenvalues kept.
  const double shift = A.eigenvalues().real().maxCoeff() + 0.5;
  A -= shift * Eigen::MatrixXd::Identity(20, 20);
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(20, 20);
  const Eigen::MatrixXd X = rc::SolveLyapunov(A, Q);
  EXPECT_LT(rc::LyapunovResidual(A, X, Q), 1e-12);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(X).eigenvalues().minCoeff(), 0.0);
}

TEST(Lyapunov, RejectsBadShapes) {
  EXPECT_THROW(rc::SolveLyapunov(Eigen::MatrixXd::Identity(2, 3), Eigen::MatrixXd::Identity(2, 2)),
               std::invalid_argument);
  EXPECT_THROW(rc::SolveLyapunov(-Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(3, 3)),
               std::invalid_argument);
}

TEST(Care, ScalarClosedForm) {
  // 2 a x - x^2 b^2 / r + q = 0  ->  x = r (a + sqrt(a^2 + b^2 q / r)) / b^2.
  for (double a : {-2.0, 0.0, 1.5}) {
    Eigen::MatrixXd A(1, 1), B(1, 1), Q(1, 1), R(1, 1);
    A << a;
    B << 0.7;
    Q << 3.0;
    R << 2.0;
    const double x = 2.0 * (a + std::sqrt(a * a + 0.49 * 3.0 / 2.0)) / 0.49;
    EXPECT_NEAR(rc::SolveCare(A, B, Q, R)(0, 0), x, 1e-12 * x);
  }
}

TEST(Care, DoubleIntegratorClosedForm) {
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const auto res = rc::Lqr(A, B, Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(1, 1));
  const double s3 = std::sqrt(3.0);
  EXPECT_NEAR(res.X(0, 0), s3, 1e-12);
  EXPECT_NEAR(res.X(0, 1), 1.0, 1e-12);
  EXPECT_NEAR(res.X(1, 1), s3, 1e-12);
  EXPECT_NEAR(res.K_x(0, 0), -1.0, 1e-12);
  EXPECT_NEAR(res.K_x(0, 1), -s3, 1e-12);
}

TEST(Care, TwentyStatesResidualAndAgreesWithLyapunov) {
  const Eigen::MatrixXd A = RandomMatrix(20, 20, 3);  // unstable in general
  const Eigen::MatrixXd B = RandomMatrix(20, 4, 4);
  Eigen::MatrixXd Q = RandomMatrix(20, 20, 5);
  Q = Q * Q.transpose() / 20.0 + 0.1 * Eigen::MatrixXd::Identity(20, 20);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(4, 4) * 0.5;
  rc::CareSummary sum;
  const Eigen::MatrixXd X = rc::SolveCare(A, B, Q, R, {}, &sum);
  EXPECT_LT(sum.relative_residual, 1e-9);
  EXPECT_LT(rc::CareResidual(A, B, Q, R, X), 1e-9);
  // Cross-check: X solves the closed-loop Lyapunov equation
  // (A + B K)^T X + X (A + B K) + Q + K^T R K = 0 with K = -R^-1 B^T X.
  const Eigen::MatrixXd K = -R.ldlt().solve(B.transpose() * X);
  const Eigen::MatrixXd Acl = A + B * K;
  EXPECT_LT(Acl.eigenvalues().real().maxCoeff(), 0.0);
  const Eigen::MatrixXd X2 = rc::SolveLyapunov(Acl, Q + K.transpose() * R * K);
  EXPECT_LT((X2 - X).norm() / X.norm(), 1e-9);
}

TEST(Zoh, ScalarMatchesClosedForm) {
  Eigen::MatrixXd A(1, 1), G(1, 1);
  A << -2.0;
  G << 3.0;
  const auto z = rc::DiscretizeZoh(A, G, 0.1);
  EXPECT_NEAR(z.Phi(0, 0), std::exp(-0.2), 1e-14);
  EXPECT_NEAR(z.Gamma(0, 0), 3.0 * (1 - std::exp(-0.2)) / 2.0, 1e-14);
}
