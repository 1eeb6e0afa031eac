// The golden test: a canonical scene flown for a fixed number of steps must
// end in a recorded state hash. Any change to the physics, the rotor model,
// the controllers, prop-wash, the formation law, the noise streams or the
// order of operations that alters results changes this hash.
//
// Updating it deliberately: run
//   ./build/tests/worlds/test_golden --gtest_filter=Golden.*
// read the new hash from the failure message, paste it into kGoldenHash
// below, and say in the commit message which change altered the results
// and why that is intended. Never update it to make an unexplained change pass.
#include <gtest/gtest.h>

#include "worlds/sim/simulation.h"

namespace raven::worlds {
namespace {

// The canonical scene: four vehicles on the pillar circle (prop-wash on, as
// in every formation world), an adaptive inner loop, noise, a 90% loss of
// every rotor of q1 at 0.3 s: it falls onto the floor (a contact and a
// crash) while the other three fly on.
const char* kCanonical = R"(
seed: 7
noise: {position: 0.001, attitude: 0.002}
obstacles:
  - {type: pillar, name: pillar, position: [0, 0, 0], radius: 0.15, height: 3}
formation: {vehicles: 4, radius: 1.5, height: 1.0, omega: 0.4, start: 0.5}
vehicles:
  - {controller: {type: mrac}}
failures:
  - {vehicle: q1, rotor: all, lambda: 0.1, time: 0.3}
propwash: {enabled: true}
collisions: {dynamics: true}
)";

constexpr int kSteps = 1500;
// Recorded on 2026-12-13 (branch issue9, the commit adding this test) as
// c7178a5a2020e557; re-recorded at the merge with main, whose floor is a
// Bullet slab rather than a plane (box-on-box contact), whose static bodies
// collide with vehicles only, and whose (3.23) gains are computed by
// controllers/analysis (last-bit differences in the MRAC gains).
// Re-recorded 2026-12-16 (issue 14) for named model changes, each of which
// moves it: the allocator gives up yaw before lift by rotor pair (the scene's
// 90% collective loss saturates), the projection holds theta_hat on its ball
// in discrete time (two healthy vehicles reach the bound at 1.16-1.27 s), the
// onboard attitude stiffness (3 N/rad), the delay-free default LQR weights,
// the deviation regressor [x_t - x_eq(r), 1], and adaptation paused while
// the allocator cuts the command. Re-recorded again the same day (issue 14,
// cause 5): the inner loops' horizontal velocities are relative to the
// formation slot's velocity (InnerLoopConfig::command_velocity), which moves
// every vehicle of the scene once the circle starts at 0.5 s. And again
// (issue 21, item 1): the scene's adaptive outer loop takes its bias (6.4)
// from the offsets from the slots less their median (formation.bias:
// relative_offsets), which moves the healthy vehicles once q1 falls. And
// again (issue 21, item 4): each of the 16 dead-zones (3.19) is sized from
// the vehicle's own no-failure hover (controller.dead_zone: measured) instead
// of one 4-sigma value for all; with dead_zone: uniform the scene still
// hashes to the previous 35340d63bb8d7fe7.
constexpr const char* kGoldenHash = "f040f2961aea36db";

TEST(Golden, CanonicalSceneHashesToTheRecordedValue) {
  const WorldSpec spec = ParseScenario(kCanonical, "canonical.yaml");
  ASSERT_EQ(spec.vehicles.size(), 4u);
  ASSERT_TRUE(spec.propwash.enabled);
  Simulation sim(spec);
  for (int k = 0; k < kSteps; ++k) sim.step();
  ASSERT_FALSE(sim.fault()) << sim.fault()->describe();
  // The scene does what it is meant to exercise: the failure and a contact.
  bool failure = false, floor_contact = false;
  for (const Event& e : sim.events()) {
    failure = failure || (e.kind == "failure" && e.vehicle == "q1");
    floor_contact = floor_contact || (e.kind == "crash" && e.vehicle == "q1" && e.detail.find("floor") != std::string::npos);
  }
  EXPECT_TRUE(failure);
  EXPECT_TRUE(floor_contact);
  for (int i = 1; i < 4; ++i) EXPECT_FALSE(sim.crashed(i)) << i;
  EXPECT_EQ(sim.state_hash(), kGoldenHash) << "the canonical scene's results changed; see the top of this file";
}

TEST(Golden, TheHashIsTheSameTwice) {
  const WorldSpec spec = ParseScenario(kCanonical, "canonical.yaml");
  Simulation a(spec), b(spec);
  for (int k = 0; k < 300; ++k) {
    a.step();
    b.step();
  }
  EXPECT_EQ(a.state_hash(), b.state_hash());
}

}  // namespace
}  // namespace raven::worlds
