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
// The scene's hash. How to re-record it is at the top of this file; the
// commit that does says which model change moved it.
constexpr const char* kGoldenHash = "c38ea3349778a2c1";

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
    floor_contact =
        floor_contact || (e.kind == "crash" && e.vehicle == "q1" && e.detail.find("floor") != std::string::npos);
  }
  EXPECT_TRUE(failure);
  EXPECT_TRUE(floor_contact);
  for (int i = 1; i < 4; ++i) EXPECT_FALSE(sim.crashed(i)) << i;
  EXPECT_EQ(sim.state_hash(), kGoldenHash) << "the canonical scene's results changed; see the top of this file";
}

// The loop without the predictor and the gain rule, the formation's start
// as a step, and the outer loop's bias moving every command with the
// unbiased slot's velocity, is the loop as it was before any of them
// existed: the scene flown so still ends in the hash recorded then.
TEST(Golden, WithoutThePredictorTheGainRuleAndTheRampTheSceneIsAsBefore) {
  const WorldSpec spec =
      ParseScenario(kCanonical, "canonical.yaml",
                    {"vehicles.0.controller.predictor=false", "vehicles.0.controller.gain_rule=false",
                     "formation.ramp=0", "formation.bias_self=true", "formation.bias_velocity=false"});
  Simulation sim(spec);
  for (int k = 0; k < kSteps; ++k) sim.step();
  EXPECT_EQ(sim.state_hash(), "f040f2961aea36db");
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
