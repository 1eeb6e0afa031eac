// MissionRenderer as an observer: frames at k/fps of simulated time, and a
// run that is rendered ends in exactly the state of one that is not.
#include <gtest/gtest.h>

#include <cmath>

#include "worlds/experiments/compare.h"
#include "worlds/mission_render/mission_renderer.h"
#include "worlds/scenario/scenario.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {
namespace {

WorldSpec Spec(double dt) {
  return ParseScenario(
      "name: mr\nduration: 0.7\ndt: " + std::to_string(dt) +
          "\nobstacles: [{type: pillar, position: [0, 0, 0], radius: 0.15, height: 3}]\n"
          "vehicles:\n  - {name: a, position: [-1, 0, 1], controller: {type: hover_pd, target: [-0.5, 0.5, 1.3]}}\n"
          "  - {name: b, position: [1, 0, 1]}\n"
          "failures: [{vehicle: a, rotor: 3, lambda: 0.4, time: 0.2}]\n",
      "<test>");
}

RenderOptions Tiles() {
  RenderOptions o;  // no video, no PNGs: frames only come back from observe()
  o.width = 160;
  o.height = 120;
  o.fps = 20.0;
  return o;
}

TEST(MissionRenderer, FramesAtEveryPeriodOfSimulatedTimeWhateverDt) {
  for (const double dt : {0.001, 0.0025}) {
    const WorldSpec spec = Spec(dt);
    MissionRenderer mr(spec, Tiles());
    Simulation sim(spec);
    std::vector<double> times;
    RunOptions run;
    run.observer = [&](const Simulation& s) {
      if (mr.observe(s)) times.push_back(s.time_s());
    };
    sim.run(run);
    mr.finish();
    const int expected = static_cast<int>(std::floor(spec.duration_s * 20.0 + 1e-9)) + 1;
    ASSERT_EQ(static_cast<int>(times.size()), expected) << "dt " << dt;
    EXPECT_EQ(mr.frames(), expected);
    for (size_t k = 0; k < times.size(); ++k) EXPECT_NEAR(times[k], k / 20.0, dt) << "frame " << k;
  }
}

TEST(MissionRenderer, RenderingDoesNotChangeTheRun) {
  const WorldSpec spec = Spec(0.001);
  Simulation plain(spec);
  plain.run();
  Simulation watched(spec);
  MissionRenderer mr(spec, Tiles());
  RunOptions run;
  run.observer = [&](const Simulation& s) { mr.observe(s); };
  watched.run(run);
  EXPECT_GT(mr.frames(), 0);
  EXPECT_EQ(plain.state_hash(), watched.state_hash());
}

TEST(MissionRenderer, FrameStateFollowsTheSimulation) {
  const WorldSpec spec = Spec(0.001);
  MissionRenderer mr(spec, Tiles());
  Simulation sim(spec);
  for (int i = 0; i < 300; ++i) sim.step();  // past the failure at 0.2 s
  const render::FrameState f = mr.frame_state(sim);
  ASSERT_EQ(f.vehicles.size(), 2u);
  EXPECT_EQ((f.vehicles[0].p_W - sim.vehicle_state(0).p_WB).norm(), 0.0);
  EXPECT_LT(f.vehicles[0].lambda[2], 1.0);  // rotor 3 of vehicle a
  EXPECT_EQ(f.vehicles[1].lambda.minCoeff(), 1.0);
  EXPECT_EQ((f.vehicles[0].command_W - sim.command(0)).norm(), 0.0);
  EXPECT_EQ(mr.scene().obstacles.size(), 1u);
  EXPECT_FALSE(f.overlay.empty());  // the failure event
}

TEST(MissionRenderer, BadOptionsAreRefused) {
  const WorldSpec spec = Spec(0.001);
  RenderOptions o = Tiles();
  o.width = 161;
  EXPECT_NE(ValidateRenderOptions(spec, o), "");
  EXPECT_THROW(MissionRenderer(spec, o), std::runtime_error);
  o = Tiles();
  o.camera = "follow:zz";
  EXPECT_NE(ValidateRenderOptions(spec, o), "");
  o.camera = "follow:b";
  EXPECT_EQ(ValidateRenderOptions(spec, o), "");
}

// --from T skips the frames before T; the run is still simulated
// from 0 (the same end state), and the trails of the first frame reach back
// before T.
TEST(MissionRenderer, FromSkipsOnlyTheFramesBeforeIt) {
  const WorldSpec spec = Spec(0.001);
  RenderOptions o = Tiles();
  o.from_s = 0.33;
  MissionRenderer mr(spec, o);
  Simulation sim(spec);
  std::vector<double> times;
  size_t first_trail = 0;
  RunOptions run;
  run.observer = [&](const Simulation& s) {
    if (mr.observe(s)) {
      if (times.empty()) first_trail = mr.frame_state(s).vehicles[0].trail_W.size();
      times.push_back(s.time_s());
    }
  };
  sim.run(run);
  mr.finish();
  const long long first = static_cast<long long>(std::ceil(o.from_s * o.fps - 1e-9));
  const long long last = static_cast<long long>(std::floor(spec.duration_s * o.fps + 1e-9));
  ASSERT_EQ(static_cast<long long>(times.size()), last - first + 1);
  EXPECT_EQ(mr.frames(), last - first + 1);
  EXPECT_NEAR(times.front(), first / o.fps, spec.dt_s);
  EXPECT_NEAR(mr.first_frame_s(), first / o.fps, spec.dt_s);
  EXPECT_GE(times.front(), o.from_s);
  EXPECT_GT(first_trail, 1u);  // samples from before from_s
  Simulation plain(spec);
  plain.run();
  EXPECT_EQ(plain.state_hash(), sim.state_hash());
}

TEST(MissionRenderer, FromOutsideTheRunIsRefused) {
  const WorldSpec spec = Spec(0.001);
  for (const double bad : {-0.1, spec.duration_s, spec.duration_s + 1.0, std::nan("")}) {
    EXPECT_NE(ValidateRenderFrom(spec, bad, 20.0), "") << bad;
    RenderOptions o = Tiles();
    o.from_s = bad;
    EXPECT_EQ(ValidateRenderOptions(spec, o).rfind("--from: ", 0), 0u) << ValidateRenderOptions(spec, o);
    EXPECT_THROW(MissionRenderer(spec, o), std::runtime_error);
  }
  // Below the duration but after the last frame: no frame to show.
  // At 1 fps: half a period after the last frame (t = 0 for a 0.7 s run).
  const double after_last = std::floor(spec.duration_s) + 0.5;
  ASSERT_LT(after_last, spec.duration_s);
  EXPECT_NE(ValidateRenderFrom(spec, after_last, 1.0), "");
  for (const double good : {0.0, 0.35, spec.duration_s - 0.01})
    EXPECT_EQ(ValidateRenderFrom(spec, good, 100.0), "") << good;
}

// A collision is marked in the scene where it happened, for
// kContactHoldS and then fading over kContactFadeS.
TEST(MissionRenderer, ACollisionIsMarkedWhereItHappened) {
  // Vehicle a flies through the pillar (collision dynamics off: it passes, the collision is counted).
  const WorldSpec spec = ParseScenario(
      "name: hit\nduration: 8\ncollisions: {dynamics: false}\n"
      "obstacles: [{type: pillar, name: column, position: [0, 0, 0], radius: 0.2, height: 3}]\n"
      "vehicles:\n  - {name: a, position: [-1.2, 0, 1], controller: {type: hover_pd, target: [1.2, 0, 1]}}\n",
      "<test>");
  MissionRenderer mr(spec, Tiles());
  Simulation sim(spec);
  double hit_s = -1.0;
  std::vector<render::ContactMark> at_hit, later, faded;
  RunOptions run;
  run.observer = [&](const Simulation& s) {
    mr.observe(s);
    if (hit_s < 0)
      for (const Event& e : s.events())
        if (e.kind == "collision") {
          hit_s = e.t_s;
          at_hit = mr.frame_state(s).contacts;
        }
    if (hit_s >= 0 && later.empty() && s.time_s() >= hit_s + kContactHoldS + 0.5 * kContactFadeS)
      later = mr.frame_state(s).contacts;
    if (hit_s >= 0 && s.time_s() >= hit_s + kContactHoldS + kContactFadeS + 0.1) faded = mr.frame_state(s).contacts;
  };
  sim.run(run);
  ASSERT_GE(hit_s, 0.0) << "no collision: the test world must fly through the pillar";
  ASSERT_LT(hit_s + kContactHoldS + kContactFadeS + 0.1, spec.duration_s);
  ASSERT_EQ(at_hit.size(), 1u);
  // On the pillar's surface (the point nearest the vehicle), at full strength.
  EXPECT_NEAR(at_hit[0].p_W.head<2>().norm(), spec.obstacles[0].radius_m, 1e-9);
  EXPECT_GT(at_hit[0].p_W.z(), 0.0);
  EXPECT_LT(at_hit[0].p_W.z(), spec.obstacles[0].height_m);
  EXPECT_EQ(at_hit[0].strength, 1.0f);
  // Fading, at the same place; then gone.
  ASSERT_EQ(later.size(), 1u);
  EXPECT_EQ((later[0].p_W - at_hit[0].p_W).norm(), 0.0);
  EXPECT_LT(later[0].strength, 1.0f);
  EXPECT_GT(later[0].strength, 0.0f);
  EXPECT_TRUE(faded.empty());
}

// Every panel of the compare video plays to its own end, then
// holds its last tile; failures stay aligned.
TEST(CompareVideo, EveryPanelPlaysToItsOwnEndThenHolds) {
  const double fps = 30.0;
  CompareResult r;
  // Run 0 fails first; run 1 later (so it is shifted and, as long, ends
  // first); run 2 has no failure and is shorter.
  const std::vector<double> fail_s = {1.0, 1.5, -1.0}, end_s = {3.0, 3.0, 2.0};
  std::vector<size_t> tiles;
  for (size_t k = 0; k < fail_s.size(); ++k) {
    RunSummary s;
    s.simulated_s = end_s[k];
    if (fail_s[k] >= 0) s.events.push_back(Event{fail_s[k], "q1", "failure", ""});
    r.runs.push_back(s);
    r.labels.push_back("run" + std::to_string(k));
    tiles.push_back(static_cast<size_t>(std::floor(end_s[k] * fps + 1e-9)) + 1);
  }
  const CompareVideoPlan p = PlanCompareVideo(r, tiles, fps);
  ASSERT_EQ(p.shift.size(), tiles.size());
  // The video lasts until the last panel's end: the longest of tiles less shift.
  size_t longest = 0;
  for (size_t k = 0; k < tiles.size(); ++k) longest = std::max(longest, tiles[k] - p.shift[k]);
  EXPECT_EQ(p.frames, longest);
  EXPECT_GT(p.shift[1], 0u);
  EXPECT_GT(p.frames, tiles[1] - p.shift[1]);  // the shifted run ends before the video does
  for (size_t k = 0; k < tiles.size(); ++k) {
    SCOPED_TRACE("run " + std::to_string(k));
    size_t expect = p.shift[k], shown = 0;
    for (size_t f = 0; f < p.frames; ++f) {
      bool held = false;
      const size_t i = p.tile(k, f, &held);
      if (!held) {  // in order, each tile once, up to the last
        EXPECT_EQ(i, expect) << "frame " << f;
        ++expect, ++shown;
      } else {  // then the last tile, held, to the end
        EXPECT_EQ(i, tiles[k] - 1) << "frame " << f;
        EXPECT_EQ(expect, tiles[k]) << "held before its end, frame " << f;
      }
    }
    EXPECT_EQ(shown, tiles[k] - p.shift[k]);  // its own end is reached
  }
  // The failures fall on the same output frame.
  const long long f0 = std::llround(fail_s[0] * fps) - static_cast<long long>(p.shift[0]);
  const long long f1 = std::llround(fail_s[1] * fps) - static_cast<long long>(p.shift[1]);
  EXPECT_EQ(f0, f1);
  EXPECT_EQ(p.shift[2], 0u);  // no failure: from t = 0
}

}  // namespace
}  // namespace raven::worlds
