// `raven render` and `raven plot` end to end: the MP4 (ffprobe), PNG frames,
// errors before simulating, figures.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "render/image.h"
#include "render/plot.h"
#include "render/plot_sweep.h"
#include "render/scene.h"
#include "tests/support/run_raven.h"

namespace fs = std::filesystem;

namespace {

using namespace raven::testing_cli;

fs::path Dir() { return raven::testing_cli::TestDir("raven_render"); }

std::string Capture(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  pclose(p);
  return out;
}

fs::path World(const fs::path& dir, double duration, double dt = 0.001) {
  const fs::path w = dir / "world.yaml";
  std::ofstream f(w);
  f << "name: render_test\nduration: " << duration << "\ndt: " << dt << "\n"
    << "obstacles: [{type: pillar, position: [0, 0, 0], radius: 0.15, height: 3}]\n"
    << "vehicles:\n  - {name: q1, position: [-1, 0, 1]}\n  - {name: q2, position: [1, 0.5, 1]}\n";
  // The failure at 0.3 s, in a world that lasts that long (one after the end is refused).
  if (duration >= 0.3) f << "failures: [{vehicle: q1, rotor: 2, lambda: 0.5, time: 0.3}]\n";
  return w;
}

TEST(RenderCli, Mp4HasFrameCountSizeAndPixelFormat) {
  const fs::path d = Dir();
  for (const double dt : {0.001, 0.002}) {
    const double duration = 1.0, fps = 30.0;
    const fs::path mp4 = d / ("m" + std::to_string(static_cast<int>(dt * 1e3)) + ".mp4");
    const Result r = RunIn("render '" + World(d, duration, dt).string() + "' --out '" + mp4.string() +
                               "' --size 320x240 --fps 30 --camera perspective -q",
                           d);
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_TRUE(fs::exists(mp4));
    EXPECT_FALSE(fs::exists(mp4.string() + ".partial"));
    const std::string probe = Capture(
        "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
        "stream=width,height,pix_fmt,codec_name,nb_read_frames -of default=noprint_wrappers=1 '" +
        mp4.string() + "'");
    EXPECT_NE(probe.find("codec_name=h264"), std::string::npos) << probe;
    EXPECT_NE(probe.find("width=320"), std::string::npos) << probe;
    EXPECT_NE(probe.find("height=240"), std::string::npos) << probe;
    EXPECT_NE(probe.find("pix_fmt=yuv420p"), std::string::npos) << probe;
    // One frame at t = 0 and one every 1/fps of simulated time, whatever dt.
    const int expected = static_cast<int>(std::floor(duration * fps + 1e-9)) + 1;
    EXPECT_NE(probe.find("nb_read_frames=" + std::to_string(expected) + "\n"), std::string::npos)
        << "dt " << dt << ": " << probe;
  }
}

TEST(RenderCli, PngFramesMatchTheVideo) {
  const fs::path d = Dir();
  const Result r = RunIn("render '" + World(d, 0.5).string() + "' --out '" + (d / "v.mp4").string() +
                             "' --frames-dir '" + (d / "frames").string() + "' --size 160x120 --fps 20 -q",
                         d);
  ASSERT_EQ(r.code, 0) << r.err;
  int n = 0;
  for (const auto& e : fs::directory_iterator(d / "frames")) n += e.path().extension() == ".png";
  EXPECT_EQ(n, 11);  // t = 0, 0.05, ..., 0.5
  const raven::render::Image first = raven::render::ReadPng((d / "frames" / "frame_000000.png").string());
  EXPECT_EQ(first.width, 160);
  EXPECT_EQ(first.height, 120);
  const raven::render::Image last = raven::render::ReadPng((d / "frames" / "frame_000010.png").string());
  EXPECT_FALSE(first.rgba == last.rgba);  // time moved, at least the overlay changed
}

TEST(RenderCli, OddSizeIsAnErrorBeforeSimulating) {
  const fs::path d = Dir();
  const fs::path mp4 = d / "odd.mp4";
  // A long mission: if it were simulated first the test would time out.
  const Result r = RunIn("render '" + World(d, 3600).string() + "' --out '" + mp4.string() + "' --size 321x240", d);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("raven: error: --size", 0), 0u) << r.err;
  EXPECT_FALSE(fs::exists(mp4));
}

TEST(RenderCli, UnwritableOutputIsAnError) {
  const fs::path d = Dir();
  std::ofstream(d / "afile") << "x";
  const Result r =
      RunIn("render '" + World(d, 3600).string() + "' --out '" + (d / "afile" / "m.mp4").string() + "'", d);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("raven: error: --out", 0), 0u) << r.err;
}

TEST(RenderCli, MissingFfmpegIsAnError) {
  const fs::path d = Dir();
  fs::create_directories(d / "emptybin");
  const Result r = RunIn("render '" + World(d, 3600).string() + "' --out '" + (d / "m.mp4").string() + "'", d,
                         "PATH='" + (d / "emptybin").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("ffmpeg"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "m.mp4"));
}

// --aa picks the anti-aliasing; --msaa N is kept as --aa msaaN
// (0: off). A bad value is one line and exit 2, before simulating.
TEST(RenderCli, BadAntiAliasingIsAOneLineErrorBeforeSimulating) {
  const fs::path d = Dir();
  const std::string w = "render '" + World(d, 3600).string() + "' --out '" + (d / "a.mp4").string() + "' ";
  ExpectOneLineError(RunIn(w + "--aa smaa", d), "raven: error: --aa: ", "must be off, fxaa, msaa4");
  ExpectOneLineError(RunIn(w + "--aa msaa3", d), "raven: error: --aa: ", "got 'msaa3'");
  ExpectOneLineError(RunIn(w + "--aa fxaa --msaa 4", d), "raven: error: --aa and --msaa", "one of them");
  ExpectOneLineError(RunIn(w + "--msaa -1", d), "raven: error: --msaa: ", "got -1");
  EXPECT_FALSE(fs::exists(d / "a.mp4"));
}

