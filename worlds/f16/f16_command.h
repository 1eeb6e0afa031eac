// The `raven f16` subcommand: F-16 time-delay benchmark (thesis section 4.2.3).
#pragma once

namespace CLI {
class App;
}

namespace raven::f16 {
// Registers `f16` with its options and callback on `app`. On failure the
// callback prints one line to stderr and throws CLI::RuntimeError(code).
void add_command(CLI::App& app);
}  // namespace raven::f16
