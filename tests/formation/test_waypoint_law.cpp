// General adaptive configuration law (6.1)-(6.7).
#include "formation/waypoint_law.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace raven::formation {
namespace {

TEST(FormationLaw, FormationErrorsPairRingNeighbours) {
  Eigen::MatrixXd X(2, 3), Xd(2, 3);
  X << 0, 1, 3,  //
      0, 2, 5;
  Xd.setZero();
  const Eigen::MatrixXd E = FormationErrors(X, Xd);
  EXPECT_TRUE(E.col(0).isApprox(Eigen::Vector2d(-1, -2)));
  EXPECT_TRUE(E.col(1).isApprox(Eigen::Vector2d(-2, -3)));
  EXPECT_TRUE(E.col(2).isApprox(Eigen::Vector2d(3, 5)));  // N with 1
  // On the desired shape (any common translation): zero errors.
  EXPECT_NEAR(FormationErrors(X.colwise() + Eigen::Vector2d(4, -1), X).norm(), 0.0, 1e-12);
}

TEST(FormationLaw, BiasOfScalarsIsTheMidrange) {
  Eigen::MatrixXd e(1, 4);
  e << 0.3, -0.1, 0.05, -0.2;
  for (BiasNorm nm : {BiasNorm::kEuclidean, BiasNorm::kPerComponent}) {
    const Eigen::VectorXd b = Bias(e, nm);
    EXPECT_NEAR(b[0], 0.05, 1e-12);
    EXPECT_NEAR(LargestError(e, b, nm), 0.25, 1e-12);
  }
}

TEST(FormationLaw, EuclideanBiasIsTheMinimalEnclosingBall) {
  // Obtuse triangle: the ball is on the longest side.
  Eigen::MatrixXd P(2, 3);
  P << 0, 4, 2,  //
      0, 0, 0.5;
  EXPECT_TRUE(Bias(P).isApprox(Eigen::Vector2d(2, 0), 1e-12));
  // Equilateral triangle: the circumcentre.
  Eigen::MatrixXd T(2, 3);
  T << 1, -0.5, -0.5,  //
      0, std::sqrt(3.0) / 2, -std::sqrt(3.0) / 2;
  const Eigen::MatrixXd Tt = T.colwise() + Eigen::Vector2d(0.7, -0.2);
  EXPECT_TRUE(Bias(Tt).isApprox(Eigen::Vector2d(0.7, -0.2), 1e-12));
  // Random clouds in R^3: no nearby point does better (it is a minimum).
  std::mt19937 rng(7);
  std::normal_distribution<double> nd;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::MatrixXd Q(3, 6);
    for (int k = 0; k < Q.size(); ++k) Q.data()[k] = nd(rng);
    const Eigen::VectorXd c = Bias(Q);
    const double r = LargestError(Q, c);
    for (int k = 0; k < 200; ++k) {
      Eigen::Vector3d dc(nd(rng), nd(rng), nd(rng));
      EXPECT_GE(LargestError(Q, c + 1e-3 * dc), r - 1e-12) << "trial " << trial;
    }
    // Never worse than the per-component centre measured in the same norm.
    EXPECT_LE(r, LargestError(Q, Bias(Q, BiasNorm::kPerComponent)) + 1e-12);
  }
}

TEST(FormationLaw, SaturationBoundsTheBias) {
  const Eigen::Vector3d small(0.1, 0.2, 0.0), big(3.0, 4.0, 0.0);
  EXPECT_TRUE(Saturate(small, 1.0).isApprox(small));
  EXPECT_TRUE(Saturate(big, 1.0).isApprox(big / 5.0));  // (6.5)
  EXPECT_NEAR(Saturate(big, 2.0).norm(), 2.0, 1e-12);
}

TEST(FormationLaw, SigmoidCrossesHalfAtBetaWithSlopeAlpha) {
  for (double alpha : {0.5, 5.0, 50.0}) {
    const double beta = 0.3, h = 1e-6;
    EXPECT_NEAR(Sigmoid(beta, alpha, beta), 0.5, 1e-15);
    const double slope = (Sigmoid(beta + h, alpha, beta) - Sigmoid(beta - h, alpha, beta)) / (2 * h);
    EXPECT_NEAR(slope, alpha, 1e-6 * alpha) << "alpha " << alpha;
    EXPECT_LT(Sigmoid(beta - 5.0 / alpha, alpha, beta), 1e-3);
    EXPECT_GT(Sigmoid(beta + 5.0 / alpha, alpha, beta), 1.0 - 1e-3);
  }
}

