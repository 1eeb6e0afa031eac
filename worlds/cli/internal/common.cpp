#include "worlds/cli/internal/common.h"

#include <cctype>
#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>

#include "engine/log.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds::cli {

void Fail(const std::string& msg, int code) {
  std::fprintf(stderr, "raven: error: %s\n", msg.c_str());
  throw CLI::RuntimeError(code);
}

std::string CheckOutDir(const std::string& dir) {
  const std::string bad = engine::CheckWritableDir(dir, "--out");
  return bad.empty() ? engine::LockOutputDir(dir) : bad;
}

void CheckExtension(const std::string& path, const std::string& ext, const std::string& option,
                    const std::string& format) {
  std::string have = std::filesystem::path(path).extension().string();
  for (char& c : have) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (have == ext) return;
  const std::string fixed = std::filesystem::path(path).replace_extension(ext).string();
  Fail(option + ": '" + path + "': " + format + ", so the name must end in " + ext + " (e.g. '" + fixed + "')", 2);
}

void CheckVideoName(const std::string& path, const std::string& option) {
  CheckExtension(path, ".mp4", option, "the video is MP4 (H.264)");
}

std::string DefaultOutDir(const std::string& world) {
  std::string stem = std::filesystem::path(world).stem().string();
  return "out/" + (stem.empty() ? std::string("run") : stem);
}

std::optional<uint64_t> GivenSeed(const CLI::Option& opt, long long seed) {
  if (opt.count() == 0) return std::nullopt;
  CheckSeed(seed);
  return static_cast<uint64_t>(seed);
}

void CheckSeed(long long seed) {
  if (seed < 0) Fail("--seed: must be a whole number >= 0, got " + std::to_string(seed), 2);
}

void PrintSummary(const RunSummary& s, const std::string& out_dir) {
  std::printf("scenario %s  seed %llu  build %s\n", s.scenario.c_str(), static_cast<unsigned long long>(s.seed),
              s.build.c_str());
  std::printf("simulated %.2f s in %.2f s wall (%.1fx real time), %lld steps, state hash %s\n", s.simulated_s,
              s.wall_s, s.wall_s > 0 ? s.simulated_s / s.wall_s : 0.0, s.steps, s.state_hash.c_str());
  // down: crashed, or resting on the floor under a flight command (worlds/sim/crashes.cpp), with its time.
  std::printf("%-10s %8s %10s %10s %10s %12s  %s\n", "vehicle", "crashed", "down", "max err m", "rms err m",
              "min sep m", "nearest");
  for (const auto& v : s.vehicles) {
    char down[32] = "no";
    if (v.down) std::snprintf(down, sizeof down, "%.2f s", v.down_time_s);
    std::printf("%-10s %8s %10s %10.4f %10.4f %12.4f  %s\n", v.name.c_str(), v.crashed ? "yes" : "no", down,
                v.max_position_error_m, v.rms_position_error_m, v.min_separation_m, v.nearest_object.c_str());
  }
  for (const auto& e : s.events)
    std::printf("  t = %7.3f s  %-9s %-8s %s\n", e.t_s, e.vehicle.c_str(), e.kind.c_str(), e.detail.c_str());
  if (!out_dir.empty()) std::printf("wrote %s/timeseries.csv and %s/summary.json\n", out_dir.c_str(), out_dir.c_str());
}

}  // namespace raven::worlds::cli