TEST(RenderCli, AntiAliasingModesAndTheOldMsaaOption) {
  const fs::path d = Dir();
  const std::string w = World(d, 0.1).string();
  auto frame = [&](const std::string& name, const std::string& opts) {
    const fs::path dir = d / name;
    const Result r = RunIn("render '" + w + "' --frames-dir '" + dir.string() +
                               "' --size 320x240 --fps 10 "
                               "--camera perspective -q " +
                               opts,
                           d);
    EXPECT_EQ(r.code, 0) << r.err;
    return raven::render::ReadPng((dir / "frame_000001.png").string()).rgba;
  };
  const auto fxaa = frame("default", ""), fxaa2 = frame("fxaa", "--aa fxaa");
  const auto off = frame("off", "--aa off"), off0 = frame("msaa0", "--msaa 0");
  const auto msaa = frame("msaa4", "--aa msaa4"), msaa4 = frame("msaa", "--msaa 4");
  EXPECT_TRUE(fxaa == fxaa2);  // fxaa is the default
  EXPECT_TRUE(off == off0);
  EXPECT_TRUE(msaa == msaa4);
  EXPECT_FALSE(fxaa == off);
  EXPECT_FALSE(fxaa == msaa);
}

TEST(RenderCli, UnknownCameraIsAnError) {
  const fs::path d = Dir();
  const Result r = RunIn(
      "render '" + World(d, 3600).string() + "' --out '" + (d / "m.mp4").string() + "' --camera follow:nobody", d);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("nobody"), std::string::npos) << r.err;
}

TEST(RenderCli, BadScenarioIsAnError) {
  const fs::path d = Dir();
  std::ofstream(d / "bad.yaml") << "duration: -1\n";
  const Result r = RunIn("render '" + (d / "bad.yaml").string() + "' --out '" + (d / "m.mp4").string() + "'", d);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("duration"), std::string::npos) << r.err;
}

// --from T starts the video at T (the run is still flown from 0):
// the frames from the first one at or after T to the end, and no earlier.
TEST(RenderCli, FromStartsTheVideoAtItsTime) {
  const fs::path d = Dir();
  const double duration = 1.0, fps = 30.0, from = 0.55;
  const fs::path mp4 = d / "from.mp4";
  const Result r = RunIn("render '" + World(d, duration).string() + "' --out '" + mp4.string() + "' --frames-dir '" +
                             (d / "frames").string() + "' --size 160x120 --fps 30 --from 0.55 -q",
                         d);
  ASSERT_EQ(r.code, 0) << r.err;
  const long long first = static_cast<long long>(std::ceil(from * fps - 1e-9));
  const long long expected = static_cast<long long>(std::floor(duration * fps + 1e-9)) - first + 1;
  const std::string probe = Capture(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=nb_read_frames -of default=noprint_wrappers=1 '" +
      mp4.string() + "'");
  EXPECT_NE(probe.find("nb_read_frames=" + std::to_string(expected) + "\n"), std::string::npos) << probe;
  int pngs = 0;
  for (const auto& e : fs::directory_iterator(d / "frames")) pngs += e.path().extension() == ".png";
  EXPECT_EQ(pngs, expected);
  // The first frame's time, as printed.
  const size_t at = r.out.find("frames from t = ");
  ASSERT_NE(at, std::string::npos) << r.out;
  const double t0 = std::stod(r.out.substr(at + 16));
  EXPECT_NEAR(t0, first / fps, 0.0015) << r.out;
  EXPECT_GE(t0, from);
  // `raven run --render --render-from` does the same.
  const fs::path run_mp4 = d / "run.mp4";
  const Result rr = RunIn("run '" + World(d, duration).string() + "' --out '" + (d / "run").string() + "' --render '" +
                              run_mp4.string() + "' --size 160x120 --render-from 0.55 -q",
                          d);
  ASSERT_EQ(rr.code, 0) << rr.err;
  EXPECT_NE(rr.out.find("(" + std::to_string(expected) + " frames)"), std::string::npos) << rr.out;
}

TEST(RenderCli, FromOutsideTheRunIsAOneLineError) {
  const fs::path d = Dir();
  // A long mission: if it were simulated first the test would time out.
  const std::string w = World(d, 3600).string();
  for (const std::string from : {"-1", "3600", "2e5", "nan"}) {
    SCOPED_TRACE("--from " + from);
    const Result r = RunIn("render '" + w + "' --out '" + (d / "m.mp4").string() + "' --from " + from, d);
    ExpectOneLineError(r, "raven: error: --from", "duration");
  }
  EXPECT_FALSE(fs::exists(d / "m.mp4"));
  ExpectOneLineError(RunIn("run '" + w + "' --out '" + (d / "run").string() + "' --render '" + (d / "r.mp4").string() +
                               "' --render-from -2",
                           d),
                     "raven: error: --render-from", "duration");
  ExpectOneLineError(RunIn("run '" + w + "' --out '" + (d / "run").string() + "' --render-from 2", d),
                     "raven: error: --render-from", "--render");
}

