// The scenario parser's stages, one function per section of the file, in
// the order Parse (parse.cpp) calls them: that order is the order in which
// errors are found. Internal: included by worlds/scenario/*.cpp and tests only.
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "worlds/scenario/internal/field.h"
#include "worlds/scenario/scenario.h"

namespace raven::worlds::scenario_internal {

// overrides.cpp: --set key=value.
// Refuses an override with a control character before it is read.
void RefuseControlCharacters(const std::vector<std::string>& overrides);
// Replaces (or adds) the node at a dotted path and records the path in `src`.
void ApplyOverride(YAML::Node& root, const std::string& kv, Source& src);

// parse_world.cpp: the world around the vehicles.
// name, camera, dt, duration, seed, gravity, delay, design_delay.
void ParseTopLevel(const Field& root, WorldSpec& w);
void ParseRoom(const Field& room, RoomSpec& r);
void ParseRates(const Field& rates, double dt_s, RatesSpec& r);
void ParseNoise(const Field& noise, vehicles::SensorNoise& n);
void ParseCrash(const Field& crash, CrashSpec& c);
void ParseObstacles(const Field& obstacles, std::vector<ObstacleSpec>& out);

// parse_vehicles.cpp: the vehicles list, each with its controller, commands
// and tuning; sets listed_vehicles.
void ParseVehicles(const Field& root, WorldSpec& w);

// parse_mission.cpp: what the vehicles do and what happens to them.
// formation, before the vehicles (their slots need it).
void ParseFormation(const Field& form, WorldSpec& w);
// After the vehicles: fills the formation's slots and puts every vehicle on its slot.
void PlaceOnFormationSlots(const Field& root, WorldSpec& w);
void ParseFailures(const Field& failures, WorldSpec& w);
void ParseInject(const Field& inject, WorldSpec& w);
void ParsePropwash(const Field& pw, bool formation_enabled, vehicles::PropwashConfig& p);
void ParseCollisions(const Field& col, CollisionSpec& c);
void ParseOutputs(const Field& out, OutputsSpec& o);

// validate.cpp: checks of one section against another.
// The formation's circle clears every pillar and fits under the ceiling.
void CheckFormationFits(const Field& form, const WorldSpec& w);
// A vehicle's name is neither another vehicle's nor an obstacle's.
void CheckVehicleName(const Field& v, const VehicleSpec& s, const WorldSpec& w);
// A formation lists one vehicle (the prototype) or one per slot.
void CheckFormationVehicleCount(const Field& root, const WorldSpec& w);
// A camera that follows a vehicle names one (formation vehicles included).
void CheckCameraTarget(const Field& camera, const WorldSpec& w);
// The vehicle a failure or an injection names, by index or by name.
int FindVehicle(const Field& f, const WorldSpec& w);

}  // namespace raven::worlds::scenario_internal
