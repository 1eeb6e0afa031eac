// Helpers shared by the `raven` commands in worlds/cli/ (not for use outside
// this folder): the one-line failure, the output folder, the seed option,
// the checks of numbers given to options and the printed run summary.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace raven::worlds {
struct RunSummary;
struct WorldSpec;
}  // namespace raven::worlds

namespace raven::worlds::cli {

// Prints "raven: error: <msg>" on stderr and throws CLI::RuntimeError(code).
[[noreturn]] void Fail(const std::string& msg, int code);

// Empty if files can be written in `dir` (created if need be) and this
// process now holds its lock (engine::LockOutputDir: one writer per folder)
// as a writer of `kind` ("run", "compare", "sweep"; "" for plots and
// benchmarks, which check no kind), else why not.
std::string CheckOutDir(const std::string& dir, const std::string& kind = "");

// Empty if the folder `dir` is there or can be made, else why not, one
// line as CheckOutDir's; creates nothing (a folder made in its deepest
// existing folder is removed at once). For a command with two outputs (a
// run's folder and its video): the second is known to be possible before
// the first's folder is made.
std::string CheckDirCanBeMade(const std::string& dir, const std::string& what);

// Fails with exit 2 if `out_dir` is the folder that holds `input` (what a
// run reads: the summary.json it reproduces, the sweep it re-flies), whose
// files there (that summary.json) the run's outputs would replace; `what`
// says what `input` is and what would replace it.
void RefuseInputsFolder(const std::string& out_dir, const std::string& input, const std::string& what);

// Fails with exit 2 unless `path` (given to `option`) ends in `ext` (".mp4",
// any case): a file is written in one format only, and a name that says
// another (x.avi, x.gif) is refused rather than silently holding MP4.
// `format` says what is written, e.g. "the video is MP4 (H.264)".
void CheckExtension(const std::string& path, const std::string& ext, const std::string& option,
                    const std::string& format);
// CheckExtension for a video (render/video.h writes MP4 only).
void CheckVideoName(const std::string& path, const std::string& option);

// WIDTHxHEIGHT given to `option` (--size) as two whole numbers of at most 5
// digits each (their bounds are render::ValidateVideoSize's); anything else
// ("1280x720x", "-2x4", a number too long for an int) fails with exit 2.
void ParseSize(const std::string& text, const std::string& option, int* width, int* height);

// A world argument as a path: `arg` itself when that file exists or it names
// a folder; else, when it is a bare name (no '/'), the built-in world of that
// name (NAME or NAME.yaml in the data folder's worlds/, an installed raven's
// included), so `raven run default` works from any folder; else `arg`
// unchanged (its loader then says it is missing).
std::string ResolveWorld(const std::string& arg);

// out/<the scenario file's stem>, or out/run when it has none.
std::string DefaultOutDir(const std::string& world);

// The largest seed a command line takes: the largest signed 64-bit whole
// number, the range of the sweep's mission seeds (worlds/experiments/sweep_grid.cpp).
inline constexpr uint64_t kMaxSeed = 9223372036854775807ULL;

// A check of the number given to an option (Option::check), one line on
// failure: the whole text is a finite number, at least `lo` (more than `lo`
// when `lo_open`) and at most `hi` (less than `hi` when `hi_open`), in
// `unit` ("s", "m" or ""), and a whole number when `whole`. CLI11 prefixes
// the option's name, so the line is `raven: error: --tolerance: must be > 0
// and at most 1 s, got 'nan'`.
CLI::Validator Number(double lo, double hi, const std::string& unit, bool lo_open = false, bool hi_open = false,
                      bool whole = false);
// Number for each item of a comma-separated list (at least one).
CLI::Validator NumberList(double lo, double hi, const std::string& unit, bool lo_open = false);
// Number for a whole number in [lo, hi].
CLI::Validator WholeNumber(double lo, double hi);

// The --seed a command was given (as text), if it was; see ParseSeed.
std::optional<uint64_t> GivenSeed(const CLI::Option& opt, const std::string& seed);

// `text` as a seed: a whole number in [0, kMaxSeed], digits only; anything
// else (a sign, a fraction, a number out of that range, which would
// otherwise be clamped without a word) fails with exit 2, one line.
uint64_t ParseSeed(const std::string& text);

// The scenario's warnings (WorldSpec::warnings), one line each on stderr.
void PrintWarnings(const WorldSpec& spec);

// One failure as `validate` shows it: "q1 rotor 3: lambda 0.5 left (loss 0.5) at t = 5 s".
std::string DescribeFailure(const WorldSpec& spec, size_t i);

// The run's table on stdout: timing, state hash, one row per vehicle, events.
void PrintSummary(const RunSummary& s, const std::string& out_dir);

}  // namespace raven::worlds::cli