// The font is found robustly or named in one clear line.
TEST(RenderCli, MissingFontIsAOneLineErrorNamingThePath) {
  const fs::path d = Dir();
  const std::string bogus = (d / "no_such_font.ttf").string();
  const Result r = RunIn("render '" + World(d, 3600).string() + "' --out '" + (d / "m.mp4").string() + "'", d,
                         "RAVEN_FONT='" + bogus + "'");
  ExpectOneLineError(r, "raven: error: font not found", bogus);
  EXPECT_FALSE(fs::exists(d / "m.mp4"));
}

// In `raven compare --render` every panel plays to its own end.
// The failure is at a phase of the formation, which the two inner loops
// reach at slightly different times: the later run is shifted to align the
// failures, and its panel ends first, then holds. The video lasts until the
// last panel's end, which each run's summary gives.
TEST(CompareCli, EveryPanelPlaysToItsOwnEnd) {
  const fs::path d = Dir();
  const fs::path out = d / "cmp", mp4 = d / "c.mp4";
  const Result r = RunIn("compare '" + Src() +
                             "/worlds/default.yaml' -q --inner baseline,mrac --set duration=5 "
                             "--set formation.ramp=0 --set failures.0.phase=1.0 --out '" +
                             out.string() + "' --render '" + mp4.string() + "' --size 320x120",
                         d);
  ASSERT_EQ(r.code, 0) << r.err;
  const double fps = 30.0;
  std::vector<long long> tiles, fail;
  for (const std::string run : {"baseline", "mrac"}) {
    const std::string j = Slurp((out / run / "summary.json").string());
    const size_t sim = j.find("\"simulated_s\": ");
    ASSERT_NE(sim, std::string::npos) << j;
    tiles.push_back(static_cast<long long>(std::floor(std::stod(j.substr(sim + 15)) * fps + 1e-9)) + 1);
    const size_t k = j.find("\"kind\": \"failure\"");
    ASSERT_NE(k, std::string::npos) << run;
    const size_t t = j.find("\"t_s\": ", k);
    fail.push_back(std::llround(std::stod(j.substr(t + 7)) * fps));
  }
  const long long first_fail = std::min(fail[0], fail[1]);
  const long long own_end0 = tiles[0] - (fail[0] - first_fail), own_end1 = tiles[1] - (fail[1] - first_fail);
  ASSERT_NE(own_end0, own_end1) << "the runs fail on the same frame: nothing is shifted, so this world no longer "
                                   "tells playing to the own end from stopping at the first end";
  const std::string probe = Capture(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=nb_read_frames -of default=noprint_wrappers=1 '" +
      mp4.string() + "'");
  EXPECT_NE(probe.find("nb_read_frames=" + std::to_string(std::max(own_end0, own_end1)) + "\n"), std::string::npos)
      << probe << "own ends " << own_end0 << ", " << own_end1;
}

// `raven compare --render` streams its frames (each run is
// flown again in lockstep with the others and every output frame goes to
// ffmpeg as it is composed), so its peak memory does not grow with the
// mission's length. Before, every tile of every run was kept until the end:
// about 7 MB more per simulated second at this size, 55 MB more for the
// longer mission. Peak resident memory (not a timing) of the largest child
// so far, read after the short mission and again after the long one.
TEST(CompareCli, RenderMemoryDoesNotGrowWithMissionLength) {
  const fs::path d = Dir();
  auto peak_after = [&](double duration, const std::string& name) {
    const Result r = RunIn("compare '" + Src() + "/worlds/default.yaml' -q --inner baseline,mrac --set duration=" +
                               std::to_string(duration) + " --out '" + (d / name).string() + "' --render '" +
                               (d / (name + ".mp4")).string() + "' --size 320x180",
                           d);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::exists(d / (name + ".mp4"))) << r.out;
    rusage ru{};
    getrusage(RUSAGE_CHILDREN, &ru);
    return static_cast<double>(ru.ru_maxrss) / 1024.0;  // [MB]
  };
  const double short_mb = peak_after(2.0, "short");
  const double long_mb = peak_after(10.0, "long");
  EXPECT_LT(long_mb - short_mb, 20.0) << "peak " << short_mb << " MB for 2 s, " << long_mb << " MB for 10 s";
}

TEST(PlotCli, FiguresFromARun) {
  const fs::path d = Dir();
  const fs::path run = d / "run";
  Result r = RunIn("run '" + World(d, 1.0).string() + "' --out '" + run.string() + "' -q", d);
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunIn("plot '" + run.string() + "' --world '" + (d / "world.yaml").string() + "'", d);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const std::string f : {"position", "attitude", "trajectory", "thrusts", "thrust_spectrum", "lambda"}) {
    const fs::path png = run / "plots" / (f + ".png");
    ASSERT_TRUE(fs::exists(png)) << f << "\n" << r.out;
    EXPECT_TRUE(fs::exists(run / "plots" / (f + ".svg"))) << f;
    const raven::render::Image img = raven::render::ReadPng(png.string());
    EXPECT_GT(img.width, 100);
    // Not a blank page: some pixels are far from white.
    int ink = 0;
    for (size_t k = 0; k < img.rgba.size(); k += 4) ink += img.rgba[k] + img.rgba[k + 1] + img.rgba[k + 2] < 400;
    EXPECT_GT(ink, 1000) << f;
  }
  // This run has no d_min columns: that figure is skipped, and says so.
  EXPECT_NE(r.out.find("skipped separation"), std::string::npos) << r.out;
  EXPECT_EQ(RunIn("plot '" + (d / "nowhere").string() + "'", d).code, 2);
  // Nothing went down: no time figure carries a "down" mark.
  EXPECT_EQ(Slurp((run / "plots" / "position.gp").string()).find(" down'"), std::string::npos);
}

