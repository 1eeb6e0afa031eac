// The general adaptive configuration waypoint law, thesis section 6.2.1:
//
//   X_i,cmd(t) = f(e_form) + X_i,des(eta(t)),   eta_dot = 1 - g(e_track)   (6.1)
//
// for N vehicles whose commanded space is R^n. f is the min-max position bias
// (6.4), saturated at X_max (6.5); g is the velocity-shaping sigmoid (6.7).
// Matrices hold one vehicle per column (n x N). See formation/README.md for
// how (6.4) is read: the bias is the common shift of the whole formation that
// minimises the largest distance of a vehicle from its shifted slot.
#pragma once

#include <functional>

#include <Eigen/Core>

namespace raven::formation {

// Which norm "the largest error" of (6.4) is measured in.
enum class BiasNorm {
  kEuclidean,     // centre of the minimal enclosing ball (exact; default)
  kPerComponent,  // per-component midrange (Chebyshev centre in the max-norm)
};

// What the min-max centre of (6.4) is taken over.
enum class BiasSource {
  // Each vehicle's offset from its own unbiased slot, X_i - X_i,des(eta)
  // (default). The bias then moves the whole formation to where the vehicles
  // are, which is what makes the "return to formation in minimum time" claim
  // under (6.5) true. See README.
  kSlotOffsets,
  // The neighbour formation errors e_i,form of (6.3), read literally. On a
  // ring they sum to zero, so a single lagging vehicle gives a zero bias.
  kFormationErrors,
  // Each vehicle's offset from its unbiased slot relative to the formation's
  // common offset, d_i - median_j d_j (per component). What every vehicle
  // shares (the tracking lag behind a moving command) gives no bias, so the
  // formation neither stalls nor drifts; one vehicle delta behind its slot
  // gives f = -delta/2 (N >= 3): the others' commands move back toward it, as the
  // flight test of section 6.4 describes. See README.
  kRelativeOffsets,
};

// Per-row median of the columns of D (n x N): the formation's common offset.
Eigen::VectorXd MedianColumn(const Eigen::MatrixXd& D);

// Formation errors between ring neighbours, (6.2)-(6.3): column i is
// (X_i - X_i+1) - (X_i,des - X_i+1,des), and column N-1 pairs with column 0.
// X, X_des: n x N [units of the commanded space].
Eigen::MatrixXd FormationErrors(const Eigen::MatrixXd& X, const Eigen::MatrixXd& X_des);

// argmin_X max_i ||E_i - X|| over the columns of E (n x N), (6.4): the point
// whose largest distance to any column is smallest. For n = 1 both norms give
// the midpoint (max + min) / 2. kEuclidean enumerates support sets of up to
// n + 1 columns (exact; cost grows like N^(n+1), fine for swarm sizes).
Eigen::VectorXd Bias(const Eigen::MatrixXd& E, BiasNorm norm = BiasNorm::kEuclidean);

// The largest distance max_i ||E_i - c|| in the given norm (the quantity (6.4) minimises).
double LargestError(const Eigen::MatrixXd& E, const Eigen::VectorXd& c, BiasNorm norm = BiasNorm::kEuclidean);

// (6.5): X_bias if ||X_bias|| <= X_max, else X_max X_bias / ||X_bias||.
Eigen::VectorXd Saturate(const Eigen::VectorXd& X_bias, double X_max);

// sum_i q_i e_i^T e_i over the columns of E_track (n x N), with Q_i = q_i I
// (the argument of (6.7)). q empty means q_i = 1 for all i, as in (6.15).
double TrackingCost(const Eigen::MatrixXd& E_track, const Eigen::VectorXd& q);

// (6.7): g = 0.5 [tanh(2 alpha (s - beta)) + 1]; g(beta) = 0.5, dg/ds(beta) = alpha.
double Sigmoid(double s, double alpha, double beta);

// Constant parameters of the general law.
struct WaypointLawConfig {
  int N = 4;             // vehicles [-]
  int n = 3;             // dimension of the commanded space [-]
  bool adaptive = true;  // false: baseline outer loop, f = 0 and g = 0
  double alpha = 50.0;   // sigmoid slope at g = 0.5 [1 / cost unit] (6.7)
  double beta = 0.04;    // cost at which g = 0.5 [cost unit = unit^2] (6.7)
  double X_max = 1.0;    // bound on ||f|| [unit] (6.5)
  Eigen::VectorXd Q;     // per-vehicle weights q_i (Q_i = q_i I), size N or empty = ones
  BiasNorm bias_norm = BiasNorm::kEuclidean;
  BiasSource bias_source = BiasSource::kSlotOffsets;
  // X_i,des(eta) for all vehicles, n x N. Required.
  std::function<Eigen::MatrixXd(double eta)> X_des;

  // Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

// Mutable state of the general law.
struct WaypointLawState {
  double eta = 0.0;  // temporal coordinate [s] (6.1)
};

// One evaluation of the law.
struct WaypointLawOutput {
  Eigen::MatrixXd X_cmd;    // commanded waypoints, n x N (6.1)
  Eigen::MatrixXd e_form;   // formation errors, n x N (6.3)
  Eigen::MatrixXd e_track;  // tracking errors X_i - X_i,cmd, n x N (6.6)
  Eigen::VectorXd f;        // saturated bias, size n (6.5)
  Eigen::VectorXd X_bias;   // unsaturated bias, size n (6.4)
  double cost = 0.0;        // sum_i e_i^T Q_i e_i (6.7)
  double g = 0.0;           // velocity shaping (6.7)
  double eta = 0.0;         // eta used for these waypoints (before the advance) [s]
};

// Evaluates (6.1)-(6.7) at the state's eta with measured poses X (n x N),
// then advances eta by (1 - g) dt (explicit Euler; g held over the step).
WaypointLawOutput Step(const WaypointLawConfig& cfg, WaypointLawState& state, const Eigen::MatrixXd& X, double dt_s);

}  // namespace raven::formation
