// `raven run`: fly one scenario (or a run's summary.json again, checking the
// state hash), optionally render it; --sweep-point re-flies a sweep's row.
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "engine/log.h"
#include "worlds/cli/commands.h"
#include "worlds/cli/internal/common.h"
#include "worlds/scenario/scenario.h"
#include "worlds/mission_render/mission_renderer.h"
#include "worlds/sim/reproduce.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {
namespace {

using cli::Fail;

struct RunArgs {
  std::string world, out_dir;
  std::string seed;  // --seed, parsed by cli::ParseSeed
  std::vector<std::string> sets;
  bool quiet = false;
  std::string render, size = "1280x720", camera;
  double render_from_s = 0.0;
  std::vector<std::string> sweep_point;  // DIR INDEX
  std::vector<std::string> command;      // the whole command line, recorded in summary.json
};

// --sweep-point DIR INDEX: the sweep fixes scenario and seed.
void RunSweepPointCommand(const RunArgs& a, const CLI::Option& seed_opt) {
  if (!a.sets.empty() || seed_opt.count() > 0)
    Fail("--sweep-point: the sweep fixes the scenario and seed; drop --set and --seed", 2);
  const std::string& dir = a.sweep_point[0];
  const std::string out = a.out_dir.empty() ? dir + "/points/" + a.sweep_point[1] : a.out_dir;
  if (a.out_dir.empty())
    if (const std::string bad = engine::RefuseLinkedFolder(dir + "/points"); !bad.empty()) Fail(bad, 2);
  cli::RefuseInputsFolder(out, dir + "/sweep.json",
                          "the sweep being re-flown, whose summary.json this run's would replace");
  if (const int code = RunSweepPoint(a.world, dir, a.sweep_point[1], out)) throw CLI::RuntimeError(code);
}

// The scenario to fly: from a YAML file, or the one a summary.json recorded
// (its overrides and seed, plus any --set given now, on its scenario text).
WorldSpec LoadRunSpec(const RunArgs& a, std::optional<RecordedRun>* recorded) {
  if (IsRunSummary(a.world)) *recorded = LoadRunSummary(a.world);
  WorldSpec spec = *recorded ? (*recorded)->spec : LoadScenario(a.world, a.sets);
  if (*recorded && !a.sets.empty()) {
    const uint64_t recorded_seed = spec.seed;
    std::vector<std::string> all = spec.origin.overrides;
    all.insert(all.end(), a.sets.begin(), a.sets.end());
    spec = ParseScenario(spec.origin.text, a.world + " (scenario_text)", all);
    spec.origin.source = (*recorded)->spec.origin.source;
    spec.name = (*recorded)->spec.name;
    spec.seed = recorded_seed;
  }
  return spec;
}

// The --render video's options (none without --render); bad options fail
// with exit 2, before the output folder is made.
std::optional<RenderOptions> RunRenderOptions(const RunArgs& a, const WorldSpec& spec) {
  if (a.render.empty()) {
    if (a.render_from_s != 0.0) Fail("--render-from: give the video with --render", 2);
    return std::nullopt;
  }
  RenderOptions ro;
  ro.video_path = a.render;
  cli::ParseSize(a.size, "--size", &ro.width, &ro.height);
  if (!a.camera.empty())
    ro.camera = a.camera;
  else if (!spec.camera.empty())
    ro.camera = spec.camera;
  if (const std::string from = ValidateRenderFrom(spec, a.render_from_s, ro.fps); !from.empty())
    Fail("--render-from: " + from, 2);
  ro.from_s = a.render_from_s;
  const std::string bad = ValidateRenderOptions(spec, ro);
  if (!bad.empty()) Fail(bad, 2);
  if (const std::string busy = engine::LockOutputFile(ro.video_path); !busy.empty()) Fail("--render: " + busy, 2);
  return ro;
}

// A summary.json run again unchanged must end in the recorded state hash,
// and its summary (out_dir/summary.json, as written) must be the recorded
// one in every field that describes the run (SummaryDifference); else exit 1.
void CheckReproduced(const std::string& world, const RunSummary& s, const RecordedRun& recorded,
                     const std::string& out_dir) {
  if (s.state_hash != recorded.state_hash) {
    std::fprintf(stderr, "raven: error: not reproduced: state hash %s, %s recorded %s (build %s, now %s)\n",
                 s.state_hash.c_str(), world.c_str(), recorded.state_hash.c_str(), recorded.build.c_str(),
                 s.build.c_str());
    throw CLI::RuntimeError(1);
  }
  std::string why;
  const std::optional<nlohmann::json> now = engine::ReadJsonObject(out_dir + "/summary.json", &why);
  if (!now) Fail("not reproduced: " + why, 1);
  if (const std::string d = SummaryDifference(recorded.summary, *now); !d.empty())
    Fail("not reproduced: the same state hash " + s.state_hash + ", but " + d + " (" + world + " against " + out_dir +
             "/summary.json; build " + recorded.build + ", now " + s.build + ")",
         1);
  std::printf("reproduced %s: same state hash %s and the same summary\n", world.c_str(), s.state_hash.c_str());
}

void RunRunCommand(const RunArgs& a, const CLI::Option& seed_opt) {
  if (!a.sweep_point.empty()) return RunSweepPointCommand(a, seed_opt);
  if (!a.render.empty()) cli::CheckVideoName(a.render, "--render");
  std::optional<RecordedRun> recorded;
  WorldSpec spec = LoadRunSpec(a, &recorded);
  cli::PrintWarnings(spec);
  if (const std::optional<uint64_t> seed = cli::GivenSeed(seed_opt, a.seed)) spec.seed = *seed;
  const std::string out_dir = a.out_dir.empty() ? cli::DefaultOutDir(a.world) : a.out_dir;
  if (recorded)
    cli::RefuseInputsFolder(out_dir, a.world, "the run being reproduced, which this run's summary.json would replace");
  if (!a.render.empty())  // the video's folder is made next: not for a run that cannot be written
    if (const std::string bad = cli::CheckDirCanBeMade(out_dir, "--out"); !bad.empty()) Fail(bad, 2);
  const std::optional<RenderOptions> render = RunRenderOptions(a, spec);
  if (const std::string bad = cli::CheckOutDir(out_dir, "run"); !bad.empty()) Fail(bad, 2);
  Simulation sim(spec);
  RunOptions opts;
  opts.out_dir = out_dir;
  opts.progress = !a.quiet;
  opts.scenario_path = recorded ? spec.origin.source : a.world;
  opts.command = a.command;
  const std::unique_ptr<MissionRenderer> mr = render ? std::make_unique<MissionRenderer>(spec, *render) : nullptr;
  if (mr) opts.observer = [&mr](const Simulation& s) { mr->observe(s); };
  const RunSummary s = sim.run(opts);
  if (mr) {
    mr->finish();
    std::printf("wrote %s (%lld frames)\n", a.render.c_str(), mr->frames());
  }
  cli::PrintSummary(s, out_dir);
  if (s.fault) {
    std::fprintf(stderr, "raven: numerical fault: %s, seed %llu; last states in %s/fault.json\n",
                 s.fault->describe().c_str(), static_cast<unsigned long long>(s.seed), out_dir.c_str());
    throw CLI::RuntimeError(3);
  }
  if (recorded && a.sets.empty() && seed_opt.count() == 0) CheckReproduced(a.world, s, *recorded, out_dir);
}

}  // namespace