WaypointLawConfig LineConfig() {
  // Four vehicles on a line moving along +x at 1 unit/s, spaced 2 apart.
  WaypointLawConfig c;
  c.N = 4;
  c.n = 3;
  c.X_max = 10.0;
  c.X_des = [](double eta) {
    Eigen::MatrixXd X(3, 4);
    for (int i = 0; i < 4; ++i) X.col(i) = Eigen::Vector3d(eta, 2.0 * i, 1.0);
    return X;
  };
  return c;
}

TEST(FormationLaw, OnTheMarksThereIsNoBiasAndGIsSmall) {
  const WaypointLawConfig c = LineConfig();
  c.validate();
  WaypointLawState s;
  s.eta = 2.0;
  const WaypointLawOutput o = Step(c, s, c.X_des(2.0), 0.01);
  EXPECT_NEAR(o.f.norm(), 0.0, 1e-15);
  EXPECT_NEAR(o.e_form.norm(), 0.0, 1e-15);
  EXPECT_NEAR(o.e_track.norm(), 0.0, 1e-15);
  EXPECT_NEAR(o.g, Sigmoid(0.0, c.alpha, c.beta), 1e-15);
  EXPECT_LT(o.g, 1e-3);
  EXPECT_NEAR(s.eta, 2.0 + (1.0 - o.g) * 0.01, 1e-15);
}

TEST(FormationLaw, OneLaggingVehicleShiftsTheFormationHalfway) {
  const WaypointLawConfig c = LineConfig();
  WaypointLawState s;
  s.eta = 1.0;
  Eigen::MatrixXd X = c.X_des(1.0);
  const Eigen::Vector3d lag(-0.4, 0.0, -0.3);  // |lag| = 0.5
  X.col(2) += lag;
  const WaypointLawOutput o = Step(c, s, X, 0.01);
  EXPECT_TRUE(o.f.isApprox(0.5 * lag, 1e-12));
  // The largest distance from a slot halves...
  EXPECT_NEAR(o.e_track.colwise().norm().maxCoeff(), 0.25, 1e-12);
  // ...and once the others reach their shifted slots the largest formation
  // error has halved too.
  const double before = o.e_form.colwise().norm().maxCoeff();
  Eigen::MatrixXd X2 = o.X_cmd;
  X2.col(2) = X.col(2);
  const double after = FormationErrors(X2, c.X_des(1.0)).colwise().norm().maxCoeff();
  EXPECT_NEAR(before, 0.5, 1e-12);
  EXPECT_NEAR(after, 0.25, 1e-12);
}

TEST(FormationLaw, BaselineHasNoBiasAndNominalSpeed) {
  WaypointLawConfig c = LineConfig();
  c.adaptive = false;
  WaypointLawState s;
  Eigen::MatrixXd X = c.X_des(0.0);
  X.col(1) += Eigen::Vector3d(-3.0, 0.0, 0.0);
  const WaypointLawOutput o = Step(c, s, X, 0.02);
  EXPECT_EQ(o.f.norm(), 0.0);
  EXPECT_EQ(o.g, 0.0);
  EXPECT_DOUBLE_EQ(s.eta, 0.02);
  EXPECT_TRUE(o.X_cmd.isApprox(c.X_des(0.0)));
}

TEST(FormationLaw, BadConfigNamesTheField) {
  auto expect_field = [](WaypointLawConfig c, const std::string& field) {
    try {
      c.validate();
      ADD_FAILURE() << "no error for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(field + ":", 0), 0u) << e.what();
    }
  };
  WaypointLawConfig c = LineConfig();
  EXPECT_NO_THROW(c.validate());
  WaypointLawConfig b = c;
  b.N = 1;
  expect_field(b, "N");
  b = c;
  b.alpha = 0.0;
  expect_field(b, "alpha");
  b = c;
  b.beta = -1.0;
  expect_field(b, "beta");
  b = c;
  b.X_max = -0.1;
  expect_field(b, "X_max");
  b = c;
  b.Q = Eigen::VectorXd::Ones(3);
  expect_field(b, "Q");
  b = c;
  b.X_des = nullptr;
  expect_field(b, "X_des");
}

}  // namespace
}  // namespace raven::formation
