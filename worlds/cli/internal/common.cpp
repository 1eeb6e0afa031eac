#include "worlds/cli/internal/common.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "engine/format.h"
#include "engine/log.h"
#include "worlds/experiments/data_paths.h"
#include "worlds/sim/simulation.h"
#include "worlds/sim/watchdog.h"

namespace raven::worlds::cli {

void Fail(const std::string& msg, int code) {
  std::fprintf(stderr, "raven: error: %s\n", msg.c_str());
  throw CLI::RuntimeError(code);
}

std::string CheckOutDir(const std::string& dir, const std::string& kind) {
  const std::string bad = engine::CheckWritableDir(dir, "--out");
  return bad.empty() ? engine::LockOutputDir(dir, kind) : bad;
}

std::string CheckDirCanBeMade(const std::string& dir, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path there = fs::absolute(dir, ec);
  while (!fs::exists(there, ec) && there.has_relative_path()) there = there.parent_path();
  const std::string cannot = what + ": cannot create folder '" + dir + "'";
  if (!fs::is_directory(there, ec)) return cannot + ": Not a directory";
  const fs::path probe = there / (".raven_probe." + std::to_string(::getpid()));
  if (!fs::create_directory(probe, ec) || ec) return cannot + (ec ? ": " + ec.message() : "");
  fs::remove(probe, ec);
  return "";
}

void RefuseInputsFolder(const std::string& out_dir, const std::string& input, const std::string& what) {
  std::filesystem::path folder = std::filesystem::path(input).parent_path();
  if (folder.empty()) folder = ".";
  std::error_code ec;
  if (!std::filesystem::equivalent(out_dir, folder, ec) || ec) return;  // not the same folder (or --out not there yet)
  Fail("--out: " + out_dir + " is the folder of " + input + ", " + what + "; give another --out", 2);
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

void ParseSize(const std::string& text, const std::string& option, int* width, int* height) {
  std::smatch m;
  static const std::regex kSize("^([0-9]{1,5})x([0-9]{1,5})$");
  if (!std::regex_match(text, m, kSize))
    Fail(option + ": expected WIDTHxHEIGHT such as 1280x720, got '" +
             (text.size() > 40 ? text.substr(0, 40) + "..." : text) + "'",
         2);
  *width = std::stoi(m[1]);
  *height = std::stoi(m[2]);
}

std::string ResolveWorld(const std::string& arg) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (arg.empty() || fs::exists(arg, ec) || arg.find('/') != std::string::npos) return arg;
  try {
    const fs::path dir = BuiltinWorldsDir();
    for (const fs::path& p : {dir / arg, dir / (arg + ".yaml")})
      if (fs::is_regular_file(p, ec)) return p.string();
  } catch (const std::exception&) {  // no data folder: the name stays a (missing) file
  }
  return arg;
}

std::string DefaultOutDir(const std::string& world) {
  std::string stem = std::filesystem::path(world).stem().string();
  return "out/" + (stem.empty() ? std::string("run") : stem);
}

CLI::Validator Number(double lo, double hi, const std::string& unit, bool lo_open, bool hi_open, bool whole) {
  const std::string range = std::string(whole ? "a whole number " : "") + (lo_open ? "> " : ">= ") +
                            engine::Significant(lo, 6) + (hi_open ? " and < " : " and at most ") +
                            engine::Significant(hi, 6) + (unit.empty() ? "" : " " + unit);
  return CLI::Validator(
      [=](std::string& in) -> std::string {
        try {
          size_t used = 0;
          const double v = std::stod(in, &used);
          const bool ok = used == in.size() && std::isfinite(v) && (lo_open ? v > lo : v >= lo) &&
                          (hi_open ? v < hi : v <= hi) && (!whole || v == std::floor(v));
          if (ok) return {};
        } catch (const std::exception&) {  // not a number at all, or out of double's range
        }
        return "must be " + range + ", got '" + (in.size() > 40 ? in.substr(0, 40) + "..." : in) + "'";
      },
      "", "NUMBER");
}

CLI::Validator NumberList(double lo, double hi, const std::string& unit, bool lo_open) {
  const CLI::Validator one = Number(lo, hi, unit, lo_open);
  return CLI::Validator(
      [one](std::string& in) -> std::string {
        std::string rest = in + ",";
        for (size_t at = 0, comma; (comma = rest.find(',', at)) != std::string::npos; at = comma + 1) {
          std::string item = rest.substr(at, comma - at);
          if (std::string why = one(item); !why.empty()) return "each value of the comma-separated list " + why;
        }
        return {};
      },
      "", "NUMBERS");
}

CLI::Validator WholeNumber(double lo, double hi) { return Number(lo, hi, "", false, false, true); }

std::optional<uint64_t> GivenSeed(const CLI::Option& opt, const std::string& seed) {
  if (opt.count() == 0) return std::nullopt;
  return ParseSeed(seed);
}

uint64_t ParseSeed(const std::string& text) {
  bool digits = !text.empty() && text.size() <= 19;  // kMaxSeed has 19 digits
  for (char c : text) digits = digits && c >= '0' && c <= '9';
  const uint64_t v = digits ? std::stoull(text) : 0;
  if (!digits || v > kMaxSeed)
    Fail("--seed: must be a whole number >= 0 and at most " + std::to_string(kMaxSeed) + ", got '" +
             (text.size() > 40 ? text.substr(0, 40) + "..." : text) + "'",
         2);
  return v;
}

namespace {

// A figure of the table, `width` wide with 4 decimals; "-" where the run has
// none (never measured, as after a fault at the first step, or not a
// number): the policy of FigureJson (worlds/sim/watchdog.h), which writes
// null there.
std::string Figure(double v, int width) {
  char b[64];
  if (FigureJson(v).is_null())
    std::snprintf(b, sizeof b, "%*s", width, "-");
  else
    std::snprintf(b, sizeof b, "%*.4f", width, v);
  return b;
}

}  // namespace

void PrintWarnings(const WorldSpec& spec) {
  for (const std::string& w : spec.warnings) std::fprintf(stderr, "%s\n", w.c_str());
}

std::string DescribeFailure(const WorldSpec& spec, size_t i) {
  const vehicles::FailureSpec& f = spec.failures[i];
  char b[200];
  const std::string who =
      spec.vehicles[f.vehicle].name + (f.rotor < 0 ? " all rotors" : " rotor " + std::to_string(f.rotor + 1));
  if (std::isnan(f.phase_rad))
    std::snprintf(b, sizeof b, "%s: lambda %g left (loss %g) at t = %g s", who.c_str(), f.lambda, 1 - f.lambda,
                  f.time_s);
  else
    std::snprintf(b, sizeof b, "%s: lambda %g left (loss %g) at formation phase %g rad", who.c_str(), f.lambda,
                  1 - f.lambda, f.phase_rad);
  return b;
}

void PrintSummary(const RunSummary& s, const std::string& out_dir) {
  std::printf("scenario %s  seed %llu  build %s\n", s.scenario.c_str(), static_cast<unsigned long long>(s.seed),
              s.build.c_str());
  std::printf("simulated %.2f s in %.2f s wall (%.1fx real time), %lld steps, state hash %s\n", s.simulated_s, s.wall_s,
              s.wall_s > 0 ? s.simulated_s / s.wall_s : 0.0, s.steps, s.state_hash.c_str());
  // down: crashed, or resting on the floor under a flight command (worlds/sim/crashes.cpp), with its time.
  std::printf("%-10s %8s %10s %10s %10s %12s  %s\n", "vehicle", "crashed", "down", "max err m", "rms err m",
              "min sep m", "nearest");
  for (const auto& v : s.vehicles) {
    char down[32] = "no";
    if (v.down) std::snprintf(down, sizeof down, "%.2f s", v.down_time_s);
    const bool measured = !FigureJson(v.min_separation_m).is_null();
    std::printf("%-10s %8s %10s %s %s %s  %s\n", v.name.c_str(), v.crashed ? "yes" : "no", down,
                Figure(v.max_position_error_m, 10).c_str(), Figure(v.rms_position_error_m, 10).c_str(),
                Figure(v.min_separation_m, 12).c_str(), measured ? v.nearest_object.c_str() : "-");
  }
  // The swarm's figures (tables 6.1-6.4, fig. 6-10), as summary.json's "swarm" holds them.
  if (s.swarm.enabled) {
    const SwarmMetrics& m = s.swarm;
    std::printf("swarm: tracking error %.4g m s^0.5, formation error %.4g rad s^0.5", m.tracking_error,
                m.formation_error);
    if (std::isfinite(m.d_min_m))
      std::printf(", d_min %.3f m at t = %.2f s", m.d_min_m, m.d_min_time_s);
    else
      std::printf(", d_min -");
    std::printf("\n");
    if (m.failed_vehicle >= 0 && m.failed_vehicle < static_cast<int>(s.vehicles.size())) {
      const std::string& fv = s.vehicles[m.failed_vehicle].name;
      if (std::isfinite(m.departure_radius_m))
        std::printf("swarm: departure radius of %s %.3f m (failure at t = %.2f s)\n", fv.c_str(), m.departure_radius_m,
                    m.failure_time_s);
      else
        std::printf("swarm: departure radius of %s - (%s)\n", fv.c_str(), m.departure_absent_reason.c_str());
    }
    std::string classes;
    for (const auto& [cls, n] : m.collisions) classes += (classes.empty() ? "" : ", ") + cls + " " + std::to_string(n);
    std::printf("swarm: collisions %d vehicle-vehicle, %d with obstacles%s%s%s; %d left the room\n",
                m.vehicle_collisions, m.obstacle_collisions, classes.empty() ? "" : " (", classes.c_str(),
                classes.empty() ? "" : ")", m.vehicles_left_room);
  }
  for (const auto& e : s.events)
    std::printf("  t = %7.3f s  %-9s %-8s %s\n", e.t_s, e.vehicle.c_str(), e.kind.c_str(), e.detail.c_str());
  // What the run wrote, and only that (outputs.timeseries / outputs.summary may be false).
  std::string wrote;
  for (size_t i = 0; i < s.files.size(); ++i)
    wrote += (i == 0 ? "" : i + 1 == s.files.size() ? " and " : ", ") + out_dir + "/" + s.files[i];
  if (!out_dir.empty() && !wrote.empty()) std::printf("wrote %s\n", wrote.c_str());
}

}  // namespace raven::worlds::cli