// The binary run with `cwd` as its working folder, its output kept in `dir`.
Result RunAt(const std::string& args, const fs::path& cwd, const fs::path& dir) {
  return Sh("cd '" + cwd.string() + "' && '" + Bin() + "' " + args, dir.string());
}

// A run plotted from another folder than the one it was flown in: the
// scenario file it names (relative) is not there, so the room and the pillar
// come from the scenario text its summary keeps; with no summary at all the
// trajectory is still drawn, and a warning says without what.
TEST(PlotCli, ARunPlottedFromAnotherFolderKeepsItsRoomAndPillar) {
  const fs::path d = Dir(), elsewhere = d / "elsewhere";
  fs::create_directories(elsewhere);
  World(d, 1.0);
  Result r = RunAt("run world.yaml --out run -q", d, d);
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunAt("plot '" + (d / "run").string() + "' --no-svg", elsewhere, d);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const std::string gp = Slurp((d / "run" / "plots" / "trajectory.gp").string());
  EXPECT_NE(gp.find("circle at 0,0 size 0.15"), std::string::npos) << "the pillar";
  EXPECT_NE(gp.find("rect from -4,-4 to 4,4"), std::string::npos) << "the room";
  fs::remove(d / "run" / "summary.json");
  r = RunAt("plot '" + (d / "run").string() + "' --no-svg --out '" + (d / "bare").string() + "'", elsewhere, d);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("raven: warning: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("without the room and obstacles"), std::string::npos) << r.err;
  EXPECT_EQ(Slurp((d / "bare" / "trajectory.gp").string()).find("circle at"), std::string::npos);
}

// `raven plot` of a compare folder: a panel per run from above (each titled
// with its label and d_min), the runs overlaid against time, and the
// figures of compare.csv as bars, the bar heights being its values.
TEST(PlotCli, ACompareFolderIsDrawnRunBesideRun) {
  const fs::path d = Dir();
  const std::string world = Src() + "/worlds/default.yaml";
  Result r =
      RunAt("compare '" + world + "' --inner baseline --outer baseline,adaptive --set duration=20 --out cmp -q", d, d);
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunAt("plot cmp", d, d);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"compare_trajectories", "compare_time", "compare_figures"}) {
    const fs::path png = d / "cmp" / "plots" / (std::string(f) + ".png");
    ASSERT_TRUE(fs::exists(png)) << f << "\n" << r.out;
    EXPECT_NE(r.out.find("wrote " + (fs::path("cmp") / "plots" / (std::string(f) + ".png")).string()),
              std::string::npos)
        << r.out;
    EXPECT_GT(raven::render::ReadPng(png.string()).width, 600) << f;
  }
  const std::string traj = Slurp((d / "cmp" / "plots" / "compare_trajectories.gp").string());
  const std::string time = Slurp((d / "cmp" / "plots" / "compare_time.gp").string());
  const std::string bars = Slurp((d / "cmp" / "plots" / "compare_figures.gp").string());
  const std::string csv = Slurp((d / "cmp" / "compare.csv").string());
  for (const std::string label : {"baseline/baseline", "baseline/adaptive"}) {
    EXPECT_NE(traj.find("set title \"" + label + "\\nd_min "), std::string::npos) << label;
    EXPECT_NE(time.find("title '" + label + "'"), std::string::npos) << label;
    // The d_min bar of this run is compare.csv's d_min.
    const size_t row = csv.find(label + ",baseline,");
    ASSERT_NE(row, std::string::npos);
    const size_t dmin = csv.find(",d_min,", row);
    ASSERT_NE(dmin, std::string::npos);
    const std::string value = csv.substr(dmin + 7, csv.find(',', dmin + 7) - dmin - 7);
    EXPECT_NE(bars.find(" " + value + " "), std::string::npos) << label << " d_min " << value;
  }
  EXPECT_NE(traj.find("circle at 0,0 size 0.15"), std::string::npos) << "the pillar";
  EXPECT_NE(time.find("d_min [m]"), std::string::npos);
  EXPECT_NE(bars.find("set title 'd_min [m] (larger: safer)'"), std::string::npos);
}

// `raven plot` of a sweep folder: d_min, departure radius and collision
// class against theta_fail (a curve per pair, a mark per mission) and the
// rings with every phase flown on them.
TEST(PlotCli, ASweepFolderIsDrawnAgainstThetaFail) {
  const fs::path d = Dir();
  const std::string world = Src() + "/worlds/default.yaml";
  Result r = RunAt("sweep '" + world +
                       "' --theta-fail -3.14159:3.14159:4 --combos bi-bo,ai-ao --after-failure 2 "
                       "-q --no-plot -j 2 --out sw",
                   d, d);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  r = RunAt("plot sw --out sw_plots", d, d);
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(d / "sw_plots" / "sweep_curves.png")) << r.out;
  ASSERT_TRUE(fs::exists(d / "sw_plots" / "regions.png")) << r.out;
  const std::string gp = Slurp((d / "sw_plots" / "sweep_curves.gp").string());
  for (const char* pair : {"bi-bo", "ai-ao"})
    EXPECT_NE(gp.find(std::string("title '") + pair + "'"), std::string::npos);
  EXPECT_NE(gp.find("departure radius [m]"), std::string::npos);
  // Every mission has its mark on the class row: 4 phases x 2 pairs, "y" 1 or 2.
  int marks = 0;
  std::istringstream lines(gp);
  bool in_class = false;
  for (std::string l; std::getline(lines, l);) {
    if (l.find("collision class of each mission") != std::string::npos) in_class = true;
    if (in_class && l.size() > 2 && (l.substr(l.size() - 2) == " 1" || l.substr(l.size() - 2) == " 2") &&
        l.find(' ') == l.rfind(' '))
      ++marks;
  }
  EXPECT_EQ(marks, 8) << gp;
  // The rings: every phase flown is a grey dot on its ring.
  const std::string rings = Slurp((d / "sw_plots" / "regions.gp").string());
  EXPECT_NE(rings.find("pt 7 ps 0.35 lc rgb '#999999'"), std::string::npos);
  // A folder of neither kind is refused, saying what it needs.
  fs::create_directories(d / "empty");
  r = RunAt("plot empty", d, d);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("compare.csv or sweep.json"), std::string::npos) << r.err;
}

