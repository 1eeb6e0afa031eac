// `raven bench`: options of the performance harness (worlds/experiments/bench.h).
#include "worlds/cli/commands.h"

#include <memory>

#include <CLI/CLI.hpp>

#include "worlds/cli/internal/common.h"
#include "worlds/experiments/bench.h"

namespace raven::worlds {

void AddBenchCommand(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* s = app.add_subcommand(
      "bench",
      "Performance harness: Bullet-only floor, the full mission step for 1-64 vehicles and their ratio, "
      "per-part and per-law costs, a sweep mission's setup cost, a sweep on 1 thread and all cores, memory, "
      "rendering, peer workloads; in the full run also the thesis's sweep of 2880 missions on all cores "
      "(minutes: 9-14 on this shared 2-core machine; it prints the sweep's progress) and raven plot of a 30 s, "
      "3-vehicle run.");
  s->add_flag("--quick", a->quick,
              "Small workloads (a smoke run for CI, under 30 s); leaves out sweep2880 and plot "
              "unless --only names them (then 32 of the 2880 missions, extrapolated)");
  s->add_option("--out", a->out,
                "Also write every figure (median, min, max, samples, load) to this JSON file "
                "(a name ending in .json; another extension is refused)");
  s->add_option("--only", a->only,
                "Comma list of sections: physics, mission, parts, setup, laws, dynamics, sweep, memory, render, "
                "peers, env (Env and VecEnv), sweep2880 (the 2880-mission sweep, minutes), plot");
  s->add_option("--reps", a->reps, "Measured repetitions per figure after the warm-up (default 3)");
  s->add_option("--worlds", a->worlds,
                "Folder with circle_pillar.yaml, hover.yaml and default.yaml (default: worlds/ of the data folder, "
                "raven --version)");
  s->callback([a]() {
    if (!a->out.empty()) cli::CheckExtension(a->out, ".json", "--out", "the figures are written as JSON");
    RunBench(*a);
  });
}

}  // namespace raven::worlds
