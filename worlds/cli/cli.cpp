#include "worlds/cli/cli.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>

#include "engine/log.h"

#include "worlds/experiments/compare.h"
#include "worlds/cli/commands.h"
#include "worlds/experiments/command_error.h"
#include "worlds/scenario/scenario.h"
#include "worlds/sim/mission_renderer.h"
#include "worlds/sim/reproduce.h"
#include "worlds/sim/simulation.h"
#include "worlds/cli/commands.h"
#include "render/renderer.h"
#include "render/video.h"
#include <climits>
#include <cstdint>
#include <memory>
#include <optional>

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

void PrintDesign(const worlds::WorldSpec& spec, int i) {
  const worlds::VehicleSpec& v = spec.vehicles[i];
  vehicles::InnerLoopConfig cfg = v.controller.inner;
  if (v.controller.type == "hover_pd") cfg.law = "baseline";
  const vehicles::RotorSetModel rotors = vehicles::RotorSetModel::FromParams(v.params, spec.gravity_mps2);
  const vehicles::NoiseLevels nl{spec.noise.position.sigma, spec.noise.velocity.sigma, spec.noise.attitude.sigma,
                                 spec.noise.rate.sigma};
  const vehicles::InnerLoopModel m =
      vehicles::CompileInnerLoop(cfg, rotors, 1.0 / spec.rates.controller_hz, worlds::DesignDelay(spec), nl);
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

// Empty if files can be written in `dir` (created if need be), else why not.
std::string CheckOutDir(const std::string& dir) { return engine::CheckWritableDir(dir, "--out"); }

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
  CLI::App* run = app.add_subcommand("run", "Run a scenario file; write timeseries.csv and summary.json. "
                                            "Exit 3 if the state watchdog finds a NaN, an infinity or a runaway "
                                            "value (diagnosis in fault.json).");
  run->add_option("world", world, "Scenario file (YAML), e.g. worlds/hover.yaml, or a run's summary.json "
                                  "to run it again exactly")->required();
  run->add_option("--out", out_dir, "Output folder (default: out/<scenario name>)");
  CLI::Option* seed_opt = run->add_option("--seed", seed, "Run seed, a whole number >= 0 (overrides the scenario's seed)");
  run->add_option("--set", sets, "Override a scenario key by dotted path, e.g. --set duration=2 "
                                 "--set vehicles.0.mass=0.6 (repeatable)");
  run->add_flag("--quiet,-q", quiet, "No progress line");
  std::string rrender, rsize = "1280x720", rcamera;
  run->add_option("--render", rrender, "Also render the run to this video (.mp4), as raven render does");
  run->add_option("--size", rsize, "Video size WIDTHxHEIGHT (default 1280x720)");
  run->add_option("--camera", rcamera, "birdseye, perspective or follow:NAME (default: the scenario's, else birdseye)");
  std::vector<std::string> sweep_point;
  run->add_option("--sweep-point", sweep_point, "DIR INDEX: re-fly row INDEX of the sweep in DIR (with its time "
                                                "series, into --out, default DIR/points/INDEX) and check the row")
      ->expected(2);

  // raven validate
  std::string vworld;
  std::vector<std::string> vsets;
  CLI::App* validate = app.add_subcommand("validate", "Check a scenario file without running it.");
  validate->add_option("world", vworld, "Scenario file (YAML)")->required();
  validate->add_option("--set", vsets, "Override a scenario key by dotted path (repeatable)");

  // raven compare
  std::string cworld, cinner = "baseline,mrac,cmrac", cout_dir;
  std::vector<std::string> csets;
  long long cseed = -1;
  bool cquiet = false;
  CLI::App* compare = app.add_subcommand("compare", "Fly a scenario once per inner loop and tabulate the figures side by side.");
  compare->add_option("world", cworld, "Scenario file (YAML)")->required();
  compare->add_option("--inner", cinner, "Comma-separated inner loops (baseline, mrac, cmrac, apc, bgf, capc, tdr)")
      ->capture_default_str();
  compare->add_option("--out", cout_dir, "Output folder (default: out/<scenario>_compare): a folder per run, "
                                         "compare.csv and compare.md");
  std::string couter;
  compare->add_option("--outer", couter, "Comma-separated outer loops for formation worlds (baseline, adaptive), "
                                         "crossed with --inner");
  CLI::Option* cseed_opt = compare->add_option("--seed", cseed, "Run seed for every run (overrides the scenario's)");
  compare->add_option("--set", csets, "Override a scenario key in every run (repeatable)");
  compare->add_flag("--quiet,-q", cquiet, "No progress lines");
  std::string crender, csize = "1280x720";
  compare->add_option("--render", crender, "Also write one video with the runs side by side (2 columns), "
                                           "synchronised in simulated time, e.g. compare.mp4");
  compare->add_option("--size", csize, "Size of that video, WIDTHxHEIGHT (default 1280x720)");

  // raven design
  std::string dworld;
  std::vector<std::string> dsets;
  int dvehicle = 0;
  CLI::App* design = app.add_subcommand(
      "design", "Print a vehicle's inner-loop design: LQR gains (3.10), reference-model poles (3.11), (3.23) gains.");
  design->add_option("world", dworld, "Scenario file (YAML)")->required();
  design->add_option("--vehicle", dvehicle, "Vehicle index (default 0)");
  design->add_option("--set", dsets, "Override a scenario key by dotted path (repeatable)");

  worlds::AddSweepCommand(app);
  worlds::AddBenchCommand(app);
  worlds::AddF16Command(app);
  worlds::AddAnalysisCommands(app);  // margin, df, gains
  worlds::AddRenderCommand(app);

  // One handler for every command: bad input exits 2 with one line, a
  // failure while running exits 1.
  try {
    // "raven flyy ...": name the unknown command rather than CLI11's "a subcommand is required".
    if (argc > 1 && argv[1][0] != '-') {
      std::string known;
      bool found = false;
      for (const CLI::App* c : app.get_subcommands({})) {
        known += (known.empty() ? "" : ", ") + c->get_name();
        found = found || c->check_name(argv[1]);
      }
      if (!found) {
        std::fprintf(stderr, "raven: error: unknown command '%s' (known: %s)\n", argv[1], known.c_str());
        return 2;
      }
    }
    app.parse(argc, argv);
    if (*validate) {
      const worlds::WorldSpec spec = worlds::LoadScenario(vworld, vsets);
      const worlds::Simulation compiled(spec);  // the inner loops' designs can fail too
      std::printf("%s: ok (%zu vehicle%s, %zu obstacle%s, %zu failure%s, %.1f s)\n", vworld.c_str(),
                  spec.vehicles.size(), spec.vehicles.size() == 1 ? "" : "s", spec.obstacles.size(),
                  spec.obstacles.size() == 1 ? "" : "s", spec.failures.size(), spec.failures.size() == 1 ? "" : "s",
                  spec.duration_s);
      return 0;
    }
    if (*compare) {
      worlds::CompareOptions co;
      co.inner.clear();
      std::stringstream ss(cinner);
      for (std::string item; std::getline(ss, item, ',');) {
        static const std::vector<std::string> known = {"baseline", "mrac", "cmrac", "apc", "bgf", "capc", "tdr"};
        if (std::find(known.begin(), known.end(), item) == known.end()) {
          std::fprintf(stderr, "raven: error: --inner: unknown inner loop '%s' (known: baseline, mrac, cmrac, apc, bgf, capc, tdr)\n",
                       item.c_str());
          return 2;
        }
        co.inner.push_back(item);
      }
      if (co.inner.empty()) {
        std::fprintf(stderr, "raven: error: --inner: give at least one inner loop\n");
        return 2;
      }
      if (cseed_opt->count() > 0 && cseed < 0) {
        std::fprintf(stderr, "raven: error: --seed: must be a whole number >= 0, got %lld\n", cseed);
        return 2;
      }
      std::stringstream so(couter);
      for (std::string item; std::getline(so, item, ',');) {
        if (item != "baseline" && item != "adaptive") {
          std::fprintf(stderr, "raven: error: --outer: unknown outer loop '%s' (known: baseline, adaptive)\n", item.c_str());
          return 2;
        }
        co.outer.push_back(item);
      }
      co.seed = cseed_opt->count() > 0 ? cseed : -1;
      co.sets = csets;
      co.progress = !cquiet;
      co.out_dir = cout_dir.empty() ? DefaultOutDir(cworld) + "_compare" : cout_dir;
      if (const std::string bad = CheckOutDir(co.out_dir); !bad.empty()) {
        std::fprintf(stderr, "raven: error: %s\n", bad.c_str());
        return 2;
      }
      // One tile per run, kept in memory, composed into one video at the end.
      std::vector<std::vector<render::Image>> tiles;
      int W = 0, H = 0;
      if (!crender.empty()) {
        if (std::sscanf(csize.c_str(), "%dx%d", &W, &H) != 2 || W <= 0 || H <= 0 || W % 4 || H % 4) {
          std::fprintf(stderr, "raven: error: --size: expected WIDTHxHEIGHT, both multiples of 4, got '%s'\n", csize.c_str());
          return 2;
        }
        {
          // The video's folder must be writable before any simulation time is spent.
          const std::string bad = engine::CheckWritableFile(crender, "--render");
          if (!bad.empty()) {
            std::fprintf(stderr, "raven: error: %s\n", bad.c_str());
            return 2;
          }
        }
        const size_t n = co.inner.size() * std::max<size_t>(1, co.outer.size());
        tiles.resize(n);
        auto renderers = std::make_shared<std::vector<std::unique_ptr<worlds::MissionRenderer>>>(n);
        co.make_observer = [&tiles, renderers, W, H, n](size_t k, const worlds::WorldSpec& spec, const std::string& label) {
          worlds::RenderOptions ro;
          const int cols = n > 1 ? 2 : 1, rows = static_cast<int>((n + 1) / 2);
          ro.width = W / cols;
          ro.height = H / rows;
          ro.width -= ro.width % 2;
          ro.height -= ro.height % 2;
          ro.overlay = {"RUN: " + label};
          const std::string bad = worlds::ValidateRenderOptions(spec, ro);
          if (!bad.empty()) throw std::runtime_error(bad);
          (*renderers)[k] = std::make_unique<worlds::MissionRenderer>(spec, ro);
          worlds::MissionRenderer* mr = (*renderers)[k].get();
          std::vector<render::Image>* out = &tiles[k];
          return std::function<void(const worlds::Simulation&)>([mr, out](const worlds::Simulation& sim) {
            if (const render::Image* img = mr->observe(sim)) out->push_back(*img);
          });
        };
      }
      const worlds::CompareResult r = worlds::RunCompare(cworld, co);
      std::printf("%s", worlds::CompareMarkdown(r).c_str());
      if (!crender.empty()) {
        // Synchronised on the failure: each run's tiles start so that its
        // failure falls on the same output frame (runs without one start at 0).
        const double fps = worlds::RenderOptions{}.fps;
        std::vector<size_t> shift(tiles.size(), 0);
        long long first_fail = -1;
        std::vector<long long> fail_frame(tiles.size(), -1);
        for (size_t k = 0; k < tiles.size(); ++k)
          for (const auto& e : r.runs[k].events)
            if (e.kind == "failure" && fail_frame[k] < 0) fail_frame[k] = std::llround(e.t_s * fps);
        for (long long f : fail_frame)
          if (f >= 0 && (first_fail < 0 || f < first_fail)) first_fail = f;
        for (size_t k = 0; k < tiles.size(); ++k)
          if (fail_frame[k] >= 0) shift[k] = static_cast<size_t>(fail_frame[k] - first_fail);
        size_t frames = SIZE_MAX;
        for (size_t k = 0; k < tiles.size(); ++k)
          frames = std::min(frames, tiles[k].size() > shift[k] ? tiles[k].size() - shift[k] : 0);
        const int cols = tiles.size() > 1 ? 2 : 1;
        std::vector<const render::Image*> first;
        for (const auto& t : tiles) first.push_back(&t[0]);
        const render::Image probe = render::ComposeGrid(first, cols);
        render::VideoOptions vo;
        vo.width = probe.width;
        vo.height = probe.height;
        render::VideoEncoder enc(crender, vo);
        for (size_t f = 0; f < frames; ++f) {
          std::vector<const render::Image*> row;
          for (size_t k = 0; k < tiles.size(); ++k) row.push_back(&tiles[k][f + shift[k]]);
          enc.write(render::ComposeGrid(row, cols));
        }
        enc.finish();
        std::printf("wrote %s (%zu frames, %dx%d, runs side by side, synchronised on the failure)\n", crender.c_str(),
                    frames, probe.width, probe.height);
      }
      std::printf("wrote %s/compare.csv, %s/compare.md and a folder per run\n", co.out_dir.c_str(), co.out_dir.c_str());
      // A run the watchdog stopped is a failed run of the comparison: one line each, exit 3.
      int faults = 0;
      for (size_t k = 0; k < r.runs.size(); ++k) {
        if (!r.runs[k].fault) continue;
        ++faults;
        std::fprintf(stderr, "raven: numerical fault in run %s: %s, seed %llu; see its fault.json\n", r.labels[k].c_str(),
                     r.runs[k].fault->describe().c_str(), static_cast<unsigned long long>(r.runs[k].seed));
      }
      if (faults > 0) return 3;
      return 0;
    }
    if (*design) {
      const worlds::WorldSpec spec = worlds::LoadScenario(dworld, dsets);
      if (dvehicle < 0 || dvehicle >= static_cast<int>(spec.vehicles.size())) {
        std::fprintf(stderr, "raven: error: --vehicle: no vehicle %d (the scenario has %zu)\n", dvehicle,
                     spec.vehicles.size());
        return 2;
      }
      const worlds::Simulation compiled(spec);  // a design without a solution is a located scenario error
      PrintDesign(spec, dvehicle);
      return 0;
    }
    if (*run && !sweep_point.empty()) {
      if (!sets.empty() || seed_opt->count() > 0) {
        std::fprintf(stderr, "raven: error: --sweep-point: the sweep fixes the scenario and seed; drop --set and --seed\n");
        return 2;
      }
      const std::string dir = sweep_point[0];
      return worlds::RunSweepPoint(world, dir, sweep_point[1], out_dir.empty() ? dir + "/points/" + sweep_point[1] : out_dir);
    }
    if (*run) {
      // A summary.json: the recorded scenario, overrides and seed (plus any --set given now).
      std::optional<worlds::RecordedRun> recorded;
      if (worlds::IsRunSummary(world)) recorded = worlds::LoadRunSummary(world);
      worlds::WorldSpec spec = recorded ? recorded->spec : worlds::LoadScenario(world, sets);
      if (recorded && !sets.empty()) {
        const uint64_t recorded_seed = spec.seed;
        std::vector<std::string> all = spec.overrides;
        all.insert(all.end(), sets.begin(), sets.end());
        spec = worlds::ParseScenario(spec.text, world + " (scenario_text)", all);
        spec.source = recorded->spec.source;
        spec.name = recorded->spec.name;
        spec.seed = recorded_seed;
      }
      if (seed_opt->count() > 0 && seed < 0) {
        std::fprintf(stderr, "raven: error: --seed: must be a whole number >= 0, got %lld\n", seed);
        return 2;
      }
      if (seed_opt->count() > 0) spec.seed = static_cast<uint64_t>(seed);
      if (out_dir.empty()) out_dir = DefaultOutDir(world);
      if (const std::string bad = CheckOutDir(out_dir); !bad.empty()) {
        std::fprintf(stderr, "raven: error: %s\n", bad.c_str());
        return 2;
      }
      worlds::Simulation sim(spec);
      worlds::RunOptions opts;
      opts.out_dir = out_dir;
      opts.progress = !quiet;
      opts.scenario_path = recorded ? spec.source : world;
      opts.command.assign(argv, argv + argc);
      std::unique_ptr<worlds::MissionRenderer> mr;
      if (!rrender.empty()) {
        worlds::RenderOptions ro;
        ro.video_path = rrender;
        if (std::sscanf(rsize.c_str(), "%dx%d", &ro.width, &ro.height) != 2) {
          std::fprintf(stderr, "raven: error: --size: expected WIDTHxHEIGHT, got '%s'\n", rsize.c_str());
          return 2;
        }
        if (!rcamera.empty()) ro.camera = rcamera;
        else if (!spec.camera.empty()) ro.camera = spec.camera;
        const std::string bad = worlds::ValidateRenderOptions(spec, ro);
        if (!bad.empty()) {
          std::fprintf(stderr, "raven: error: %s\n", bad.c_str());
          return 2;
        }
        mr = std::make_unique<worlds::MissionRenderer>(spec, ro);
        opts.observer = [&mr](const worlds::Simulation& s) { mr->observe(s); };
      }
      const worlds::RunSummary s = sim.run(opts);
      if (mr) {
        mr->finish();
        std::printf("wrote %s (%lld frames)\n", rrender.c_str(), mr->frames());
      }
      PrintSummary(s, out_dir);
      if (s.fault) {
        std::fprintf(stderr, "raven: numerical fault: %s, seed %llu; last states in %s/fault.json\n",
                     s.fault->describe().c_str(), static_cast<unsigned long long>(s.seed), out_dir.c_str());
        return 3;
      }
      if (recorded && sets.empty() && seed_opt->count() == 0) {
        if (s.state_hash != recorded->state_hash) {
          std::fprintf(stderr, "raven: error: not reproduced: state hash %s, %s recorded %s (build %s, now %s)\n",
                       s.state_hash.c_str(), world.c_str(), recorded->state_hash.c_str(), recorded->build.c_str(),
                       s.build.c_str());
          return 1;
        }
        std::printf("reproduced %s: same state hash %s\n", world.c_str(), s.state_hash.c_str());
      }
      return 0;
    }
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a subcommand's callback failed; it has said why
  } catch (const worlds::CommandFailed& e) {
    return e.code();  // an experiment failed; it has said why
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
  return 0;
}

}  // namespace raven
