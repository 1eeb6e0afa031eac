// `raven design`: print one vehicle's inner-loop design (LQR gains,
// reference-model poles, the (3.23) gains and the gains in use).
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "worlds/cli/commands.h"
#include "worlds/cli/internal/common.h"
#include "worlds/scenario/scenario.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {
namespace {

struct DesignArgs {
  std::string world;
  std::vector<std::string> sets;
  int vehicle = 0;
};

void PrintDesign(const WorldSpec& spec, int i) {
  const VehicleSpec& v = spec.vehicles[i];
  vehicles::InnerLoopConfig cfg = v.controller.inner;
  if (v.controller.type == "hover_pd") cfg.law = "baseline";
  if (cfg.v_max < 0.0) cfg.v_max = CommandVelocityStep(spec, static_cast<size_t>(i));
  const vehicles::RotorSetModel rotors = vehicles::RotorSetModel::FromParams(v.params, spec.physics.gravity_mps2);
  const vehicles::NoiseLevels nl{spec.noise.position.sigma, spec.noise.velocity.sigma, spec.noise.attitude.sigma,
                                 spec.noise.rate.sigma, 1.0 / spec.rates.sensor_hz};
  const vehicles::InnerLoopModel m =
      vehicles::CompileInnerLoop(cfg, rotors, 1.0 / spec.rates.controller_hz, DesignDelay(spec), nl);
  const Eigen::IOFormat fmt(4, 0, " ", "\n", "  [", "]");
  std::printf("vehicle %s: inner loop %s, controller dT %.4f s\n", v.name.c_str(), cfg.law.c_str(), m.dT);
  if (m.predictive)
    std::printf(
        "delay in the design %.3f s: a predictor over %d controller steps (x(t + tau) from the buffered inputs)\n",
        m.delay_s, m.p);
  else
    std::printf("delay in the design %.3f s: none in the LQR; in the law %.3f s (controller.predictor: false)\n",
                m.delay_s, m.model.tau);
  std::printf("extended state x_t: [x vx y vy z vz phi p theta q psi r | Ix Iy Iz Ipsi%s]\n",
              m.n_w ? " | w1 w2 w3 w4 (motor lag)" : "");
  std::printf("LQR gains K_x (u = K_x x_t, rows dU1 U2 U3 U4):\n");
  std::cout << m.model.K_x.format(fmt) << "\n";
  const Eigen::VectorXcd eig = m.model.A_m.eigenvalues();
  std::printf("reference model A_m eigenvalues (rad/s):\n");
  for (Eigen::Index k = 0; k < eig.size(); ++k)
    std::printf("  %9.4f %+9.4fi   (time constant %.3f s)\n", eig(k).real(), eig(k).imag(), -1.0 / eig(k).real());
  // The design model's closed loop with the delay in it, as continuous modes
  // s = ln(z) / dT; the delay buffer's poles at z = 0 are dead-beat.
  const Eigen::VectorXcd zp = vehicles::DesignClosedLoopPoles(m);
  std::vector<std::pair<double, std::complex<double>>> modes;  // (damping, s)
  int deadbeat = 0;
  double zmax = 0.0;
  for (Eigen::Index k = 0; k < zp.size(); ++k) {
    zmax = std::max(zmax, std::abs(zp(k)));
    if (std::abs(zp(k)) < 1e-2) {  // settles within a step: the delay buffer's, at 0 but for rounding
      ++deadbeat;
      continue;
    }
    const std::complex<double> sk = std::log(zp(k)) / m.dT;
    if (sk.imag() < -1e-12) continue;  // one of each conjugate pair
    const double wn = std::abs(sk);
    modes.push_back({wn > 0 ? -sk.real() / wn : 1.0, sk});
  }
  std::sort(modes.begin(), modes.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::printf(
      "closed loop of the design model with the delay (%s), %zu modes, least damped first; "
      "largest |z| %.6f (%s):\n",
      m.predictive ? "LQR on the predicted state" : "LQR on the measured state", modes.size(), zmax,
      zmax < 1.0 ? "stable" : "UNSTABLE");
  for (const auto& [zeta, sk] : modes)
    std::printf("  s = %9.4f %+9.4fi rad/s   %7.3f Hz   damping %6.3f\n", sk.real(), sk.imag(),
                std::abs(sk) / (2 * M_PI), zeta);
  if (deadbeat)
    std::printf("  and %d dead-beat poles, |z| < 0.01 (the delay buffer, at z = 0 in exact arithmetic)\n", deadbeat);
  if (!modes.empty()) std::printf("least damping ratio %.3f\n", modes.front().first);
  const Eigen::VectorXd g323 = vehicles::Gains323(m.model, cfg.lambda_bar, cfg.r_max, 1e-3);
  std::printf("(3.23) gains for Lambda_bar = %.2f, r_max = %.2f m (regressor [x - x_eq(r), 1]):\n", cfg.lambda_bar,
              cfg.r_max);
  std::cout << g323.transpose().format(fmt) << "\n";
  if (cfg.law != "baseline" && cfg.gamma.size() == 0) {
    if (cfg.gain_rule)
      std::printf(
          "gain rule: %.4g of (3.23), the largest stable on the design plant at a true delay of %.3f s, after a "
          "%.3g m step (r_max / 10), without a failure%s%s%s%s%s; times gain_scale %.4g\n",
          m.gain_fraction, m.gain_test_delay_s, 0.1 * cfg.r_max,
          m.gain_test_lambda < 1 ? (", rotor 1 at lambda " + std::to_string(m.gain_test_lambda).substr(0, 5)).c_str()
                                 : "",
          m.gain_test_collective < 1
              ? (", every rotor at lambda " + std::to_string(m.gain_test_collective).substr(0, 5)).c_str()
              : "",
          m.gain_test_v_step > 0
              ? (", a command velocity step of " + std::to_string(m.gain_test_v_step).substr(0, 5) + " m/s").c_str()
              : "",
          m.gain_rule_why.empty() ? "" : "; refused ", m.gain_rule_why.c_str(), cfg.gain_scale);
    else
      std::printf("gain rule off: (3.23) times gain_scale %.4g\n", cfg.gain_scale);
  }
  std::printf("gains in use (Gamma_theta diagonal):\n");
  std::cout << m.model.Gamma_theta.transpose().format(fmt) << "\n";
  std::printf("dead-zone %.4g, theta_max %.4g, gamma_Lambda %.4g, gamma_c %.4g\n", m.law.robustness.dead_zone,
              m.law.robustness.theta_max, m.law.gains.gamma_Lambda, m.law.gains.gamma_c);
}

void RunDesignCommand(const DesignArgs& a) {
  const WorldSpec spec = LoadScenario(a.world, a.sets);
  if (a.vehicle < 0 || a.vehicle >= static_cast<int>(spec.vehicles.size()))
    cli::Fail("--vehicle: no vehicle " + std::to_string(a.vehicle) + " (the scenario has " +
                  std::to_string(spec.vehicles.size()) + ")",
              2);
  const Simulation compiled(spec);  // a design without a solution is a located scenario error
  PrintDesign(spec, a.vehicle);
}

}  // namespace

void AddDesignCommand(CLI::App& app) {
  auto a = std::make_shared<DesignArgs>();
  CLI::App* design = app.add_subcommand(
      "design", "Print a vehicle's inner-loop design: LQR gains (3.10), reference-model poles (3.11), (3.23) gains.");
  design->add_option("world", a->world, "Scenario file (YAML), or a built-in world's name")
      ->required()
      ->transform([](std::string w) { return cli::ResolveWorld(w); }, "", "");
  design->add_option("--vehicle", a->vehicle, "Vehicle index (default 0)");
  design->add_option("--set", a->sets, "Override a scenario key by dotted path (repeatable)");
  design->callback([a]() { RunDesignCommand(*a); });
}

}  // namespace raven::worlds
