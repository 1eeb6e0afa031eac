#include <gtest/gtest.h>

#include <string>

#include "controllers/adaptive.h"
#include "sim_helpers.h"

namespace rc = raven::control;
using rc::testing::mat;

namespace {
// Expects compile_adaptive (or the callable) to throw invalid_argument mentioning `field`.
template <typename F>
void expect_error_naming(F&& f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "no error for " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}
const Eigen::MatrixXd kKx = mat({{-3.0}});
}  // namespace

TEST(AdaptiveConfig, NonSquareGammaNamesField) {
  rc::AdaptiveConfig c = rc::table41_config(rc::Law::MRAC);
  c.Gamma_theta = Eigen::MatrixXd::Identity(2, 3);
  expect_error_naming([&] { rc::compile_adaptive(c, rc::testing::scalar_plant(0), kKx, 0.01); },
                      "Gamma_theta");
}

TEST(AdaptiveConfig, WrongSizeGammaNamesField) {
  rc::AdaptiveConfig c = rc::table41_config(rc::Law::MRAC);
  c.Gamma_theta = Eigen::MatrixXd::Identity(3, 3);  // N = 1 here
  expect_error_naming([&] { rc::compile_adaptive(c, rc::testing::scalar_plant(0), kKx, 0.01); },
                      "Gamma_theta");
}

TEST(AdaptiveConfig, NegativeGainsNameField) {
  for (const char* field : {"gamma_theta", "gamma_Lambda", "gamma_c", "rho_0", "dead_zone"}) {
    rc::AdaptiveConfig c = rc::table41_config(rc::Law::TDR);
    const std::string f = field;
    if (f == "gamma_theta") c.gamma_theta = -1;
    if (f == "gamma_Lambda") c.gamma_Lambda = -1;
    if (f == "gamma_c") c.gamma_c = -1;
    if (f == "rho_0") c.rho_0 = -1;
    if (f == "dead_zone") c.dead_zone = -1;
    expect_error_naming([&] { c.validate(); }, field);
  }
}

TEST(AdaptiveConfig, DelayNotMultipleOfStepNamesTau) {
  rc::AdaptiveConfig c = rc::table41_config(rc::Law::APC);
  expect_error_naming([&] { rc::compile_adaptive(c, rc::testing::scalar_plant(0.085), kKx, 0.01); },
                      "tau");
}

TEST(AdaptiveConfig, DimensionMismatchesNameField) {
  rc::AdaptiveConfig c = rc::table41_config(rc::Law::MRAC);
  expect_error_naming([&] { rc::compile_adaptive(c, rc::testing::scalar_plant(0), mat({{1.0, 2.0}}), 0.01); },
                      "K_x");
  rc::DelayedPlant bad = rc::testing::scalar_plant(0);
  bad.B = mat({{1.0}, {2.0}});
  expect_error_naming([&] { rc::compile_adaptive(c, bad, kKx, 0.01); }, "plant.B");
  const auto model = rc::compile_adaptive(c, rc::testing::scalar_plant(0), kKx, 0.01);
  expect_error_naming([&] { rc::make_state(c, model, Eigen::VectorXd::Zero(2)); }, "x0");
  c.Q_lyap = Eigen::MatrixXd::Identity(2, 2);
  expect_error_naming([&] { rc::compile_adaptive(c, rc::testing::scalar_plant(0), kKx, 0.01); }, "Q_lyap");
}

TEST(AdaptiveConfig, BgfBoundBelowInitialGainNamesGamma0) {
  rc::AdaptiveConfig c = rc::table41_config(rc::Law::BGF);
  c.gamma_theta = 10;
  c.gamma_0 = 1;
  expect_error_naming([&] { rc::compile_adaptive(c, rc::testing::scalar_plant(0), kKx, 0.01); }, "gamma_0");
}

TEST(AdaptiveConfig, UnstableBaselineIsRejected) {
  rc::AdaptiveConfig c = rc::table41_config(rc::Law::MRAC);
  expect_error_naming([&] { rc::compile_adaptive(c, rc::testing::scalar_plant(0), mat({{0.0}}), 0.01); },
                      "K_x");
}

TEST(AdaptiveConfig, Table41PresetsHaveTheFeatures) {
  EXPECT_FALSE(rc::table41_config(rc::Law::Baseline).direct);
  EXPECT_TRUE(rc::table41_config(rc::Law::APC).posicast);
  EXPECT_FALSE(rc::table41_config(rc::Law::CMRAC).posicast);
  EXPECT_TRUE(rc::table41_config(rc::Law::CMRAC).indirect);
  EXPECT_TRUE(rc::table41_config(rc::Law::BGF).bgf);
  EXPECT_FALSE(rc::table41_config(rc::Law::CAPC).bgf);
  const auto tdr = rc::table41_config(rc::Law::TDR);
  EXPECT_TRUE(tdr.direct && tdr.posicast && tdr.indirect && tdr.bgf);
  EXPECT_EQ(rc::law_from_name("capc"), rc::Law::CAPC);
  EXPECT_THROW(rc::law_from_name("PID"), std::invalid_argument);
}
