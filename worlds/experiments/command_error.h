// A command that has already printed why it failed, and the exit code it
// ends with (2 bad input, 1 a failure while running, 3 a numerical fault).
// The experiments throw it; the command line (worlds/cli/) turns it into
// the process's exit code.
#pragma once

#include <exception>

namespace raven::worlds {

class CommandFailed : public std::exception {
 public:
  explicit CommandFailed(int code) : code_(code) {}
  int code() const { return code_; }
  const char* what() const noexcept override { return "command failed"; }

 private:
  int code_;
};

}  // namespace raven::worlds