// Runs a 3 s world of one vehicle q1 hovering at 1 m with `controller` (a
// flow mapping, or "" for the default) and a loss of every rotor to `lambda`
// at `time`, into `run`.
Result RunOneVehicle(const fs::path& d, const fs::path& run, const std::string& controller, double lambda, double time,
                     const std::string& extra = "") {
  const fs::path w = d / "world.yaml";
  {
    std::ofstream f(w);
    f << "duration: 3\nvehicles:\n  - {name: q1, position: [0, 0, 1]"
      << (controller.empty() ? "" : ", controller: " + controller) << "}\n"
      << "failures: [{vehicle: q1, rotor: all, lambda: " << lambda << ", time: " << time << "}]\n"
      << extra;
  }
  return RunIn("run '" + w.string() + "' --out '" + run.string() + "' -q", d);
}

// The health estimate the time series logs (one lambda_hat per
// vehicle) is drawn, dashed, beside the rotors' truth (fig. 5-3), and the
// attitude figure's dashed command is the heading's, the only one there is.
TEST(PlotCli, TheHealthEstimateAndTheHeadingCommandAreDrawn) {
  const fs::path d = Dir();
  const fs::path run = d / "run";
  Result r = RunOneVehicle(d, run, "{type: cmrac, gamma_Lambda: 0.1}", 0.75, 0.5);
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_NE(Slurp((run / "timeseries.csv").string()).find("q1.lambda_hat"), std::string::npos);
  r = RunIn("plot '" + run.string() + "' --no-svg", d);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string gp = Slurp((run / "plots" / "lambda.gp").string());
  EXPECT_NE(gp.find("collective estimate (lambda_hat)"), std::string::npos) << gp;
  EXPECT_NE(gp.find("title 'lambda1'"), std::string::npos) << gp;
  // The attitude figure draws the heading command it says it draws.
  const std::string att = Slurp((run / "plots" / "attitude.gp").string());
  EXPECT_NE(att.find("heading command dashed"), std::string::npos) << att;
  EXPECT_NE(att.find("q1.yaw_cmd"), std::string::npos) << att;
}

// A run with the health monitor draws its band on the lambda
// figure, and its decision as a mark on every figure against time.
TEST(PlotCli, TheHealthMonitorsBandAndDecisionAreDrawn) {
  const fs::path d = Dir();
  const fs::path run = d / "run";
  Result r = RunOneVehicle(d, run, "{type: cmrac, gamma_Lambda: 1.0}", 0.5, 0.5, "health: {}\n");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string summary = Slurp((run / "summary.json").string());
  ASSERT_NE(summary.find("\"kind\": \"health\""), std::string::npos) << "no decision in 3 s: " << summary;
  r = RunIn("plot '" + run.string() + "' --no-svg", d);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string gp = Slurp((run / "plots" / "lambda.gp").string());
  EXPECT_NE(gp.find("0.95 with lines"), std::string::npos) << gp;
  EXPECT_NE(gp.find("title 'health: degraded below'"), std::string::npos);
  EXPECT_NE(gp.find("title 'health: healthy above'"), std::string::npos);
  for (const std::string f : {"lambda", "position", "attitude", "thrusts"})
    EXPECT_NE(Slurp((run / "plots" / (f + ".gp")).string()).find("q1 degraded"), std::string::npos) << f;
  // Without the monitor neither is drawn.
  const fs::path plain = d / "plain";
  ASSERT_EQ(RunOneVehicle(d, plain, "{type: cmrac, gamma_Lambda: 0.1}", 0.75, 0.5).code, 0);
  ASSERT_EQ(RunIn("plot '" + plain.string() + "' --no-svg", d).code, 0);
  EXPECT_EQ(Slurp((plain / "plots" / "lambda.gp").string()).find("health:"), std::string::npos);
}

// A vehicle that went down is marked, at the time it did, on every
// figure against time, so no plot reads a wreck as a flight.
TEST(PlotCli, AVehicleThatWentDownIsMarkedWhereItDid) {
  const fs::path d = Dir();
  const fs::path run = d / "run";
  Result r = RunOneVehicle(d, run, "", 0.1, 0.2);
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunIn("plot '" + run.string() + "'", d);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const std::string f : {"position", "attitude", "thrusts", "lambda"}) {
    const std::string gp = Slurp((run / "plots" / (f + ".gp")).string());
    EXPECT_NE(gp.find("set label 'q1 down'"), std::string::npos) << f;
    EXPECT_NE(gp.find("set arrow from "), std::string::npos) << f;
  }
}

// The label of the `title 'NAME'` series of a gnuplot script: its colour.
std::string ColourOf(const std::string& gp, const std::string& title) {
  const size_t at = gp.find("title '" + title + "'");
  if (at == std::string::npos) return "";
  const size_t lc = gp.rfind("lc rgb '", at);
  return lc == std::string::npos ? "" : gp.substr(lc + 8, 7);
}

