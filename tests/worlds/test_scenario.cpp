// Scenario parsing: defaults, overrides, and errors that name the field.
#include "worlds/scenario/scenario.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "vehicles/quadrotor_params.h"

namespace raven::worlds {
namespace {

const char* kMinimal = "vehicles:\n  - position: [0, 0, 1]\n";

std::string ErrorOf(const std::string& yaml, const std::vector<std::string>& sets = {}) {
  try {
    ParseScenario(yaml, "w.yaml", sets);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, DefaultsForEverythingNotSet) {
  const WorldSpec w = ParseScenario(kMinimal, "dir/minimal.yaml");
  EXPECT_EQ(w.name, "minimal");
  EXPECT_DOUBLE_EQ(w.dt_s, 1e-3);
  EXPECT_DOUBLE_EQ(w.rates.sensor_hz, 100.0);
  ASSERT_EQ(w.vehicles.size(), 1u);
  EXPECT_EQ(w.vehicles[0].name, "q1");
  EXPECT_EQ(w.vehicles[0].params.name, "draganflyer");
  EXPECT_EQ(w.vehicles[0].controller.target_m, Eigen::Vector3d(0, 0, 1));  // holds where it starts
  EXPECT_TRUE(w.room.walls);
}

TEST(Scenario, OverridesReplaceAndAddKeys) {
  const WorldSpec w =
      ParseScenario(kMinimal, "w.yaml",
                    {"duration=2", "vehicles.0.mass=0.6", "delay=0.04", "failures=[{rotor: 1, lambda: 0.2, time: 1}]"});
  EXPECT_DOUBLE_EQ(w.duration_s, 2.0);
  EXPECT_DOUBLE_EQ(w.vehicles[0].params.mass_kg, 0.6);
  EXPECT_DOUBLE_EQ(w.loop_delay.delay_s, 0.04);
  ASSERT_EQ(w.failures.size(), 1u);
  EXPECT_EQ(w.failures[0].rotor, 0);
  EXPECT_DOUBLE_EQ(w.failures[0].lambda, 0.2);
}

TEST(Scenario, UnknownKeyNamesFileLineColumnAndKnownKeys) {
  const std::string e = ErrorOf("duration: 3\nvehicles:\n  - position: [0, 0, 1]\n    masss: 2\n");
  EXPECT_EQ(e.rfind("w.yaml:4:5: error: vehicles.0.masss: unknown key 'masss'", 0), 0u) << e;
  EXPECT_NE(e.find("mass"), std::string::npos);
}

TEST(Scenario, WrongTypeNamesTheField) {
  const std::string e = ErrorOf("duration: long\nvehicles:\n  - {}\n");
  EXPECT_EQ(e.rfind("w.yaml:1:11: error: duration: expected a number, got 'long'", 0), 0u) << e;
  EXPECT_NE(ErrorOf("vehicles:\n  - position: [0, 1]\n").find("vehicles.0.position: expected a list of 3 numbers"),
            std::string::npos);
}

// A vehicle's name heads CSV columns and names files, so it is a
// letter then letters, digits, '_' or '-'; anything else is one located line.
TEST(Scenario, VehicleAndObstacleNamesAreWhatACsvHeaderAndAFileNameCarry) {
  EXPECT_EQ(ErrorOf("vehicles:\n  - {name: q1}\n  - {name: lead-2_b, position: [2, 0, 1]}\n"), "");
  const std::vector<std::pair<std::string, std::string>> bad = {{"'a,b'", "may hold only letters"},
                                                                {"a b", "may hold only letters"},
                                                                {"\"x\\ny\"", "'x\\x0ay' may hold only"},
                                                                {"a/b", "may hold only letters"},
                                                                {"1q", "must start with a letter"},
                                                                {"\"\"", "'' is empty"},
                                                                {"formation", "taken by the formation's columns"},
                                                                {std::string(33, 'q'), "longer than 32"}};
  for (const auto& [name, why] : bad) {
    const std::string e = ErrorOf("vehicles:\n  - {name: " + name + "}\n");
    EXPECT_EQ(e.rfind("w.yaml:2:12: error: vehicles.0.name: vehicle name ", 0), 0u) << name << ": " << e;
    EXPECT_NE(e.find(why), std::string::npos) << name << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  const std::string o = ErrorOf("obstacles: [{name: 'pil lar'}]\nvehicles: [{}]\n");
  EXPECT_NE(o.find("obstacles.0.name: obstacle name 'pil lar' may hold only letters"), std::string::npos) << o;
  // Through --set too.
  EXPECT_NE(ErrorOf(kMinimal, {"vehicles.0.name=a;b"}).find("vehicle name 'a;b' may hold only"), std::string::npos);
}

// A device or a pipe that never ends is read no further
// than the size limit (before: until bad_alloc), and a binary file is named.
TEST(Scenario, AnEndlessOrBinaryFileIsRefusedWithoutReadingItAll) {
  for (const std::string dev : {"/dev/zero", "/dev/urandom"}) {
    try {
      LoadScenario(dev);
      ADD_FAILURE() << dev << " loaded";
    } catch (const ScenarioError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(dev + ":1:1: error: more than " + std::to_string(kMaxScenarioBytes) + " bytes", 0), 0u) << m;
    }
  }
  const std::string bin = ::testing::TempDir() + "/binary.yaml";
  {
    std::ofstream f(bin, std::ios::binary);
    f << "name: x\n" << std::string(3, '\0');
  }
  try {
    LoadScenario(bin);
    ADD_FAILURE() << "a binary file loaded";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("binary data (byte 0x00)"), std::string::npos) << e.what();
  }
}

// What follows a '---' or '...' is not silently ignored.
TEST(Scenario, ASecondYamlDocumentIsAnErrorNotIgnored) {
  for (const std::string sep : {"---\n", "...\n"}) {
    const std::string e = ErrorOf(std::string(kMinimal) + sep + "duration: 5\n");
    EXPECT_EQ(e.rfind("w.yaml:4:1: error: a second YAML document", 0), 0u) << sep << e;
  }
  // A document marker at the start, and one closing the file, are still one document.
  EXPECT_EQ(ErrorOf("---\n" + std::string(kMinimal) + "...\n"), "");
}

TEST(Scenario, OutOfRangeValuesAreRejected) {
  EXPECT_NE(ErrorOf("vehicles:\n  - mass: -0.5\n").find("w.yaml:2:11: error: vehicles.0.mass: must be > 0 kg"),
            std::string::npos)
      << ErrorOf("vehicles:\n  - mass: -0.5\n");
  EXPECT_NE(
      ErrorOf("vehicles:\n  - {}\nfailures:\n  - {lambda: 1.5}\n").find("failures.0.lambda: lambda must be in [0, 1]"),
      std::string::npos);
  EXPECT_NE(ErrorOf("vehicles:\n  - {}\nfailures:\n  - {lambda: -0.1, time: 1}\n").find("[0, 1]"), std::string::npos);
  EXPECT_NE(ErrorOf("vehicles:\n  - {}\nrates:\n  sensor: 300\n").find("rates.sensor: rate 300"), std::string::npos);
  EXPECT_NE(ErrorOf("vehicles:\n  - {}\ndelay: 0.0405\n").find("delay: delay 0.0405"), std::string::npos);
  EXPECT_NE(ErrorOf("vehicles:\n  - {}\nfailures:\n  - {rotor: 5, lambda: 0.5}\n").find("failures.0.rotor"),
            std::string::npos);
  EXPECT_NE(ErrorOf("vehicles:\n  - {}\nfailures:\n  - {vehicle: q9, lambda: 0.5}\n").find("no vehicle 'q9'"),
            std::string::npos);
  EXPECT_NE(ErrorOf("duration: 1\n").find("at least one vehicle"), std::string::npos);
}

TEST(Scenario, BrokenYamlGivesItsPosition) {
  const std::string e = ErrorOf("vehicles:\n  - position: [0, 0, 1\n");
  EXPECT_EQ(e.rfind("w.yaml:", 0), 0u);
  EXPECT_NE(e.find("error: invalid YAML"), std::string::npos) << e;
}

TEST(Scenario, OverrideErrorsNameTheSet) {
  EXPECT_EQ(
      ErrorOf(kMinimal, {"vehicles.0.mass=-1"}).rfind("--set vehicles.0.mass: error: vehicles.0.mass: must be > 0", 0),
      0u)
      << ErrorOf(kMinimal, {"vehicles.0.mass=-1"});
  EXPECT_NE(ErrorOf(kMinimal, {"durationn=3"}).find("--set durationn: error: durationn: unknown key"),
            std::string::npos)
      << ErrorOf(kMinimal, {"durationn=3"});
  EXPECT_NE(ErrorOf(kMinimal, {"vehicles.3.mass=1"}).find("not an index"), std::string::npos);
  EXPECT_NE(ErrorOf(kMinimal, {"nonsense"}).find("expected key=value"), std::string::npos);
}

// An override without a value (--set duration=, or
// null) is an error, not the default in place of the file's value.
TEST(Scenario, AnOverrideWithoutAValueIsAnErrorNotTheDefault) {
  const std::string file = "duration: 0.7\nvehicles:\n  - position: [0, 0, 1]\n";
  for (const std::string kv : {"duration=", "duration= ", "duration=~", "duration=null", "vehicles.0.mass="}) {
    const std::string key = kv.substr(0, kv.find('='));
    const std::string e = ErrorOf(file, {kv});
    EXPECT_EQ(e.rfind("--set " + key + ": error: ", 0), 0u) << kv << ": " << e;
    EXPECT_NE(e.find("value"), std::string::npos) << e;
  }
  // A value is still a value: an empty list, false, 0, a quoted empty string reach their keys' checks.
  EXPECT_EQ(ErrorOf(file, {"failures=[]", "outputs.timeseries=false"}), "");
  EXPECT_NE(ErrorOf(file, {"duration=abc"}).find("--set duration: error: duration: expected a number"),
            std::string::npos);
}

// An error in a mapping a --set made on its way to its
// key (newkey in newkey.sub=1) names that --set, not the file's first line.
TEST(Scenario, AnErrorInWhatAnOverrideMadeNamesTheOverride) {
  EXPECT_EQ(ErrorOf(kMinimal, {"newkey.sub=1"}).rfind("--set newkey.sub: error: newkey: unknown key 'newkey'", 0), 0u)
      << ErrorOf(kMinimal, {"newkey.sub=1"});
  EXPECT_EQ(ErrorOf(kMinimal, {"vehicles.0.foo.bar=1"})
                .rfind("--set vehicles.0.foo.bar: error: vehicles.0.foo: unknown key", 0),
            0u)
      << ErrorOf(kMinimal, {"vehicles.0.foo.bar=1"});
  // failures.0.time on a file without failures makes a mapping where a list belongs.
  EXPECT_EQ(
      ErrorOf(kMinimal, {"failures.0.time=1"}).rfind("--set failures.0.time: error: failures: expected a list", 0), 0u)
      << ErrorOf(kMinimal, {"failures.0.time=1"});
  // What the file itself says is still located in the file.
  EXPECT_EQ(ErrorOf("room: {sise: 1}\n" + std::string(kMinimal), {"room.walls=false"})
                .rfind("w.yaml:1:8: error: room.sise:", 0),
            0u)
      << ErrorOf("room: {sise: 1}\n" + std::string(kMinimal), {"room.walls=false"});
}

// A vehicle is referred to by index or by name; names
// start with a letter (and may not hold ',' or a newline, which would break
// timeseries.csv), so a number is always an index, never a name.
TEST(Scenario, AVehicleNumberIsAnIndexBecauseNoNameIsANumber) {
  const std::string two = "vehicles:\n  - {name: a, position: [0, 0, 1]}\n  - {name: b, position: [1, 0, 1]}\n";
  for (const std::string v : {"1", "\"1\"", "b"}) {
    const WorldSpec w =
        ParseScenario(two + "failures:\n  - {vehicle: " + v + ", rotor: 1, lambda: 0.5, time: 1}\n", "w.yaml");
    ASSERT_EQ(w.failures.size(), 1u);
    EXPECT_EQ(w.failures[0].vehicle, 1) << v;
  }
  for (const std::string name : {"1", "\"1\"", "\"01\""})
    EXPECT_NE(ErrorOf("vehicles:\n  - {name: " + name + "}\n").find("must start with a letter"), std::string::npos)
        << name;
  EXPECT_NE(ErrorOf(two + "failures:\n  - {vehicle: 2, lambda: 0.5, time: 1}\n").find("no vehicle '2'"),
            std::string::npos);
}

// The formation's circle must miss every pillar, grown
// by a vehicle's half span; a pillar off the circle (in a room's corner) is
// no obstacle to it, and one on it is refused with the radii that clear it.
TEST(Scenario, APillarIsRefusedOnlyOnTheCircleWithTheRadiiThatClearIt) {
  const double half_span = vehicles::QuadrotorParams{}.half_span_m(), r = 0.2;
  auto world = [&](double x, double y, double radius) {
    return "room: {size: [8, 8, 4]}\nobstacles:\n  - {type: pillar, name: p, position: [" + std::to_string(x) + ", " +
           std::to_string(y) + ", 0], radius: " + std::to_string(r) +
           ", height: 3}\nformation: {vehicles: 4, radius: " + std::to_string(radius) + "}\n";
  };
  EXPECT_EQ(ErrorOf(world(3.5, 3.5, 1.5)), "");  // in a corner, far outside the circle
  EXPECT_EQ(ErrorOf(world(0, 0, 1.5)), "");      // at the centre, well inside it
  const double d = std::hypot(1.2, 1.0);         // on the circle of radius 1.5
  const std::string e = ErrorOf(world(1.2, 1.0, 1.5));
  EXPECT_NE(e.find("formation.radius: radius 1.5 m puts the vehicles inside pillar 'p'"), std::string::npos) << e;
  auto shown = [](double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  };
  EXPECT_NE(e.find("needs at least " + shown(d + r + half_span) + " m, or at most " + shown(d - r - half_span) + " m"),
            std::string::npos)
      << e;
  EXPECT_EQ(ErrorOf(world(1.2, 1.0, d - r - half_span - 0.01)), "");  // inside the pillar's ring, clear of it
  EXPECT_EQ(ErrorOf(world(1.2, 1.0, d + r + half_span + 0.01)), "");  // outside it
}

TEST(Scenario, MissingFileIsAScenarioError) { EXPECT_THROW(LoadScenario("/nonexistent/world.yaml"), ScenarioError); }

// Geometry FCL's distance queries cannot measure is refused
// where it is written. A pillar far larger than the room (FCL's EPA aborted
// the process on the vehicle inside it), a room larger than the queries'
// precision, and formation slots that start the vehicles inside one another
// (EPA failed on the overlapping boxes); the limits themselves are accepted.
TEST(Scenario, GeometryTheCollisionQueriesCannotMeasureIsRefused) {
  const std::string pillar = "obstacles:\n  - {type: pillar, position: [0, 0, 0], radius: 1e5, height: 3}\n";
  std::string e = ErrorOf(pillar + kMinimal);
  EXPECT_EQ(e.rfind("w.yaml:2:", 0), 0u) << e;
  EXPECT_NE(e.find("error: obstacles.0.radius: pillar 'pillar0' of radius 100000 m"), std::string::npos) << e;
  EXPECT_NE(e.find("does not fit inside the 8 x 8 m room"), std::string::npos) << e;
  e = ErrorOf("obstacles:\n  - {type: box, position: [3.6, 0, 0], size: [1, 1, 1]}\n" + std::string(kMinimal));
  EXPECT_NE(e.find("error: obstacles.0.position: box"), std::string::npos) << e;
  // A pillar that touches the walls from inside, and a room of the largest side, are accepted.
  EXPECT_EQ(
      ErrorOf("obstacles:\n  - {type: pillar, position: [3, 0, 0], radius: 1, height: 3}\n" + std::string(kMinimal)),
      "");
  EXPECT_EQ(ErrorOf(kMinimal, {"room.size=[1000, 1000, 4]"}), "");
  e = ErrorOf(kMinimal, {"room.size=[1000.5, 8, 4]"});
  EXPECT_NE(e.find("room.size: every side must be at most 1000 m"), std::string::npos) << e;
  // The formation: 64 slots on a 1.5 m circle are 0.15 m apart, the vehicles 0.74 m across.
  const std::string form = "formation: {vehicles: 4, radius: 1.5}\nvehicles: [{}]\n";
  EXPECT_EQ(ErrorOf(form), "");
  e = ErrorOf(form, {"formation.vehicles=64"});
  EXPECT_NE(e.find("formation.vehicles: 64 vehicles on a 1.5 m circle start inside one another"), std::string::npos)
      << e;
  // The radius it names is enough, and a little less is not.
  const size_t at = e.find("at least ");
  ASSERT_NE(at, std::string::npos) << e;
  const double r = std::stod(e.substr(at + 9));
  EXPECT_GT(r, 1.5);
  const std::string room = "room.size=[" + std::to_string(2 * r + 2) + ", " + std::to_string(2 * r + 2) + ", 4]";
  EXPECT_EQ(ErrorOf(form, {"formation.vehicles=64", "formation.radius=" + std::to_string(r), room}), "");
  EXPECT_NE(ErrorOf(form, {"formation.vehicles=64", "formation.radius=" + std::to_string(0.95 * r), room}), "");
}

}  // namespace
}  // namespace raven::worlds

