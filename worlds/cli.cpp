#include "worlds/cli.h"

#include <cstdio>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>

#include "worlds/scenario.h"
#include "worlds/simulation.h"
#ifdef RAVEN_HAVE_F16
#include "worlds/f16/f16_command.h"
#endif
#ifdef RAVEN_HAVE_RENDER
#include "worlds/render_command.h"
#endif

namespace raven {
namespace {

void PrintSummary(const worlds::RunSummary& s, const std::string& out_dir) {
  std::printf("scenario %s  seed %llu  build %s\n", s.scenario.c_str(), static_cast<unsigned long long>(s.seed),
              s.build.c_str());
  std::printf("simulated %.2f s in %.2f s wall (%.1fx real time), %lld steps, state hash %s\n", s.simulated_s,
              s.wall_s, s.wall_s > 0 ? s.simulated_s / s.wall_s : 0.0, s.steps, s.state_hash.c_str());
  std::printf("%-10s %8s %10s %10s %12s  %s\n", "vehicle", "crashed", "max err m", "rms err m", "min sep m",
              "nearest");
  for (const auto& v : s.vehicles)
    std::printf("%-10s %8s %10.4f %10.4f %12.4f  %s\n", v.name.c_str(), v.crashed ? "yes" : "no",
                v.max_position_error_m, v.rms_position_error_m, v.min_separation_m, v.nearest_object.c_str());
  for (const auto& e : s.events)
    std::printf("  t = %7.3f s  %-9s %-8s %s\n", e.t_s, e.vehicle.c_str(), e.kind.c_str(), e.detail.c_str());
  if (!out_dir.empty()) std::printf("wrote %s/timeseries.csv and %s/summary.json\n", out_dir.c_str(), out_dir.c_str());
}

std::string DefaultOutDir(const std::string& world) {
  std::string stem = std::filesystem::path(world).stem().string();
  return "out/" + (stem.empty() ? std::string("run") : stem);
}

}  // namespace

int CliMain(int argc, char** argv) {
  CLI::App app{"Raven: adaptive flight control of quadrotor swarms on Bullet and FCL.", "raven"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("raven 0.1.0 (build ") + worlds::BuildHash() + ")");

  // raven run
  std::string world;
  std::string out_dir;
  long long seed = -1;
  std::vector<std::string> sets;
  bool quiet = false;
  CLI::App* run = app.add_subcommand("run", "Run a scenario file; write timeseries.csv and summary.json.");
  run->add_option("world", world, "Scenario file (YAML), e.g. worlds/hover.yaml")->required();
  run->add_option("--out", out_dir, "Output folder (default: out/<scenario name>)");
  CLI::Option* seed_opt = run->add_option("--seed", seed, "Run seed, a whole number >= 0 (overrides the scenario's seed)");
  run->add_option("--set", sets, "Override a scenario key by dotted path, e.g. --set duration=2 "
                                 "--set vehicles.0.mass=0.6 (repeatable)");
  run->add_flag("--quiet,-q", quiet, "No progress line");

  // raven validate
  std::string vworld;
  std::vector<std::string> vsets;
  CLI::App* validate = app.add_subcommand("validate", "Check a scenario file without running it.");
  validate->add_option("world", vworld, "Scenario file (YAML)")->required();
  validate->add_option("--set", vsets, "Override a scenario key by dotted path (repeatable)");

#ifdef RAVEN_HAVE_F16
  f16::add_command(app);
#endif
#ifdef RAVEN_HAVE_RENDER
  worlds::AddRenderCommand(app);
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a subcommand's callback failed; it has said why
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "raven: error: %s (see raven --help)\n", e.what());
    return 2;
  } catch (const worlds::ScenarioError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "raven: error: %s\n", e.what());
    return 1;
  }

  try {
    if (*validate) {
      const worlds::WorldSpec spec = worlds::LoadScenario(vworld, vsets);
      std::printf("%s: ok (%zu vehicle%s, %zu obstacle%s, %zu failure%s, %.1f s)\n", vworld.c_str(),
                  spec.vehicles.size(), spec.vehicles.size() == 1 ? "" : "s", spec.obstacles.size(),
                  spec.obstacles.size() == 1 ? "" : "s", spec.failures.size(), spec.failures.size() == 1 ? "" : "s",
                  spec.duration_s);
      return 0;
    }
    if (*run) {
      worlds::WorldSpec spec = worlds::LoadScenario(world, sets);
      if (seed_opt->count() > 0 && seed < 0) {
        std::fprintf(stderr, "raven: error: --seed: must be a whole number >= 0, got %lld\n", seed);
        return 2;
      }
      if (seed_opt->count() > 0) spec.seed = static_cast<uint64_t>(seed);
      if (out_dir.empty()) out_dir = DefaultOutDir(world);
      worlds::Simulation sim(spec);
      worlds::RunOptions opts;
      opts.out_dir = out_dir;
      opts.progress = !quiet;
      opts.scenario_path = world;
      const worlds::RunSummary s = sim.run(opts);
      PrintSummary(s, out_dir);
      return 0;
    }
  } catch (const worlds::ScenarioError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "raven: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace raven