// The hex colour of the videos' vehicle i.
std::string VideoColour(int i) {
  const raven::render::Rgb c = raven::render::VehiclePalette(i);
  char b[8];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", static_cast<int>(std::lround(c.x() * 255)),
                static_cast<int>(std::lround(c.y() * 255)), static_cast<int>(std::lround(c.z() * 255)));
  return b;
}

// Every figure against time marks the failure where it happened,
// every figure's title names the run and its loops, and the trajectory marks
// where the failure was; from the summary's events, and from the time series
// alone when the summary is gone.
TEST(PlotCli, EveryTimeFigureMarksTheFailureAndNamesTheRun) {
  const fs::path d = Dir();
  const fs::path run = d / "run";
  Result r = RunIn("run '" + World(d, 1.0).string() + "' --out '" + run.string() + "' -q --seed 7", d);
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunIn("plot '" + run.string() + "' --no-svg", d);
  ASSERT_EQ(r.code, 0) << r.err;
  auto failure_at = [](const std::string& gp) {
    const std::string key = "set label 'q1 failure' at ";
    const size_t at = gp.find(key);
    return at == std::string::npos ? NAN : std::strtod(gp.c_str() + at + key.size(), nullptr);
  };
  for (const std::string f : {"position", "attitude", "thrusts", "lambda"}) {
    const std::string gp = Slurp((run / "plots" / (f + ".gp")).string());
    // World() fails q1's rotor 2 at 0.3 s: the mark is there, within a step.
    EXPECT_NEAR(failure_at(gp), 0.3, 0.011) << f << "\n" << gp;
    EXPECT_NE(gp.find("|  render_test: inner hover_pd, seed 7'"), std::string::npos) << f << "\n" << gp;
  }
  const std::string traj = Slurp((run / "plots" / "trajectory.gp").string());
  EXPECT_NE(traj.find("title 'failure'"), std::string::npos) << traj;
  // Without summary.json the marks come from the lambda columns.
  fs::remove(run / "summary.json");
  r = RunIn("plot '" + run.string() + "' --no-svg --out '" + (d / "bare").string() + "'", d);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NEAR(failure_at(Slurp((d / "bare" / "position.gp").string())), 0.3, 0.011);
}

// A vehicle has the same colour in the plots as in the videos
// (formation worlds too, whose time series has formation.* columns), and
// the separation figure draws where the hulls touch.
TEST(PlotCli, VehiclesHaveTheirVideoColoursAndSeparationShowsContact) {
  const fs::path d = Dir();
  const fs::path run = d / "formation";
  Result r = RunIn("run '" + std::string(RAVEN_SOURCE_ROOT) + "/worlds/default.yaml' --set duration=3 --out '" +
                       run.string() + "' -q",
                   d);
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunIn("plot '" + run.string() + "' --no-svg", d);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string pos = Slurp((run / "plots" / "position.gp").string());
  for (int i = 0; i < 3; ++i) {
    const std::string q = "q" + std::to_string(i + 1);
    EXPECT_EQ(ColourOf(pos, q + ".x"), VideoColour(i)) << q;
    EXPECT_EQ(ColourOf(Slurp((run / "plots" / "trajectory.gp").string()), q), VideoColour(i)) << q;
  }
  const std::string sep = Slurp((run / "plots" / "separation.gp").string());
  EXPECT_NE(sep.find(" 0 with lines"), std::string::npos) << sep;
  EXPECT_NE(sep.find("title 'contact: hulls touch (d_min = 0)'"), std::string::npos) << sep;
  EXPECT_NE(sep.find("inner baseline, outer baseline"), std::string::npos) << sep;
}

// No string reaches gnuplot as code. A folder whose name
// holds a line break is refused with one line; a label with one (a run's
// title) is drawn as text, and nothing runs.
TEST(PlotCli, ALineBreakInAPathOrATitleNeverRunsAsCode) {
  const fs::path d = Dir();
  const fs::path run = d / "run";
  ASSERT_EQ(RunIn("run '" + World(d, 0.5).string() + "' --out '" + run.string() + "' -q", d).code, 0);
  const fs::path pwned = d / "PWNED";
  fs::remove(pwned);
  raven::render::PlotOptions o;
  o.run_dir = run.string();
  o.svg = false;
  o.out_dir = (d / ("pl\nsystem('touch " + pwned.string() + "')\n#")).string();
  try {
    raven::render::PlotRun(o);
    ADD_FAILURE() << "a path with a line break was plotted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("control character"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
  o.out_dir = (d / "plain").string();
  o.run_label = "x'\nsystem('touch " + pwned.string() + "')\n#";
  EXPECT_NO_THROW(raven::render::PlotRun(o));
  EXPECT_TRUE(fs::exists(d / "plain" / "position.png"));
  EXPECT_FALSE(fs::exists(pwned));
}

// `raven plot`'s figures are drawn to FILE.partial and
// renamed: a link planted at that name is removed, its target untouched.
TEST(PlotCli, ALinkAtAFiguresTemporaryNameIsNotWrittenThrough) {
  const fs::path d = Dir();
  const fs::path run = d / "run", plots = d / "plots";
  ASSERT_EQ(RunIn("run '" + World(d, 0.5).string() + "' --out '" + run.string() + "' -q", d).code, 0);
  fs::create_directories(plots);
  const std::string victim = (d / "victim.txt").string();
  std::ofstream(victim) << "keep me";
  for (const char* f : {"position.png.partial", "position.svg.partial"}) fs::create_symlink(victim, plots / f);
  raven::render::PlotOptions o;
  o.run_dir = run.string();
  o.out_dir = plots.string();
  ASSERT_NO_THROW(raven::render::PlotRun(o));
  EXPECT_EQ(Slurp(victim), "keep me");
  for (const char* f : {"position.png", "position.svg"}) {
    EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(plots / f))) << f;
    EXPECT_FALSE(fs::exists(fs::symlink_status(plots / (std::string(f) + ".partial")))) << f;
  }
  EXPECT_GT(raven::render::ReadPng((plots / "position.png").string()).width, 0);
}

