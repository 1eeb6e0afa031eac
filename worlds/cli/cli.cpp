#include "worlds/cli/cli.h"

#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "worlds/cli/commands.h"
#include "worlds/experiments/command_error.h"
#include "worlds/experiments/data_paths.h"
#include "worlds/scenario/scenario.h"
#include "worlds/sim/simulation.h"

namespace raven {
namespace {

// "raven flyy ...": name the unknown command rather than CLI11's "a
// subcommand is required". False (after one line on stderr) if argv[1] is one.
bool KnownCommand(const CLI::App& app, int argc, char** argv) {
  if (argc <= 1 || argv[1][0] == '-') return true;
  std::string known;
  bool found = false;
  for (const CLI::App* c : app.get_subcommands({})) {
    known += (known.empty() ? "" : ", ") + c->get_name();
    found = found || c->check_name(argv[1]);
  }
  if (!found) std::fprintf(stderr, "raven: error: unknown command '%s' (known: %s)\n", argv[1], known.c_str());
  return found;
}

}  // namespace

int CliMain(int argc, char** argv) {
  CLI::App app{"Raven: adaptive flight control of quadrotor swarms on Bullet and FCL.", "raven"};
  app.require_subcommand(1);
  // The second line: the data folder in use and the rule that found it (worlds/experiments/data_paths.h).
  app.set_version_flag("--version", [] {
    return std::string("raven 0.1.0 (build ") + worlds::BuildHash() + ")\n" + worlds::DescribeDataDir();
  });
  app.footer("Data (built-in worlds, F-16 tuned parameters): $RAVEN_DATA_DIR, else ../share/raven beside the "
             "executable (installed), else the source tree of a build tree; raven --version names it.");
  // The order here is the order of `raven --help`.
  worlds::AddRunCommand(app, std::vector<std::string>(argv, argv + argc));
  worlds::AddValidateCommand(app);
  worlds::AddCompareCommand(app);
  worlds::AddDesignCommand(app);
  worlds::AddSweepCommand(app);
  worlds::AddBenchCommand(app);
  worlds::AddF16Command(app);
  worlds::AddAnalysisCommands(app);  // margin, df, gains
  worlds::AddRenderCommand(app);     // render, plot

  // One handler for every command: bad input exits 2 with one line, a
  // failure while running exits 1; the commands' callbacks run inside parse.
  try {
    if (!KnownCommand(app, argc, argv)) return 2;
    app.parse(argc, argv);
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
