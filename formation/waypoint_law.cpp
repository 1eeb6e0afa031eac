#include "formation/waypoint_law.h"
#include "formation/internal/bad_field.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace raven::formation {

using internal::Bad;

namespace {

// Smallest ball through the points pts[idx] with its centre in their affine
// hull (the circumball). False if the points are affinely dependent.
bool Circumball(const Eigen::MatrixXd& P, const std::vector<int>& idx, Eigen::VectorXd& c) {
  const Eigen::VectorXd p0 = P.col(idx[0]);
  const int k = static_cast<int>(idx.size()) - 1;
  if (k == 0) {
    c = p0;
    return true;
  }
  Eigen::MatrixXd A(P.rows(), k);
  for (int j = 0; j < k; ++j) A.col(j) = P.col(idx[j + 1]) - p0;
  // 2 (p_j - p0) . (c - p0) = |p_j - p0|^2 with c - p0 = A lambda.
  const Eigen::MatrixXd G = A.transpose() * A;
  const Eigen::VectorXd b = G.diagonal();
  Eigen::FullPivLU<Eigen::MatrixXd> lu(2.0 * G);
  lu.setThreshold(1e-12);
  if (lu.rank() < k) return false;
  c = p0 + A * lu.solve(b);
  return true;
}

}  // namespace

Eigen::MatrixXd FormationErrors(const Eigen::MatrixXd& X, const Eigen::MatrixXd& X_des) {
  if (X.rows() != X_des.rows() || X.cols() != X_des.cols() || X.cols() < 2)
    throw std::invalid_argument("FormationErrors: X and X_des must both be n x N with N >= 2");
  const Eigen::Index N = X.cols();
  Eigen::MatrixXd E(X.rows(), N);
  for (Eigen::Index i = 0; i < N; ++i) {
    const Eigen::Index j = (i + 1) % N;  // (6.2)-(6.3): N pairs with 1
    E.col(i) = (X.col(i) - X.col(j)) - (X_des.col(i) - X_des.col(j));
  }
  return E;
}

double LargestError(const Eigen::MatrixXd& E, const Eigen::VectorXd& c, BiasNorm norm) {
  double worst = 0.0;
  for (Eigen::Index i = 0; i < E.cols(); ++i) {
    const Eigen::VectorXd d = E.col(i) - c;
    worst = std::max(worst, norm == BiasNorm::kEuclidean ? d.norm() : d.lpNorm<Eigen::Infinity>());
  }
  return worst;
}

Eigen::VectorXd Bias(const Eigen::MatrixXd& E, BiasNorm norm) {
  if (E.cols() < 1 || E.rows() < 1) throw std::invalid_argument("Bias: E must have at least one column");
  const Eigen::VectorXd lo = E.rowwise().minCoeff(), hi = E.rowwise().maxCoeff();
  const Eigen::VectorXd midrange = 0.5 * (lo + hi);
  if (norm == BiasNorm::kPerComponent || E.rows() == 1) return midrange;

  // Minimal enclosing ball: it is the circumball of some support set of at
  // most n + 1 points, and every enclosing circumball is at least as large,
  // so the smallest enclosing candidate is the answer.
  const int N = static_cast<int>(E.cols());
  const int kmax = std::min<int>(N, static_cast<int>(E.rows()) + 1);
  Eigen::VectorXd best = midrange;
  double best_r = std::numeric_limits<double>::infinity();
  const double scale = std::max(1.0, (hi - lo).norm());
  std::vector<int> idx;
  Eigen::VectorXd c;
  // Enumerate subsets of size 1..kmax by recursion on the next index.
  std::function<void(int)> rec = [&](int start) {
    if (!idx.empty() && Circumball(E, idx, c)) {
      const double r = LargestError(E, c, BiasNorm::kEuclidean);
      const double r_support = (E.col(idx[0]) - c).norm();
      if (r <= r_support + 1e-12 * scale && r < best_r) {
        best_r = r;
        best = c;
      }
    }
    if (static_cast<int>(idx.size()) == kmax) return;
    for (int i = start; i < N; ++i) {
      idx.push_back(i);
      rec(i + 1);
      idx.pop_back();
    }
  };
  rec(0);
  return best;
}

Eigen::VectorXd Saturate(const Eigen::VectorXd& X_bias, double X_max) {
  const double n = X_bias.norm();
  if (n <= X_max) return X_bias;
  return (X_max / n) * X_bias;  // (6.5)
}

