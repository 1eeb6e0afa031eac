// Helpers shared by the `raven` commands in worlds/cli/ (not for use outside
// this folder): the one-line failure, the output folder, the seed option and
// the printed run summary.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace CLI {
class Option;
}

namespace raven::worlds {
struct RunSummary;
}

namespace raven::worlds::cli {

// Prints "raven: error: <msg>" on stderr and throws CLI::RuntimeError(code).
[[noreturn]] void Fail(const std::string& msg, int code);

// Empty if files can be written in `dir` (created if need be) and this
// process now holds its lock (engine::LockOutputDir: one writer per folder),
// else why not.
std::string CheckOutDir(const std::string& dir);

// Fails with exit 2 unless `path` (given to `option`) ends in `ext` (".mp4",
// any case): a file is written in one format only, and a name that says
// another (x.avi, x.gif) is refused rather than silently holding MP4.
// `format` says what is written, e.g. "the video is MP4 (H.264)".
void CheckExtension(const std::string& path, const std::string& ext, const std::string& option,
                    const std::string& format);
// CheckExtension for a video (render/video.h writes MP4 only).
void CheckVideoName(const std::string& path, const std::string& option);

// out/<the scenario file's stem>, or out/run when it has none.
std::string DefaultOutDir(const std::string& world);

// The --seed a command was given, if it was; a negative one fails with exit 2.
std::optional<uint64_t> GivenSeed(const CLI::Option& opt, long long seed);

// Fails with exit 2 unless `seed` is a whole number >= 0.
void CheckSeed(long long seed);

// The run's table on stdout: timing, state hash, one row per vehicle, events.
void PrintSummary(const RunSummary& s, const std::string& out_dir);

}  // namespace raven::worlds::cli