void AddRunCommand(CLI::App& app, const std::vector<std::string>& command) {
  auto a = std::make_shared<RunArgs>();
  a->command = command;
  CLI::App* run = app.add_subcommand("run",
                                     "Run a scenario file; write timeseries.csv and summary.json. "
                                     "Exit 3 if the state watchdog finds a NaN, an infinity or a runaway "
                                     "value (diagnosis in fault.json).");
  run->add_option("world", a->world,
                  "Scenario file (YAML), e.g. worlds/hover.yaml, a built-in world's name "
                  "(default, circle_pillar, ...), or a run's summary.json to run it again exactly")
      ->required()
      ->transform([](std::string w) { return cli::ResolveWorld(w); }, "", "");
  run->add_option("--out", a->out_dir, "Output folder (default: out/<the scenario file's stem>)");
  CLI::Option* seed_opt =
      run->add_option("--seed", a->seed, "Run seed, a whole number from 0 to 2^63-1 (overrides the scenario's seed)");
  run->add_option("--set", a->sets,
                  "Override a scenario key by dotted path, e.g. --set duration=2 "
                  "--set vehicles.0.mass=0.6 (repeatable)");
  run->add_flag("--quiet,-q", a->quiet, "No progress line");
  run->add_option("--render", a->render,
                  "Also render the run to this video, MP4 (H.264): a name ending in .mp4 "
                  "(another extension is refused), as raven render does");
  run->add_option("--size", a->size, "Video size WIDTHxHEIGHT (default 1280x720)");
  run->add_option("--camera", a->camera,
                  "birdseye, perspective or follow:NAME (default: the scenario's, else birdseye)");
  run->add_option("--render-from", a->render_from_s,
                  "Start that video at this simulated time [s] (default 0), as "
                  "raven render --from does");
  run->add_option("--sweep-point", a->sweep_point,
                  "DIR INDEX: re-fly row INDEX of the sweep in DIR (with its time "
                  "series, into --out, default DIR/points/INDEX) and check the row")
      ->expected(2);
  run->callback([a, seed_opt]() { RunRunCommand(*a, *seed_opt); });
}

}  // namespace raven::worlds