// regions.png in the style of figs. 6-5/6-6: every ring says its
// pair and collision share, each class has its colour (the same legend in
// every panel, present or not), the failed vehicle down is an open mark apart
// from the filled collisions, and the marks are large enough to see.
TEST(PlotSweep, RegionsFigureLabelsRingsAndColoursClasses) {
  const fs::path d = Dir();
  raven::render::RegionPanel a{"75% loss", {}}, b{"80% loss", {}};
  a.rings.push_back(
      {"bi-bo", {{-2.0, "trailing"}, {-1.9, "trailing"}, {-1.8, "trailing"}, {0.5, "failed vehicle down"}}, 4, 3, {}});
  a.rings.push_back({"ai-ao", {}, 4, 0, {}});
  b.rings = a.rings;
  b.rings[1].marks = {{1.0, "pillar"}};
  b.rings[1].collided = 1;
  const std::string png = (d / "regions.png").string();
  const std::vector<std::string> files = raven::render::PlotRegions({a, b}, png);
  ASSERT_EQ(files.size(), 2u);
  const std::string gp = Slurp(files[1]);
  EXPECT_NE(gp.find("'bi-bo 75%'"), std::string::npos) << gp;
  EXPECT_NE(gp.find("'ai-ao 0%'"), std::string::npos) << gp;
  EXPECT_NE(gp.find("'ai-ao 25%'"), std::string::npos) << gp;
  // Both panels list all seven classes.
  size_t legend = 0;
  for (size_t at = gp.find("title 'opposite'"); at != std::string::npos; at = gp.find("title 'opposite'", at + 1))
    ++legend;
  EXPECT_EQ(legend, 2u) << gp;
  // Down: open circles (pt 6); collisions filled (pt 7); all at ps > 1.
  EXPECT_NE(gp.find("pt 6 ps 1.3 lc rgb '#7f7f7f' title 'failed vehicle down'"), std::string::npos) << gp;
  EXPECT_NE(gp.find("pt 7 ps 1.3 lc rgb '#d62728' title 'trailing'"), std::string::npos) << gp;
  // The trailing marks are drawn, in their red, in the picture.
  const raven::render::Image img = raven::render::ReadPng(png);
  int red = 0;
  for (size_t k = 0; k < img.rgba.size(); k += 4)
    red += std::abs(img.rgba[k] - 0xd6) < 12 && std::abs(img.rgba[k + 1] - 0x27) < 12 &&
           std::abs(img.rgba[k + 2] - 0x28) < 12;
  EXPECT_GT(red, 3 * 2 * 40) << "three trailing marks in each panel, some 40+ pixels each";
}

// A link planted at regions.png.partial (gnuplot's
// temporary) is removed, not written through; the figure is renamed into place.
TEST(PlotSweep, ALinkAtTheFiguresTemporaryNameIsNotWrittenThrough) {
  const fs::path d = Dir();
  const std::string victim = (d / "victim.txt").string(), png = (d / "regions.png").string();
  std::ofstream(victim) << "keep me";
  fs::create_symlink(victim, png + ".partial");
  raven::render::RegionPanel a{"75% loss", {}};
  a.rings.push_back({"bi-bo", {{-2.0, "trailing"}}, 1, 1, {}});
  ASSERT_NO_THROW(raven::render::PlotRegions({a}, png));
  EXPECT_EQ(Slurp(victim), "keep me");
  EXPECT_FALSE(fs::exists(fs::symlink_status(png + ".partial")));
  EXPECT_FALSE(fs::is_symlink(png));
  EXPECT_GT(raven::render::ReadPng(png).width, 0);
}

// The thrust spectrum by FFT. A sinusoid reads its frequency and
// amplitude at its peak (on a prime number of samples, as the time series'
// 3001 rows), and a constant has no spectrum.
TEST(PlotSpectrum, ASinusoidReadsItsFrequencyAndAmplitude) {
  const double fs = 100.0, a0 = 0.7;
  std::vector<double> f, amp, x(3001);
  // On a bin of the padded grid (4096 points: 300 * fs / 4096 = 7.32 Hz) the
  // peak is the amplitude; between two bins the Hann window's scalloping
  // lowers it, by at most 9% at half a bin on this grid.
  for (const auto& [f0, tol] :
       std::vector<std::pair<double, double>>{{300 * fs / 4096, 1e-3}, {300.5 * fs / 4096, 0.09}}) {
    for (size_t i = 0; i < x.size(); ++i) x[i] = 2.0 + a0 * std::sin(2 * M_PI * f0 * i / fs);
    raven::render::AmplitudeSpectrum(x, fs, f, amp);
    ASSERT_FALSE(f.empty());
    EXPECT_NEAR(f.back(), fs / 2, 1e-9);
    const size_t k = std::max_element(amp.begin(), amp.end()) - amp.begin();
    EXPECT_NEAR(f[k], f0, f[1] - f[0]);
    EXPECT_LE(amp[k], a0 * (1 + 1e-3)) << f0;
    EXPECT_GE(amp[k], a0 * (1 - tol)) << f0;
  }
  std::vector<double> c(3001, 4.2);
  raven::render::AmplitudeSpectrum(c, fs, f, amp);
  EXPECT_LT(*std::max_element(amp.begin(), amp.end()), 1e-12);
}

