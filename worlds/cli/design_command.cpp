// `raven design`: print one vehicle's inner-loop design (LQR gains,
// reference-model poles, the (3.23) gains and the gains in use).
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
  const vehicles::RotorSetModel rotors = vehicles::RotorSetModel::FromParams(v.params, spec.gravity_mps2);
  const vehicles::NoiseLevels nl{spec.noise.position.sigma, spec.noise.velocity.sigma, spec.noise.attitude.sigma,
                                 spec.noise.rate.sigma};
  const vehicles::InnerLoopModel m =
      vehicles::CompileInnerLoop(cfg, rotors, 1.0 / spec.rates.controller_hz, DesignDelay(spec), nl);
  const Eigen::IOFormat fmt(4, 0, " ", "\n", "  [", "]");
  std::printf("vehicle %s: inner loop %s, controller dT %.4f s, delay in the law %.3f s\n", v.name.c_str(),
              cfg.law.c_str(), m.dT, m.model.tau);
  std::printf("extended state x_t: [x vx y vy z vz phi p theta q psi r | Ix Iy Iz Ipsi]\n");
  std::printf("LQR gains K_x (u = K_x x_t, rows dU1 U2 U3 U4):\n");
  std::cout << m.model.K_x.format(fmt) << "\n";
  const Eigen::VectorXcd eig = m.model.A_m.eigenvalues();
  std::printf("reference model A_m eigenvalues (rad/s):\n");
  for (Eigen::Index k = 0; k < eig.size(); ++k)
    std::printf("  %9.4f %+9.4fi   (time constant %.3f s)\n", eig(k).real(), eig(k).imag(), -1.0 / eig(k).real());
  const Eigen::VectorXd g323 = vehicles::Gains323(m.model, cfg.lambda_bar, cfg.r_max, 1e-3);
  std::printf("(3.23) gains for Lambda_bar = %.2f, r_max = %.2f m (regressor [x_t, r, 1]):\n", cfg.lambda_bar, cfg.r_max);
  std::cout << g323.transpose().format(fmt) << "\n";
  std::printf("gains in use (Gamma_theta diagonal):\n");
  std::cout << m.model.Gamma_theta.transpose().format(fmt) << "\n";
  std::printf("dead-zone %.4g, theta_max %.4g, gamma_Lambda %.4g, gamma_c %.4g\n", m.law.dead_zone,
              m.law.theta_max, m.law.gamma_Lambda, m.law.gamma_c);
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
  design->add_option("world", a->world, "Scenario file (YAML)")->required();
  design->add_option("--vehicle", a->vehicle, "Vehicle index (default 0)");
  design->add_option("--set", a->sets, "Override a scenario key by dotted path (repeatable)");
  design->callback([a]() { RunDesignCommand(*a); });
}

}  // namespace raven::worlds
