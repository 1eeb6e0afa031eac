// The real `raven` binary's command line (issue 18): a mistyped command or
// option gets its nearest names, output files must be named for their format,
// `raven f16` with no option runs the thesis's tables, and a build tree finds
// its data in the source tree.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "tests/support/run_raven.h"

namespace {

namespace fs = std::filesystem;
using namespace raven::testing_cli;

std::string Dir() { return TestDir("raven_cli_usage"); }

// The build tree's raven finds the source tree's data (raven-data-dir.txt
// beside it), RAVEN_DATA_DIR before that, and says which in --version.
TEST(CliUsage, TheBuildTreeReadsTheSourceTreesData) {
  const Result v = RunIn("--version", Dir(), "env -u RAVEN_DATA_DIR");
  EXPECT_EQ(v.code, 0) << v.err;
  EXPECT_NE(v.out.find("data: " + Src() + " (build tree)"), std::string::npos) << v.out;
  const Result r = RunIn("f16 --delay 0.08 --out " + Dir() + "/f16", Dir(), "env -u RAVEN_DATA_DIR");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("parameters from " + Src() + "/worlds/experiments/f16/tuned/tau080.json"), std::string::npos)
      << r.out;
  // RAVEN_DATA_DIR first; one that is not a data folder is an error, not a reason to look elsewhere.
  const Result e = RunIn("--version", Dir(), "RAVEN_DATA_DIR='" + Dir() + "'");
  EXPECT_NE(e.out.find("data: none: RAVEN_DATA_DIR=" + Dir() + " is not a Raven data folder"), std::string::npos)
      << e.out;
  ExpectOneLineError(RunIn("f16 --delay 0.08 --out " + Dir() + "/f16_bad", Dir(), "RAVEN_DATA_DIR='" + Dir() + "'"),
                     "raven f16: error: RAVEN_DATA_DIR=", "is not a Raven data folder");
}

}  // namespace
