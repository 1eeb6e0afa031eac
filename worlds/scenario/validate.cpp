// Checks of one section against another: names that must be unique across
// vehicles and obstacles, a formation that fits the room and its pillars,
// and references to vehicles by index or name.
#include <cmath>

#include "worlds/scenario/internal/sections.h"

namespace raven::worlds::scenario_internal {

void CheckFormationFits(const Field& form, const WorldSpec& w) {
  const formation::CircleConfig& c = w.formation.circle;
  for (const auto& o : w.obstacles) {
    const double clearance = c.radius_m - std::hypot(o.position_m.x(), o.position_m.y()) - o.radius_m -
                             vehicles::QuadrotorParams{}.half_span_m();
    if (o.type == "pillar" && clearance < 0)
      form["radius"].fail("radius " + Num(c.radius_m) + " m puts the vehicles inside pillar '" + o.name +
                          "' (needs at least " + Num(c.radius_m - clearance) + " m)");
  }
  if (c.height_m > w.room.size_m.z()) form["height"].fail("above the room's height");
}

void CheckVehicleName(const Field& v, const VehicleSpec& s, const WorldSpec& w) {
  for (const auto& other : w.vehicles)
    if (other.name == s.name) v["name"].fail("duplicate vehicle name '" + s.name + "'");
  for (const auto& o : w.obstacles)
    if (o.name == s.name) v["name"].fail("vehicle name '" + s.name + "' is already an obstacle's name");
}

void CheckFormationVehicleCount(const Field& root, const WorldSpec& w) {
  const int n = w.formation.circle.N;
  if (root["vehicles"].present() && w.vehicles.size() != 1 && static_cast<int>(w.vehicles.size()) != n)
    root["formation"]["vehicles"].fail("the formation has " + std::to_string(n) + " slots but the scenario lists " +
                                       std::to_string(w.vehicles.size()) + " vehicles (list one, as the prototype, or " +
                                       std::to_string(n) + ")");
}

void CheckCameraTarget(const Field& camera, const WorldSpec& w) {
  if (w.camera.rfind("follow:", 0) != 0) return;
  const std::string who = w.camera.substr(7);
  bool found = false;
  for (const auto& v : w.vehicles) found = found || v.name == who;
  if (!found) camera.fail("no vehicle '" + who + "' to follow");
}

int FindVehicle(const Field& f, const WorldSpec& w) {
  int index = -1;
  const std::string vname = f.string("0");
  for (size_t k = 0; k < w.vehicles.size(); ++k)
    if (w.vehicles[k].name == vname || std::to_string(k) == vname) index = static_cast<int>(k);
  if (index < 0)
    f.fail("no vehicle '" + vname + "' (give an index 0.." + std::to_string(w.vehicles.size() - 1) + " or a name)");
  return index;
}

}  // namespace raven::worlds::scenario_internal