// The reproducer's folder name (a line break,
// a gnuplot system() call, a comment) given to run, plot and sweep never runs
// as code: plot and sweep refuse it in one line, and the video (ffmpeg,
// started without a shell) takes a name full of shell syntax as a name.
TEST(PlotCli, TheReproducersFolderNameRunsNothing) {
  const fs::path d = Dir();
  const fs::path pwned = d / "PWNED";
  fs::remove(pwned);
  const std::string D = (d / ("pl2\nsystem(\"touch " + pwned.string() + "\")\n#")).string();
  Result r = RunIn("run '" + World(d, 0.5).string() + "' --out '" + D + "' -q", d);
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunIn("plot '" + D + "' --no-svg", d);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("control character"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  r = RunIn("sweep '" + std::string(RAVEN_SOURCE_ROOT) +
                "/worlds/circle_pillar.yaml' --theta-fail 0 --after-failure 1 "
                "-q -j 1 --out '" +
                D + "sweep'",
            d);
  EXPECT_FALSE(fs::exists(pwned)) << r.out << r.err;
  // A shell's syntax in a video's name is only a name.
  const fs::path video = d / "a'b $(touch PWNED); `touch PWNED`.mp4";
  std::string quoted = "'";  // the test's own shell must not run it either
  for (char c : video.string()) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  quoted += "'";
  r = RunIn("render '" + World(d, 0.2).string() + "' --size 160x120 -q --out " + quoted, d);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(video)) << r.out << r.err;
  EXPECT_FALSE(fs::exists(pwned));
  EXPECT_FALSE(fs::exists(d / "PWNED"));
}

}  // namespace

// The figures draw at once, one gnuplot per core. One that fails
// (here a gnuplot that refuses the thrusts figure) is the error, named by its
// script, and every other figure is drawn and kept, as when they ran one by one.
TEST(PlotCli, AFigureThatFailsIsTheErrorAndTheOthersAreKept) {
  const fs::path d = Dir();
  const fs::path run = d / "run";
  ASSERT_EQ(RunIn("run '" + World(d, 0.5).string() + "' --out '" + run.string() + "' -q", d).code, 0);
  const fs::path fake = d / "gnuplot_but_thrusts";
  {
    std::ofstream f(fake);
    f << "#!/bin/sh\ncase \"$1\" in *thrusts.gp) echo 'line 1: error: refused by the test' >&2; exit 1;; esac\n"
         "exec gnuplot \"$@\"\n";
  }
  fs::permissions(fake, fs::perms::owner_all);
  raven::render::PlotOptions o;
  o.run_dir = run.string();
  o.out_dir = (d / "plots").string();
  o.svg = false;
  o.gnuplot = fake.string();
  try {
    raven::render::PlotRun(o);
    ADD_FAILURE() << "a failed figure was not reported";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("gnuplot failed on " + (d / "plots" / "thrusts.gp").string()), std::string::npos) << m;
    EXPECT_NE(m.find("refused by the test"), std::string::npos) << m;
  }
  EXPECT_FALSE(fs::exists(d / "plots" / "thrusts.png"));
  for (const char* f : {"position.png", "attitude.png", "trajectory.png"})
    EXPECT_TRUE(fs::exists(d / "plots" / f)) << f;
}

namespace {

// A time series raven did not write (a word for a number, time going back,
// cut in a row) or a folder with nothing to plot is bad input: exit 2 and
// one line naming the file, and an --out folder the plot would have made
// is not left behind. An --out folder that was there stays, with its files.
TEST(PlotCli, BadInputExitsTwoAndLeavesNoOutFolderBehind) {
  const fs::path d = Dir() / "bad_input";
  fs::remove_all(d);
  fs::create_directories(d / "empty");
  const std::vector<std::pair<std::string, std::string>> series = {
      {"word", "t,q1.x\n0,1\nabc,2\n"}, {"back", "t,q1.x\n0,1\n1,2\n0.5,3\n"}, {"cut", "t,q1.x,q1.y\n0,1,2\n1,2\n"}};
  for (const auto& [name, text] : series) {
    fs::create_directories(d / name);
    std::ofstream(d / name / "timeseries.csv") << text;
    const fs::path out = d / (name + "_plots");
    const Result r = RunIn("plot '" + (d / name).string() + "' --out '" + out.string() + "'", d);
    EXPECT_EQ(r.code, 2) << name << ": " << r.err;
    EXPECT_NE(r.err.find("timeseries.csv"), std::string::npos) << name << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << name;
  }
  const Result none = RunIn("plot '" + (d / "empty").string() + "' --out '" + (d / "none_plots").string() + "'", d);
  EXPECT_EQ(none.code, 2) << none.err;
  EXPECT_FALSE(fs::exists(d / "none_plots"));
  fs::create_directories(d / "kept");
  std::ofstream(d / "kept" / "notes.txt") << "mine\n";
  const Result kept = RunIn("plot '" + (d / "word").string() + "' --out '" + (d / "kept").string() + "'", d);
  EXPECT_EQ(kept.code, 2) << kept.err;
  EXPECT_TRUE(fs::exists(d / "kept" / "notes.txt"));
}

}  // namespace