// The checks of failures, start positions and warnings (worlds/scenario/validate.cpp).
namespace raven::worlds {
namespace {

const char* kOne = "duration: 10\nvehicles:\n  - position: [0, 0, 1]\nfailures:\n";

TEST(ScenarioChecks, AFailureAfterTheEndIsAnErrorUnlessADurationOverrideCutItOff) {
  EXPECT_NE(
      ErrorOf(std::string(kOne) + "  - {rotor: 1, lambda: 0.5, time: 12}\n")
          .find("w.yaml:5:35: error: failures.0.time: the failure at 12 s is after the run's end (duration 10 s)"),
      std::string::npos);
  // At the end exactly, or within: fine.
  EXPECT_EQ(ErrorOf(std::string(kOne) + "  - {rotor: 1, lambda: 0.5, time: 10}\n"), "");
  // A --set of the failure's time past the end is the user's own contradiction: an error.
  EXPECT_NE(ErrorOf(std::string(kOne) + "  - {rotor: 1, lambda: 0.5, time: 5}\n", {"failures.0.time=11"})
                .find("--set failures.0.time: error: failures.0.time: the failure at 11 s is after the run's end"),
            std::string::npos);
  // A --set shortening the run (to look at its start) only warns: the failure will not happen.
  const WorldSpec w =
      ParseScenario(std::string(kOne) + "  - {rotor: 1, lambda: 0.5, time: 5}\n", "w.yaml", {"duration=2"});
  ASSERT_EQ(w.warnings.size(), 1u);
  EXPECT_EQ(w.warnings[0].rfind("w.yaml:5:35: warning: failures.0.time: the failure at 5 s is after the run's end "
                                "(duration 2 s): it will never happen",
                                0),
            0u)
      << w.warnings[0];
}

TEST(ScenarioChecks, AFailureNeedsATimeOrAPhase) {
  EXPECT_NE(ErrorOf(std::string(kOne) + "  - {rotor: 1, lambda: 0.5}\n")
                .find("w.yaml:5:5: error: failures.0: a failure needs its onset: time: T (s), or phase: theta_fail"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(std::string(kOne) + "  - {rotor: 1, lambda: 0.5, time: 0}\n"), "");  // t = 0 said aloud is fine
}

TEST(ScenarioChecks, LossIsWhatLambdaLeavesOut) {
  const WorldSpec a = ParseScenario(std::string(kOne) + "  - {rotor: 1, loss: 0.75, time: 1}\n", "w.yaml");
  ASSERT_EQ(a.failures.size(), 1u);
  EXPECT_DOUBLE_EQ(a.failures[0].lambda, 0.25);
  // Both, agreeing: fine, and lambda is taken as written.
  const WorldSpec b =
      ParseScenario(std::string(kOne) + "  - {rotor: 1, loss: 0.75, lambda: 0.25, time: 1}\n", "w.yaml");
  EXPECT_EQ(b.failures[0].lambda, 0.25);
  // Both, disagreeing: an error at loss.
  EXPECT_NE(ErrorOf(std::string(kOne) + "  - {rotor: 1, loss: 0.5, lambda: 0.25, time: 1}\n")
                .find("failures.0.loss: loss 0.5 and lambda 0.25 disagree"),
            std::string::npos);
  // A --set of one replaces the file's other (raven sweep --loss sets failures.0.lambda).
  const WorldSpec c =
      ParseScenario(std::string(kOne) + "  - {rotor: 1, loss: 0.75, time: 1}\n", "w.yaml", {"failures.0.lambda=0.5"});
  EXPECT_EQ(c.failures[0].lambda, 0.5);
  const WorldSpec d =
      ParseScenario(std::string(kOne) + "  - {rotor: 1, lambda: 0.5, time: 1}\n", "w.yaml", {"failures.0.loss=0.2"});
  EXPECT_DOUBLE_EQ(d.failures[0].lambda, 0.8);
  EXPECT_NE(ErrorOf(std::string(kOne) + "  - {rotor: 1, loss: 1.5, time: 1}\n")
                .find("failures.0.loss: loss must be in [0, 1]"),
            std::string::npos);
  // A loss of 1 is the rotor's complete loss, lambda 0.
  EXPECT_EQ(ParseScenario(std::string(kOne) + "  - {rotor: 1, loss: 1, time: 1}\n", "w.yaml").failures[0].lambda, 0.0);
  EXPECT_NE(ErrorOf(std::string(kOne) + "  - {rotor: 1, loss: -0.1, time: 1}\n").find("failures.0.loss"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kOne) + "  - {rotor: 1, time: 1}\n").find("failures.0: lambda is required"),
            std::string::npos);
}

TEST(ScenarioChecks, ASingleRotorLossBelowOneOverLambdaWarnsThatYawIsNotHeld) {
  // The preset's thrust-to-weight 2.0: lambda 0.4 needs 2.5 to hold the heading.
  const WorldSpec w = ParseScenario(std::string(kOne) + "  - {rotor: 3, lambda: 0.4, time: 1}\n", "w.yaml");
  ASSERT_EQ(w.warnings.size(), 1u);
  const std::string& m = w.warnings[0];
  EXPECT_EQ(m.rfind("w.yaml:5:24: warning: failures.0.lambda: rotor 3 of vehicle 'q1' left with lambda 0.4 (loss 0.6) "
                    "needs thrust_to_weight >= 1/lambda = 2.5 to hold its heading, and the vehicle has 2: it will not "
                    "hold its heading and will spin up (yaw is not held",
                    0),
            0u)
      << m;
  EXPECT_EQ(m.find('\n'), std::string::npos);
  // Written as a loss, the warning names loss.
  const WorldSpec l = ParseScenario(std::string(kOne) + "  - {rotor: 3, loss: 0.6, time: 1}\n", "w.yaml");
  ASSERT_EQ(l.warnings.size(), 1u);
  EXPECT_NE(l.warnings[0].find("warning: failures.0.loss:"), std::string::npos) << l.warnings[0];
  // Enough thrust: 1/0.5 = 2.0 is held exactly by the preset; a stronger vehicle holds 0.4.
  EXPECT_TRUE(ParseScenario(std::string(kOne) + "  - {rotor: 3, lambda: 0.5, time: 1}\n", "w.yaml").warnings.empty());
  EXPECT_TRUE(ParseScenario(std::string(kOne) + "  - {rotor: 3, lambda: 0.4, time: 1}\n", "w.yaml",
                            {"vehicles.0.thrust_to_weight=2.6"})
                  .warnings.empty());
  // Two failures of one rotor multiply: 0.8 x 0.5 = 0.4.
  EXPECT_EQ(
      ParseScenario(std::string(kOne) + "  - {rotor: 3, lambda: 0.8, time: 1}\n  - {rotor: 3, lambda: 0.5, time: 2}\n",
                    "w.yaml")
          .warnings.size(),
      1u);
  // A collective loss leaves the drag torques balanced; without saturation (the linear model) no limit applies.
  EXPECT_TRUE(ParseScenario(std::string(kOne) + "  - {rotor: all, lambda: 0.6, time: 1}\n", "w.yaml").warnings.empty());
  EXPECT_TRUE(ParseScenario(std::string(kOne) + "  - {rotor: 3, lambda: 0.4, time: 1}\n", "w.yaml", {"dynamics=linear"})
                  .warnings.empty());
}

TEST(ScenarioChecks, VehiclesStartInsideTheRoomAndOutsideObstacles) {
  EXPECT_NE(
      ErrorOf("vehicles:\n  - position: [3.9, 0, 1]\n")
          .find("w.yaml:2:15: error: vehicles.0.position: vehicle 'q1' at [3.9, 0, 1], 0.74 m across, does not fit "
                "inside the 8 x 8 x 4 m room"),
      std::string::npos);
  EXPECT_NE(ErrorOf("vehicles:\n  - position: [0, -3.7, 1]\n").find("vehicles.0.position"), std::string::npos);
  EXPECT_NE(ErrorOf("vehicles:\n  - position: [0, 0, 4.5]\n").find("starts above the room's ceiling (4 m, room.size)"),
            std::string::npos);
  EXPECT_NE(ErrorOf("vehicles:\n  - position: [0, 0, -0.5]\n").find("starts below the floor"), std::string::npos);
  EXPECT_NE(ErrorOf("room: {size: [4, 4, 2]}\nvehicles:\n  - position: [0, 0, 1]\n  - position: [1.7, 0, 1]\n")
                .find("vehicles.1.position: vehicle 'q2' at [1.7, 0, 1]"),
            std::string::npos);
  const std::string pillar = "obstacles:\n  - {type: pillar, name: p1, position: [1, 0, 0], radius: 0.15, height: 3}\n";
  EXPECT_NE(ErrorOf(pillar + "vehicles:\n  - position: [1.3, 0, 1]\n")
                .find("vehicles.0.position: vehicle 'q1' at [1.3, 0, 1] starts inside pillar 'p1'"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(pillar + "vehicles:\n  - position: [1.6, 0, 1]\n"), "");    // beside it
  EXPECT_EQ(ErrorOf(pillar + "vehicles:\n  - position: [1.3, 0, 3.5]\n"), "");  // above it
  EXPECT_NE(ErrorOf("obstacles:\n  - {type: box, name: crate, position: [2, 2, 0.5], size: [1, 1, 1]}\n"
                    "vehicles:\n  - position: [2, 1.2, 0.6]\n")
                .find("starts inside box 'crate'"),
            std::string::npos);
  // A formation's slots: its radius is named.
  EXPECT_NE(
      ErrorOf("formation: {vehicles: 3, radius: 3.8, height: 1}\nvehicles:\n  - {params: draganflyer}\n")
          .find("error: formation.radius: vehicle 'q1' at [3.8, 0, 1], 0.74 m across, does not fit inside the 8 x 8 x "
                "4 m room centred on the origin (room.size): its slot is 3.8 m from the centre"),
      std::string::npos);
  EXPECT_EQ(ErrorOf("formation: {vehicles: 3, radius: 3.5, height: 1}\nvehicles:\n  - {params: draganflyer}\n"), "");
}

// The world's largest step in a vehicle's commanded horizontal velocity,
// which the gain rule's velocity case flies: a square tour of linear ramps
// starts at |d| / ramp, turns each corner by |v_next - v_prev|, and stops.
TEST(Scenario, TheCommandsVelocityStepIsTheLargestJumpOfTheRamps) {
  const char* tour =
      "duration: 20\n"
      "vehicles:\n"
      "  - position: [1, 0, 1]\n"
      "    controller:\n"
      "      type: mrac\n"
      "      commands:\n"
      "        - {time: 2, position: [0, 1, 1], ramp: 2}\n"
      "        - {time: 4, position: [-1, 0, 1], ramp: 2}\n"
      "        - {time: 8, position: [-1, 0.5, 1], ramp: 1}\n";
  const WorldSpec w = ParseScenario(tour, "tour.yaml");
  // Legs: (-0.5, 0.5) m/s from 2 s, (-0.5, -0.5) from 4 s, stop at 6 s,
  // (0, 0.5) from 8 s to 9 s. The corner at 4 s changes vy by 1 m/s.
  EXPECT_NEAR(CommandVelocityStep(w, 0), 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(w.vehicles[0].controller.inner.v_max, -1.0);  // auto
  // Steps without ramps move the position, not the velocity (r_max's case).
  const WorldSpec steps = ParseScenario(
      "vehicles:\n  - position: [0, 0, 1]\n    controller:\n      commands:\n        - {time: 1, position: [1, 0, "
      "1]}\n",
      "steps.yaml");
  EXPECT_DOUBLE_EQ(CommandVelocityStep(steps, 0), 0.0);
  // A formation's slots move at omega r, which (6.15)'s g switches on and
  // off; with the bias's rate fed forward (the default) f's motion adds up
  // to r times its rate bound (by default 2 |omega|): 0.6 + 1.2 m/s.
  const std::string form =
      "formation: {type: circle, vehicles: 3, radius: 2, omega: -0.3}\nvehicles:\n  - controller: {type: mrac}\n";
  const WorldSpec f = ParseScenario(form, "f.yaml");
  for (size_t i = 0; i < f.vehicles.size(); ++i) EXPECT_NEAR(CommandVelocityStep(f, i), 1.8, 1e-12);
  const WorldSpec f0 = ParseScenario(form, "f.yaml", {"formation.bias_velocity=false"});
  for (size_t i = 0; i < f0.vehicles.size(); ++i) EXPECT_NEAR(CommandVelocityStep(f0, i), 0.6, 1e-12);
  // A tighter bound counts as itself; a looser one up to 2 |omega|.
  EXPECT_NEAR(CommandVelocityStep(ParseScenario(form, "f.yaml", {"formation.bias_rate=0.1"}), 0), 0.8, 1e-12);
  EXPECT_NEAR(CommandVelocityStep(ParseScenario(form, "f.yaml", {"formation.bias_rate=1e9"}), 0), 1.8, 1e-12);
  // Set by hand, and `auto`; out of range named.
  EXPECT_DOUBLE_EQ(
      ParseScenario(kMinimal, "w.yaml", {"vehicles.0.controller.v_max=0.4"}).vehicles[0].controller.inner.v_max, 0.4);
  EXPECT_DOUBLE_EQ(
      ParseScenario(kMinimal, "w.yaml", {"vehicles.0.controller.v_max=auto"}).vehicles[0].controller.inner.v_max, -1.0);
  EXPECT_NE(ErrorOf(kMinimal, {"vehicles.0.controller.v_max=-2"}).find("v_max"), std::string::npos);
}

}  // namespace
}  // namespace raven::worlds
