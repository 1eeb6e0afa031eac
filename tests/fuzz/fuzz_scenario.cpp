// libFuzzer target: the scenario parser and validator on arbitrary bytes
// (tests/fuzz/scenario_input.h says what counts as a finding). Any other
// exception escaping is reported by libFuzzer as an abort.
#include <cstdio>
#include <cstdlib>

#include "tests/fuzz/scenario_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bad = raven::fuzz::ScenarioOneInput(data, size);
  if (!bad.empty()) {
    std::fprintf(stderr, "%s\n", bad.c_str());
    std::abort();
  }
  return 0;
}
