// Robustness modifications shared by the adaptive laws: dead-zone (3.19),
// projection operator (3.20)-(3.21) with its discrete-time guard, and the
// f(Lambda_hat) term (4.37).
// Internal: included by controllers/*.cpp and tests only.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

namespace raven::control::internal {

// (3.19), element-wise: 0 inside [-dz, dz], shifted towards 0 outside.
inline double DeadZone(double e, double dz) {
  if (e > dz) return e - dz;
  if (e < -dz) return e + dz;
  return 0.0;
}

// Convex f of (3.21): (||theta||^2 - theta_max^2) / (eps theta_max^2).
inline double ProjectionF(double norm2, double theta_max, double eps) {
  const double t2 = theta_max * theta_max;
  return (norm2 - t2) / (eps * t2);
}

// ProjectionForm::Plain. Proj(theta, v) of (3.20) for the update direction v (theta_dot = v):
// where f > 0 and v points outward (v^T grad f > 0) the outward component is
// scaled by (1 - f), so ||theta|| <= theta_max sqrt(1 + eps) in continuous time.
// grad f = 2 theta / (eps theta_max^2), so grad f grad f^T / ||grad f||^2 = theta theta^T / ||theta||^2.
template <typename Theta, typename V>
inline void ProjectColumn(const Theta& theta, V&& v, double theta_max, double eps) {
  const double norm2 = theta.squaredNorm();
  const double f = ProjectionF(norm2, theta_max, eps);
  if (f <= 0.0 || norm2 <= 0.0) return;
  const double outward = theta.dot(v);
  if (outward <= 0.0) return;
  v -= theta * (outward * f / norm2);
}

// ProjectionForm::GammaWeighted (default). The Lyapunov-safe projection
// theta_dot = Proj_Gamma(theta, y) for theta_dot = Gamma y (Lavretsky & Wise):
//   Proj_Gamma = Gamma y - f Gamma grad_f grad_f^T Gamma y / (grad_f^T Gamma grad_f)
// where f > 0 and y^T Gamma grad_f > 0, else Gamma y. grad_f is parallel to theta,
// so with v = Gamma y and g = Gamma theta (given by the caller) this is
//   v -= g (f theta^T v / theta^T g)   where f > 0 and theta^T v > 0.
// Why the weighting: the Lyapunov term of (3.16) is (theta - theta*)^T Gamma^{-1} theta_dot,
// and the change Proj_Gamma - Gamma y adds -f (theta^T v / theta^T g) (theta - theta*)^T theta,
// which is <= 0 for every theta* in the ball ||theta*|| <= theta_max since f > 0 means
// ||theta|| > theta_max. The Plain form adds -f (theta^T v / ||theta||^2) (theta - theta*)^T
// Gamma^{-1} theta, whose sign is not fixed when Gamma is not a multiple of I (3.23).
// Both forms give theta^T theta_dot = (1 - f) theta^T v on the outward side, so the
// continuous-time bound ||theta|| <= theta_max sqrt(1 + eps) holds for both.
// (3.22) literally, -Gamma Proj(theta, y) with unweighted Proj, is Lyapunov-safe too
// but no longer keeps theta inside the ball when Gamma is not uniform.
template <typename Theta, typename V, typename G>
inline void ProjectColumnGamma(const Theta& theta, V&& v, const G& Gtheta, double theta_max, double eps) {
  const double norm2 = theta.squaredNorm();
  const double f = ProjectionF(norm2, theta_max, eps);
  if (f <= 0.0 || norm2 <= 0.0) return;
  const double outward = theta.dot(v);
  if (outward <= 0.0) return;
  const double tgt = theta.dot(Gtheta);
  if (!(tgt > 0.0)) return;  // Gamma singular on theta (a zero gain): nothing moves that way
  v -= Gtheta * (outward * f / tgt);
}

// lambda_max of a symmetric positive semi-definite G by restarted Lanczos with
// full reorthogonalisation, warm-started from the unit vector v (updated in place
// to the Ritz vector, the next step's warm start). V (n x kLanczosBasis) and w (n)
// are workspace. Each restart builds a Krylov basis of up to kLanczosBasis vectors
// from v, takes the largest Ritz value theta of the tridiagonal T and its Ritz
// vector; it ends when the Ritz residual ||G y - theta y|| = beta_k |s_k| <= tol theta
// (checked after 1, 2, 4 and 8 products and at the end of a basis, so a converged
// warm start costs 1-2 products) or
// after max_matvec products with G. theta never exceeds lambda_max, and for
// symmetric G an eigenvalue lies within the residual of theta; with the warm start
// along the top eigenvector that is lambda_max or, in a cluster, one of its
// neighbours: lambda_max - theta <= tol theta + (lambda_1 - lambda_2). Plain power iteration converges like
// (lambda_2/lambda_1)^{2k}, far too slowly for the clustered spectra of BGF's
// Gamma(t) (Gamma(0) = gamma_theta I, split by rank-one updates); Lanczos like
// exp(-4k sqrt(gap / lambda_1)). No heap allocation (fixed-capacity T).
constexpr int kLanczosBasis = 12;
template <typename M, typename Vec, typename Basis>
inline double SpdLambdaMax(const M& G, Vec& v, Basis& V, Vec& w, double tol, int max_matvec, int* matvecs = nullptr) {
  using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kLanczosBasis, kLanczosBasis>;
  using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kLanczosBasis, 1>;
  const Eigen::Index n = G.rows();
  const int K = static_cast<int>(std::min<Eigen::Index>(kLanczosBasis, n));
  double theta = 0.0;
  int count = 0;
  SmallVec alpha(K), beta(K);
  Eigen::SelfAdjointEigenSolver<Small> es;
  while (true) {
    const double vn = v.norm();
    if (!(vn > 0.0)) {
      theta = 0.0;
      break;
    }
    V.col(0) = v / vn;
    int k = 0;
    bool invariant = false;
    for (int j = 0; j < K; ++j) {
      w.noalias() = G * V.col(j);
      ++count;
      alpha(j) = V.col(j).dot(w);
      for (int pass = 0; pass < 2; ++pass)  // full reorthogonalisation, twice is enough
        for (int i = 0; i <= j; ++i) w -= V.col(i).dot(w) * V.col(i);
      beta(j) = w.norm();
      k = j + 1;
      if (!(beta(j) > 1e-14 * std::max(std::abs(alpha(j)), 1e-300))) {
        invariant = true;
        beta(j) = 0.0;
        break;
      }
      // Early exit (a converged warm start needs 1-2 products): the Ritz residual of the
      // current basis, from the small tridiagonal T_k (O(k^2), no product with G).
      if (k == 1) {
        if (beta(0) <= tol * std::abs(alpha(0))) break;
      } else if (k == 2 || k == 4 || k == 8) {  // the small eigensolve is not free: check at 2, 4, 8
        SmallVec d = alpha.head(k), e = beta.head(k - 1);
        es.computeFromTridiagonal(d, e, Eigen::ComputeEigenvectors);
        if (std::abs(beta(j) * es.eigenvectors()(k - 1, k - 1)) <= tol * std::abs(es.eigenvalues()(k - 1))) break;
      }
      if (j + 1 < K) V.col(j + 1) = w / beta(j);
      if (count >= max_matvec) break;
    }
    SmallVec d = alpha.head(k), e = beta.head(std::max(k - 1, 0));
    if (k == 1) {
      theta = d(0);
      v = V.col(0);
      if (invariant || count >= max_matvec || std::abs(beta(0)) <= tol * std::abs(theta)) break;
      continue;
    }
    es.computeFromTridiagonal(d, e, Eigen::ComputeEigenvectors);
    theta = es.eigenvalues()(k - 1);
    const auto s = es.eigenvectors().col(k - 1);
    v.setZero();
    for (int i = 0; i < k; ++i) v += s(i) * V.col(i);
    v.normalize();
    const double residual = invariant ? 0.0 : std::abs(beta(k - 1) * s(k - 1));
    if (residual <= tol * std::abs(theta) || count >= max_matvec) break;
  }
  if (matvecs) *matvecs = count;
  return theta;
}

// Discrete-time guard for (3.20)-(3.22), applied to a column after its
// forward-Euler step: if ||theta|| > theta_max sqrt(1 + eps) (the f = 1 level set,
// the outer bound (3.20) guarantees in continuous time) the column is scaled back
// onto that ball. Radial scaling is the Euclidean projection onto the ball, a
// convex set, so the projected estimate is never farther (Euclidean) from any
// point of the ball, theta* included, than the unprojected one. Inside the ball
// nothing is touched (a read only), so laws that never reach the bound are
// bit-identical to the plain (3.20) Euler step. Why it is needed: (3.20) only
// scales the outward rate by (1 - f), so a finite step dT with a large gain
// crosses the ball; at the next step f >> 1 and (1 - f) turns the outward rate
// into an inward one f times larger, which crosses the origin to the far side,
// and so on, growing geometrically (theta_hat = -1.48e9 once seen on the
// quadrotor). With this guard f <= 1 at the start of every step, so (1 - f) is in
// [0, 1] and the inward rate is never amplified. Returns true if it scaled.
template <typename Theta>
inline bool ClampColumn(Theta&& theta, double theta_max, double eps) {
  const double bound = theta_max * std::sqrt(1.0 + eps);
  const double norm2 = theta.squaredNorm();
  if (!(norm2 > bound * bound)) return false;  // inside (or NaN: left for the fault checks)
  const double norm = std::isinf(norm2) ? theta.stableNorm() : std::sqrt(norm2);
  theta *= bound / norm;
  return true;
}

// f(lambda) of (4.37): 1/lambda - 1/eps when lambda < eps, else 0.
inline double LambdaPush(double lambda, double eps) { return lambda < eps ? 1.0 / lambda - 1.0 / eps : 0.0; }

}  // namespace raven::control::internal
