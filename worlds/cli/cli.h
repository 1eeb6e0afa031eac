// The `raven` command: all of its logic, so that main() is one call.
#pragma once

namespace raven {

// Runs the command line; returns the process exit code (0 ok, 1 runtime
// failure, 2 bad input: scenario or usage).
int CliMain(int argc, char** argv);

}  // namespace raven