double TrackingCost(const Eigen::MatrixXd& E_track, const Eigen::VectorXd& q) {
  if (q.size() != 0 && q.size() != E_track.cols())
    throw std::invalid_argument("TrackingCost: q must be empty or have one weight per vehicle");
  double s = 0.0;
  for (Eigen::Index i = 0; i < E_track.cols(); ++i) s += (q.size() == 0 ? 1.0 : q[i]) * E_track.col(i).squaredNorm();
  return s;
}

double Sigmoid(double s, double alpha, double beta) {
  return 0.5 * (std::tanh(2.0 * alpha * (s - beta)) + 1.0);  // (6.7)
}

void WaypointLawConfig::validate() const {
  if (N < 2) Bad("N", "need at least 2 vehicles, got " + std::to_string(N));
  if (n < 1) Bad("n", "dimension must be >= 1, got " + std::to_string(n));
  if (!(alpha > 0.0) || !std::isfinite(alpha)) Bad("alpha", "must be > 0, got " + std::to_string(alpha));
  if (!(beta >= 0.0) || !std::isfinite(beta)) Bad("beta", "must be >= 0, got " + std::to_string(beta));
  if (!(X_max >= 0.0) || !std::isfinite(X_max)) Bad("X_max", "must be >= 0, got " + std::to_string(X_max));
  if (Q.size() != 0 && Q.size() != N)
    Bad("Q", "must be empty or have N = " + std::to_string(N) + " entries, got " + std::to_string(Q.size()));
  for (Eigen::Index i = 0; i < Q.size(); ++i)
    if (!(Q[i] >= 0.0) || !std::isfinite(Q[i])) Bad("Q", "weight " + std::to_string(i) + " must be >= 0");
  if (!X_des) Bad("X_des", "desired trajectory function is required");
}

WaypointLawOutput Step(const WaypointLawConfig& cfg, WaypointLawState& state, const Eigen::MatrixXd& X, double dt_s) {
  if (X.rows() != cfg.n || X.cols() != cfg.N)
    throw std::invalid_argument("Step: X must be n x N = " + std::to_string(cfg.n) + " x " + std::to_string(cfg.N));
  WaypointLawOutput out;
  out.eta = state.eta;
  const Eigen::MatrixXd X_des = cfg.X_des(state.eta);
  if (X_des.rows() != cfg.n || X_des.cols() != cfg.N)
    throw std::invalid_argument("X_des: returned matrix must be n x N");
  out.e_form = FormationErrors(X, X_des);
  out.X_bias = Eigen::VectorXd::Zero(cfg.n);
  out.f = Eigen::VectorXd::Zero(cfg.n);
  if (cfg.adaptive) {
    Eigen::MatrixXd src = cfg.bias_source == BiasSource::kFormationErrors ? out.e_form : Eigen::MatrixXd(X - X_des);
    if (cfg.bias_source == BiasSource::kRelativeOffsets) src.colwise() -= MedianColumn(src);
    out.X_bias = Bias(src, cfg.bias_norm);    // (6.4)
    out.f = Saturate(out.X_bias, cfg.X_max);  // (6.5)
  }
  out.X_cmd = X_des.colwise() + out.f;  // (6.1)
  out.e_track = X - out.X_cmd;          // (6.6)
  out.cost = TrackingCost(out.e_track, cfg.Q);
  out.g = cfg.adaptive ? Sigmoid(out.cost, cfg.alpha, cfg.beta) : 0.0;  // (6.7)
  state.eta += (1.0 - out.g) * dt_s;                                    // (6.1)
  return out;
}

Eigen::VectorXd MedianColumn(const Eigen::MatrixXd& D) {
  Eigen::VectorXd m(D.rows());
  std::vector<double> row(static_cast<size_t>(D.cols()));
  for (Eigen::Index r = 0; r < D.rows(); ++r) {
    for (Eigen::Index c = 0; c < D.cols(); ++c) row[static_cast<size_t>(c)] = D(r, c);
    std::sort(row.begin(), row.end());
    const size_t n = row.size();
    m[r] = n == 0 ? 0.0 : (n % 2 ? row[n / 2] : 0.5 * (row[n / 2 - 1] + row[n / 2]));
  }
  return m;
}

}  // namespace raven::formation
