#include "controllers/plant.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "controllers/linalg.h"

namespace raven::control {
namespace {
std::string Shape(const Eigen::MatrixXd& M) { return std::to_string(M.rows()) + "x" + std::to_string(M.cols()); }
}  // namespace

void DelayedPlant::validate() const {
  if (A.rows() == 0 || A.rows() != A.cols())
    throw std::invalid_argument("plant.A must be square and non-empty, got " + Shape(A));
  if (B.rows() != A.rows() || B.cols() == 0)
    throw std::invalid_argument("plant.B must be " + std::to_string(A.rows()) + "xm, got " + Shape(B));
  if (B_c.rows() != A.rows())
    throw std::invalid_argument("plant.B_c must have " + std::to_string(A.rows()) + " rows, got " + Shape(B_c));
  if (C.cols() != A.rows() || C.rows() != B_c.cols())
    throw std::invalid_argument("plant.C must be " + std::to_string(B_c.cols()) + "x" + std::to_string(A.rows()) +
                                ", got " + Shape(C));
  if (!(tau >= 0) || !std::isfinite(tau))
    throw std::invalid_argument("plant.tau must be >= 0, got " + std::to_string(tau));
}

DelayedPlant AugmentOutputIntegral(const Eigen::MatrixXd& A_p, const Eigen::MatrixXd& B_p, const Eigen::MatrixXd& C_p,
                                   double tau) {
  const Eigen::Index np = A_p.rows(), m = B_p.cols(), q = C_p.rows();
  if (A_p.cols() != np || B_p.rows() != np || C_p.cols() != np)
    throw std::invalid_argument("augment_output_integral: A_p " + Shape(A_p) + ", B_p " + Shape(B_p) + ", C_p " +
                                Shape(C_p) + " are inconsistent");
  DelayedPlant P;
  P.A = Eigen::MatrixXd::Zero(np + q, np + q);
  P.A.topLeftCorner(np, np) = A_p;
  P.A.bottomLeftCorner(q, np) = C_p;
  P.B = Eigen::MatrixXd::Zero(np + q, m);
  P.B.topRows(np) = B_p;
  P.B_c = Eigen::MatrixXd::Zero(np + q, q);
  P.B_c.bottomRows(q) = -Eigen::MatrixXd::Identity(q, q);
  P.C = Eigen::MatrixXd::Zero(q, np + q);
  P.C.leftCols(np) = C_p;
  P.tau = tau;
  P.validate();
  return P;
}

Eigen::Index DelaySteps(double tau, double dT, const char* field) {
  if (!(dT > 0) || !std::isfinite(dT))
    throw std::invalid_argument(std::string("dT must be > 0, got ") + std::to_string(dT));
  if (!(tau >= 0) || !std::isfinite(tau))
    throw std::invalid_argument(std::string(field) + " must be >= 0, got " + std::to_string(tau));
  const double ratio = tau / dT;
  const double rounded = std::round(ratio);
  if (std::abs(ratio - rounded) > 1e-9 * std::max(1.0, ratio)) {
    std::ostringstream os;
    os << field << " (" << tau << " s) must be a multiple of the controller step dT (" << dT
       << " s); tau/dT = " << ratio;
    throw std::invalid_argument(os.str());
  }
  return static_cast<Eigen::Index>(rounded);
}

DelayedPlantSim::DelayedPlantSim(const DelayedPlant& nominal, const PlantTruth& truth, double dT) {
  nominal.validate();
  const Eigen::Index n = nominal.n(), m = nominal.m(), q = nominal.q();
  if (truth.Lambda.rows() != m || truth.Lambda.cols() != m)
    throw std::invalid_argument("truth.Lambda must be " + std::to_string(m) + "x" + std::to_string(m) + ", got " +
                                Shape(truth.Lambda));
  Eigen::MatrixXd Kp = truth.K_pert.size() ? truth.K_pert : Eigen::MatrixXd::Zero(m, n);
  if (Kp.rows() != m || Kp.cols() != n)
    throw std::invalid_argument("truth.K_pert must be " + std::to_string(m) + "x" + std::to_string(n) + ", got " +
                                Shape(Kp));
  p_ = ::raven::control::DelaySteps(nominal.tau, dT, "plant.tau");
  B_true_ = nominal.B * truth.Lambda;
  A_true_ = nominal.A + B_true_ * Kp;
  Eigen::MatrixXd G(n, m + q);
  G << B_true_, nominal.B_c;
  const Zoh z = DiscretizeZoh(A_true_, G, dT);
  Phi_ = z.Phi;
  Gu_ = z.Gamma.leftCols(m);
  Gr_ = z.Gamma.rightCols(q);
}

DelayedPlantSim::State DelayedPlantSim::initial_state(const Eigen::VectorXd& x0) const {
  if (x0.size() != Phi_.rows()) throw std::invalid_argument("x0 must have " + std::to_string(Phi_.rows()) + " entries");
  State s;
  s.x = x0;
  s.u_hist = Eigen::MatrixXd::Zero(Gu_.cols(), p_ + 1);
  s.r_hist = Eigen::MatrixXd::Zero(Gr_.cols(), p_ + 1);
  return s;
}

void DelayedPlantSim::step(State& s, const Eigen::Ref<const Eigen::VectorXd>& u,
                           const Eigen::Ref<const Eigen::VectorXd>& r) const {
  const Eigen::Index slots = p_ + 1;
  const Eigen::Index cur = s.step % slots;
  s.u_hist.col(cur) = u;
  s.r_hist.col(cur) = r;
  const Eigen::Index old = (s.step + 1) % slots;  // issued p steps ago (or == cur if p = 0)
  const Eigen::Index use = p_ == 0 ? cur : old;
  s.x = Phi_ * s.x + Gu_ * s.u_hist.col(use) + Gr_ * s.r_hist.col(use);
  ++s.step;
}

}  // namespace raven::control
