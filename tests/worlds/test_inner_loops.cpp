// The thesis's inner loops flying the Bullet quadrotor: behaviour, not figures.
#include <limits>

#include <gtest/gtest.h>

#include "vehicles/inner_loop.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {
namespace {

WorldSpec Hover(const std::string& law, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> sets = {"vehicles.0.controller.type=" + law};
  sets.insert(sets.end(), extra.begin(), extra.end());
  return ParseScenario(
      "duration: 10\nvehicles:\n  - position: [0, 0, 1]\n    controller: {gain_scale: 0.01, gamma_Lambda: 0.01}\n",
      "hover.yaml", sets);
}

double ThetaNorm(const Simulation& sim) { return sim.inner_state(0)->law.theta_hat.norm(); }

// Every law of table 4.1 compiles on the quadrotor's design model (3.2),
// including the posicast laws' past-input entries and BGF/TDR's gamma_0
// bound, and holds a hover without a controller fault.
TEST(InnerLoops, EveryTable41LawCompilesAndHovers) {
  for (const char* law : {"baseline", "mrac", "cmrac", "apc", "bgf", "capc", "tdr"}) {
    // With a 40 ms loop delay the posicast laws carry p = 4 past inputs (4.28).
    WorldSpec spec = Hover(law, {"vehicles.0.controller.gain_scale=0.003", "delay=0.04"});
    Simulation sim(spec);
    const RunSummary s = sim.run();
    EXPECT_FALSE(s.vehicles[0].crashed) << law;
    for (const auto& e : s.events) EXPECT_NE(e.kind, "controller_fault") << law << ": " << e.detail;
    EXPECT_LT(s.vehicles[0].max_position_error_m, 0.05) << law;
    ASSERT_NE(sim.inner_model(0), nullptr);
    if (std::string(law) == "apc" || std::string(law) == "capc") {
      const auto& M = sim.inner_model(0)->model;
      ASSERT_GT(M.N, M.n_past) << law;
      // The past-input entries adapt at the slowest of the (3.23) gains.
      EXPECT_DOUBLE_EQ(M.Gamma_theta.tail(M.N - M.n_past).maxCoeff(), M.Gamma_theta.head(M.n_past).minCoeff()) << law;
    }
  }
}

TEST(InnerLoops, StepsInEveryOutputConvergeWithoutSteadyStateError) {
  Simulation sim(Hover(
      "baseline", {"duration=25", "vehicles.0.controller.commands=[{time: 1, position: [0.5, -0.4, 1.6], yaw: 0.3}]"}));
  sim.run();
  const engine::BodyState s = sim.vehicle_state(0);
  EXPECT_LT((s.p_WB - Eigen::Vector3d(0.5, -0.4, 1.6)).norm(), 0.01);
  EXPECT_NEAR(vehicles::EulerZYX(s.q_WB).z(), 0.3, 0.01);
}

TEST(InnerLoops, WithoutFailureAdaptiveLoopsHoverLikeTheBaseline) {
  // Holding position with motion-capture noise: the adaptive part stays near
  // zero and the paths match the baseline's.
  const std::vector<std::string> noisy = {"noise.position=0.001", "noise.attitude=0.002"};
  Simulation base(Hover("baseline", noisy));
  base.run();
  for (const char* law : {"mrac", "cmrac"}) {
    Simulation ad(Hover(law, noisy));
    ad.run();
    double max_gap = 0.0;
    for (size_t k = 0; k < ad.trace(0).size(); ++k)
      max_gap = std::max(max_gap, (ad.trace(0)[k].p - base.trace(0)[k].p).norm());
    EXPECT_LT(max_gap, 0.005) << law;
    EXPECT_LT(ThetaNorm(ad), 0.01 * ad.inner_model(0)->model.K_x.norm()) << law;
  }
}

// With no uncertainty the adaptive loop should reproduce the baseline: on
// the chapter 3 climb to 5 m and 1 m in x (ch3_climb_failure.yaml
// with its failure removed, at the world's gains), every law of table 4.1
// flies the whole climb, and MRAC's and CMRAC's position errors stay within
// 1.25x the baseline's. With the regressor in absolute coordinates (3.12)
// MRAC crashed during this climb.
TEST(InnerLoops, WithNoFailureAdaptiveLoopsTrackTheClimbLikeTheBaseline) {
  auto fly = [&](const std::string& law) {
    Simulation sim(LoadScenario(std::string(RAVEN_SOURCE_ROOT) + "/worlds/ch3_climb_failure.yaml",
                                {"failures=[]", "vehicles.0.controller.type=" + law}));
    return sim.run();
  };
  const RunSummary base = fly("baseline");
  ASSERT_FALSE(base.vehicles[0].down);
  for (const char* law : {"mrac", "cmrac", "apc", "bgf", "capc", "tdr"}) {
    const RunSummary s = fly(law);
    ASSERT_FALSE(s.fault) << law << ": " << s.fault->describe();
    EXPECT_FALSE(s.vehicles[0].down) << law;
    EXPECT_GT(s.vehicles[0].final_position_m.z(), 4.5) << law;
    if (std::string(law) != "mrac" && std::string(law) != "cmrac") continue;
    EXPECT_LE(s.vehicles[0].rms_position_error_m, 1.25 * base.vehicles[0].rms_position_error_m) << law;
    EXPECT_LE(s.vehicles[0].max_position_error_m, 1.25 * base.vehicles[0].max_position_error_m) << law;
  }
}

// Every law of table 4.1, at the gains each built-in world sets
// (worlds/tools/gain_fraction.py's rule), flies every built-in world with
// every outer loop: no numerical fault and no vehicle down, with the world's
// failures and without them.
TEST(InnerLoops, EveryLawFliesEveryBuiltInWorld) {
  const std::string dir = std::string(RAVEN_SOURCE_ROOT) + "/worlds/";
  for (const char* world : {"ch3_climb_failure", "ch3_hover_failure", "ch3_hover_failure_50", "ch5_altitude_regulation",
                            "ch5_altitude_steps", "circle_pillar", "circle_pillar_flight", "default", "health_aware",
                            "hover", "margin_hover"}) {
    const WorldSpec probe = LoadScenario(dir + world + ".yaml");
    const std::vector<std::string> outers =
        probe.formation.enabled ? std::vector<std::string>{"false", "true"} : std::vector<std::string>{""};
    for (const char* law : {"baseline", "mrac", "cmrac", "apc", "bgf", "capc", "tdr"}) {
      for (const std::string& outer : outers) {
        for (bool failures : {true, false}) {
          std::vector<std::string> sets = {"vehicles.0.controller.type=" + std::string(law)};
          if (!outer.empty()) sets.push_back("formation.adaptive=" + outer);
          if (!failures) sets.push_back("failures=[]");
          Simulation sim(LoadScenario(dir + world + ".yaml", sets));
          const RunSummary s = sim.run();
          const std::string what = std::string(world) + " " + law + (outer.empty() ? "" : " adaptive outer " + outer) +
                                   (failures ? "" : " without failures");
          ASSERT_FALSE(s.fault) << what << ": " << s.fault->describe();
          for (const auto& v : s.vehicles) EXPECT_FALSE(v.down) << what << ": " << v.name;
        }
      }
    }
  }
}

// A ramp's command velocity is its rate while it runs, and zero on a step
// and once the ramp has arrived.
TEST(InnerLoops, CommandVelocityIsTheRampsRate) {
  const WorldSpec spec = ParseScenario(
      "vehicles:\n  - position: [0, 0, 1]\n    controller: {type: baseline, commands: [{time: 1, position: [3, -1.5, "
      "1], "
      "ramp: 5}, {time: 8, position: [0, 0, 1]}]}\n",
      "ramp.yaml");
  Eigen::Vector2d v;
  CommandAt(spec.vehicles[0].controller, 0.5, &v);
  EXPECT_EQ(v, Eigen::Vector2d::Zero());
  const Eigen::Vector4d mid = CommandAt(spec.vehicles[0].controller, 3.5, &v);
  EXPECT_NEAR(mid.x(), 1.5, 1e-12);
  EXPECT_NEAR(v.x(), 0.6, 1e-12);
  EXPECT_NEAR(v.y(), -0.3, 1e-12);
  CommandAt(spec.vehicles[0].controller, 7.0, &v);
  EXPECT_EQ(v, Eigen::Vector2d::Zero());
  CommandAt(spec.vehicles[0].controller, 9.0, &v);
  EXPECT_EQ(v, Eigen::Vector2d::Zero());
}

// The design state's horizontal entries are errors to the
// command, and the reference model's horizontal reference is 0, so on a
// command moving at 0.6 m/s the velocities must be relative to the
// command's too. Then the vehicle following the ramp is at the design
// state's equilibrium: the baseline does not lag, and MRAC's model error
// e = x - x_m and its adaptive increment stay small. With absolute
// velocities (command_velocity: false) both carry the 0.6 m/s as an error.
TEST(InnerLoops, OnAMovingCommandTheStatesAndTheReferenceModelShareAFrame) {
  auto fly = [](const std::string& law, bool command_velocity, double* e_mean) {
    Simulation sim(ParseScenario(
        "duration: 14\nroom: {size: [12, 12, 4]}\nvehicles:\n  - position: [-3, 0, 1]\n"
        "    controller: {gain_scale: 0.01, commands: [{time: 1, position: [3, 0, 1], ramp: 10}]}\n",
        "ramp.yaml",
        {"vehicles.0.controller.type=" + law,
         std::string("vehicles.0.controller.command_velocity=") + (command_velocity ? "true" : "false")}));
    double lag = 0.0, e_sum = 0.0;
    int n = 0;
    while (sim.time_s() < 14.0 - 1e-9) {
      sim.step();
      const double t = sim.time_s();
      if (t < 6.0 || t > 11.0) continue;  // the ramp's steady part
      const engine::BodyState st = sim.vehicle_state(0);
      const Eigen::Vector4d cmd = CommandAt(sim.spec().vehicles[0].controller, t);
      lag = std::max(lag, std::abs(st.p_WB.x() - cmd.x()));
      e_sum += sim.inner_state(0)->law.e.norm();
      ++n;
    }
    if (e_mean) *e_mean = e_sum / n;
    return lag;
  };
  double e_rel = 0, e_abs = 0;
  const double lag_rel = fly("baseline", true, nullptr), lag_abs = fly("baseline", false, nullptr);
  EXPECT_LT(lag_rel, 0.05);
  EXPECT_LT(lag_rel, 0.5 * lag_abs);  // absolute: the 0.6 m/s is damped as an error, a lag the integrator works off
  fly("mrac", true, &e_rel);
  fly("mrac", false, &e_abs);
  EXPECT_LT(e_rel, 0.2 * e_abs);
}

// Adaptation does not learn from errors the saturated actuators could not
// correct: while the allocator cuts the command (and for the loop delay
// after it) theta_hat and Lambda_hat keep their values; with the pause
// switched off the same errors move them (once the loop delay has passed:
// with the predictor each error is paired with the regressor of the input
// that made it, one delay earlier).
TEST(InnerLoops, AdaptationPausesWhileTheAllocatorCutsTheCommand) {
  auto run = [](bool pause) {
    vehicles::InnerLoopConfig c;
    c.law = "mrac";
    c.gain_scale = 0.01;
    c.pause_when_saturated = pause;
    const vehicles::RotorSetModel rotors = vehicles::RotorSetModel::FromParams(vehicles::QuadrotorParams{}, 9.81);
    const vehicles::InnerLoopModel m = vehicles::CompileInnerLoop(c, rotors, 0.01, 0.04, {});
    vehicles::InnerLoopState s = vehicles::MakeInnerLoopState(m, Eigen::Vector4d(0, 0, 1, 0));
    vehicles::Measurement meas;
    meas.p_W = Eigen::Vector3d(0, 0, 1);
    // A command 20 m away: every output saturates the mix.
    const Eigen::Vector4d far(20.0, 0.0, 1.0, 0.0);
    vehicles::UpdateInnerLoop(m, s, meas, far, Eigen::Vector2d::Zero(), 0.0);
    const Eigen::MatrixXd before = s.law.theta_hat;
    for (int k = 1; k <= 8; ++k) vehicles::UpdateInnerLoop(m, s, meas, far, Eigen::Vector2d::Zero(), 0.01 * k);
    return std::make_pair((s.law.theta_hat - before).norm(), s.paused_steps);
  };
  const auto [moved_paused, paused_steps] = run(true);
  const auto [moved_free, free_steps] = run(false);
  EXPECT_EQ(moved_paused, 0.0);
  EXPECT_EQ(paused_steps, 8);
  EXPECT_GT(moved_free, 0.0);
  EXPECT_EQ(free_steps, 0);
}

TEST(InnerLoops, OnAStepTheAdaptiveIncrementStaysSmall) {
  const std::vector<std::string> cmd = {"vehicles.0.controller.commands=[{time: 1, position: [0.2, 0.0, 1.0]}]"};
  for (const char* law : {"mrac", "cmrac"}) {
    Simulation ad(Hover(law, cmd));
    ad.run();
    EXPECT_GT(ThetaNorm(ad), 0.0) << law;  // the unmodelled motor lag makes e non-zero: it adapts
    EXPECT_LT(ThetaNorm(ad), 0.05 * ad.inner_model(0)->model.K_x.norm()) << law;
    EXPECT_LT((ad.vehicle_state(0).p_WB - Eigen::Vector3d(0.2, 0, 1)).norm(), 0.02) << law;
  }
}

TEST(InnerLoops, AdaptiveLoopRecoversAltitudeAfterCollectiveLossWithinProjection) {
  for (const char* law : {"mrac", "cmrac"}) {
    Simulation sim(Hover(law, {"duration=20", "failures=[{rotor: all, lambda: 0.75, time: 3}]"}));
    sim.run();
    EXPECT_NEAR(sim.vehicle_state(0).p_WB.z(), 1.0, 0.02) << law;
    const auto& th = sim.inner_state(0)->law.theta_hat;
    const double bound = sim.inner_model(0)->law.robustness.theta_max *
                         std::sqrt(1.0 + sim.inner_model(0)->law.robustness.projection_epsilon);
    for (int j = 0; j < th.cols(); ++j) EXPECT_LE(th.col(j).norm(), bound) << law << " column " << j;
    EXPECT_FALSE(sim.crashed(0));
  }
}

// The estimator is judged at fixed adaptive gains, 0.01 of (3.23) (the gain
// rule's fraction for this world times gain_scale would set Gamma_theta
// against a gamma_Lambda chosen for it: at 0.1 x 0.01 of (3.23), with the
// same gamma_Lambda, Lambda_hat takes over from theta_hat and settles at
// 0.13 against the truth 0.75).
TEST(InnerLoops, CmracHealthEstimateMovesTowardTheTruth) {
  Simulation sim(Hover("cmrac", {"duration=20", "failures=[{rotor: all, lambda: 0.75, time: 3}]",
                                 "vehicles.0.controller.gamma_Lambda=0.1", "vehicles.0.controller.gain_rule=false"}));
  sim.run();
  const double est = sim.health_estimate(0);
  EXPECT_LT(est, 0.97);  // it has seen the loss
  EXPECT_GT(est, 0.5);
}

// MRAC's implied health reads the bias entry, where a
// collective loss mostly shows. The ideal increment for Lambda_11 = 0.75 is
// c [K_1; m g] with c = 1/0.75 - 1, which reads as exactly 0.75; the same
// loss learnt by the bias entry alone reads as a loss (it read as none when
// the bias entry was left out).
TEST(InnerLoops, MracHealthEstimateReadsTheBiasEntry) {
  Simulation sim(Hover("mrac"));
  const vehicles::InnerLoopModel& m = *sim.inner_model(0);
  vehicles::InnerLoopState s = *sim.inner_state(0);
  const double c = 1.0 / 0.75 - 1.0, mg = m.rotors.params.mass_kg * m.rotors.g_mps2;
  const Eigen::Index n = m.model.n;
  s.law.theta_hat.setZero();
  for (int i : {4, 5, 14}) s.law.theta_hat(i, 0) = c * m.model.K_x(0, i);  // z, vz, int e_z
  s.law.theta_hat(n, 0) = c * mg;
  EXPECT_NEAR(vehicles::CollectiveHealthEstimate(m, s), 0.75, 1e-12);
  s.law.theta_hat.setZero();
  s.law.theta_hat(n, 0) = c * mg;
  const double bias_only = vehicles::CollectiveHealthEstimate(m, s);
  EXPECT_LT(bias_only, 0.9);
  EXPECT_GT(bias_only, 0.75);
}

TEST(InnerLoops, DeadZoneStopsParameterDriftUnderNoise) {
  const std::vector<std::string> noisy = {"duration=60", "noise.position=0.002", "noise.attitude=0.004",
                                          "vehicles.0.controller.gain_scale=0.03"};
  std::vector<std::string> without = noisy;
  without.push_back("vehicles.0.controller.dead_zone=uniform");
  without.push_back("vehicles.0.controller.dead_zone_sigmas=0");
  Simulation with_dz(Hover("mrac", noisy)), no_dz(Hover("mrac", without));
  with_dz.run();
  no_dz.run();
  EXPECT_LT(ThetaNorm(with_dz), 0.5 * ThetaNorm(no_dz));
  EXPECT_GT(ThetaNorm(no_dz), 0.0);
}

// (3.19) sizes each dead-zone "just larger than the maximum
// noise value present" in that error. Flown on the Bullet vehicle with the
// flight tests' noise and delay (ch5_altitude_regulation without its
// failure, several minutes as section 3.5 took), each component's largest
// |e_j - mean e_j| (positions, velocities, angles, rates, integrals alike) is below its
// dead-zone, and the dead-zone is below twice it; the uniform reading puts
// 4 sigma of the largest noise on all sixteen.
TEST(InnerLoops, EachDeadZoneIsAboveItsChannelsHoverNoiseAndBelowTwiceIt) {
  const WorldSpec spec = ParseScenario(
      "duration: 305\ndelay: 0.04\nnoise: {position: 0.001, attitude: 0.002}\n"
      "vehicles:\n  - params: draganflyer_flight\n    position: [0, 0, 1.1]\n"
      "    controller: {type: baseline, calibration: 2.0}\n",
      "hover_noise.yaml", {"seed=7"});
  // The dead-zones an adaptive loop of this vehicle gets (from the simulator's own hover).
  const Eigen::VectorXd dz =
      Simulation(ParseScenario(spec.origin.text, "hover_noise.yaml", {"vehicles.0.controller.type=mrac"}))
          .inner_model(0)
          ->law.robustness.dead_zones;
  // An independent flight (another seed) of the baseline, as long as the one that sized them.
  Simulation sim(spec);
  // With the predictor the motors' four modelled states follow x_t; the law
  // does not adapt on them (their dead-zones are the largest double).
  ASSERT_EQ(dz.size(), 20);
  for (int j = 16; j < 20; ++j) EXPECT_EQ(dz(j), std::numeric_limits<double>::max()) << j;
  std::vector<Eigen::VectorXd> rec;
  long k = 0;
  while (sim.time_s() < spec.duration_s) {
    sim.step();
    if (++k % 10 == 0 && sim.time_s() > 5.0) rec.push_back(sim.inner_state(0)->law.e);
  }
  ASSERT_FALSE(sim.crashed(0));
  // The noise: each component's largest deviation from its mean over the
  // flight (a constant offset is a model error for the bias entry to learn).
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(16), peak = Eigen::VectorXd::Zero(16);
  for (const auto& e : rec) mean += e.head(16) / static_cast<double>(rec.size());
  for (const auto& e : rec) peak = peak.cwiseMax((e.head(16) - mean).cwiseAbs());
  const char* names[16] = {"x",     "vx", "y",   "vy", "z",       "vz",      "phi",     "p",
                           "theta", "q",  "psi", "r",  "int e_x", "int e_y", "int e_z", "int e_psi"};
  for (int j = 0; j < 12; ++j) {
    EXPECT_GT(peak(j), 0.0) << names[j];
    EXPECT_GT(dz(j), peak(j)) << names[j];
    EXPECT_LT(dz(j), 2.0 * peak(j)) << names[j];
  }
  // The integrated errors wander slowly: over five 300 s flights their
  // largest deviation ranged over 2.8-8.6 standard deviations (the design
  // states' over 3.2-5.4), so one flight's maximum is "the maximum noise"
  // only to within a factor of about 3 (vehicles/INNER_LOOPS.md).
  for (int j = 12; j < 16; ++j) {
    EXPECT_GT(dz(j), peak(j) / 3.0) << names[j];
    EXPECT_LT(dz(j), 3.0 * peak(j)) << names[j];
  }
  // The components differ by more than a factor of 10: one value cannot be
  // just above the noise of each.
  EXPECT_GT(dz.maxCoeff(), 10.0 * dz.minCoeff());
}

// The quadrotor's CMRAC in the form of ch. 5, on a step
// recorded after a collective loss: u = K_x x + theta_hat^T phi (3.13), and
// the predictor is the bilinear (5.2).
TEST(InnerLoops, Ch5CmracPredictorIsTheBilinear52OnARecordedStep) {
  Simulation sim(Hover("cmrac", {"duration=6", "failures=[{rotor: all, lambda: 0.75, time: 3}]",
                                 "vehicles.0.controller.gamma_Lambda=0.1", "vehicles.0.controller.cmrac_form=ch5"}));
  sim.run();
  const vehicles::InnerLoopModel& m = *sim.inner_model(0);
  ASSERT_TRUE(m.law.features.bilinear);
  EXPECT_FALSE(m.law.features.reference_delayed) << "reference_model auto: (3.11) for CMRAC";
  control::AdaptiveState s = sim.inner_state(0)->law;
  const control::AdaptiveState before = s;
  ASSERT_GT(std::abs(before.Lambda_hat(0) - 1.0), 1e-6);
  const Eigen::VectorXd x = sim.inner_state(0)->x;
  const Eigen::Vector4d r(0, 0, 1, 0);
  Eigen::VectorXd phi(m.model.N);
  phi.head(m.model.n) = x - m.model.X_eq * r;
  phi(m.model.n) = 1.0;
  const Eigen::VectorXd u = control::Update(m.law, m.model, s, x, r, m.dT);
  const Eigen::VectorXd u_expect = m.model.K_x * x + before.theta_hat.transpose() * phi;
  EXPECT_LT((u - u_expect).norm(), 1e-9 * (1 + u_expect.norm()));
  const Eigen::VectorXd v = s.u_f - m.model.K_x * s.phi_f.head(m.model.n) - before.theta_hat.transpose() * s.phi_f;
  const Eigen::VectorXd yhat = before.Lambda_hat.cwiseProduct(v);
  EXPECT_LT((s.e_Y + s.Y - yhat).norm(), 1e-9 * (1 + yhat.norm()));
}

TEST(InnerLoops, UnknownReadingIsAOneLineError) {
  for (const char* key : {"cmrac_form", "reference_model", "dead_zone"}) {
    try {
      ParseScenario("vehicles:\n  - controller: {type: cmrac}\n", "w.yaml",
                    {std::string("vehicles.0.controller.") + key + "=ch6"});
      FAIL() << "no error for " << key;
    } catch (const ScenarioError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(std::string("vehicles.0.controller.") + key + ": unknown value 'ch6' (known: "),
                std::string::npos)
          << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
}

TEST(InnerLoops, UnknownControllerIsAOneLineError) {
  try {
    ParseScenario("vehicles:\n  - controller: {type: pid}\n", "w.yaml");
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("w.yaml:2:24: error: vehicles.0.controller.type: unknown controller 'pid'", 0), 0u) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos);
  }
}

}  // namespace
}  // namespace raven::worlds
