// Checks of one section against another: names that must be unique across
// vehicles and obstacles, a formation that fits the room and its pillars,
// and references to vehicles by index or name.
#include <cctype>
#include <cstdio>
#include <cmath>

#include "worlds/scenario/internal/sections.h"

namespace raven::worlds::scenario_internal {

void CheckFormationFits(const Field& form, const WorldSpec& w) {
  const formation::CircleConfig& c = w.formation.circle;
  for (const auto& o : w.obstacles) {
    if (o.type != "pillar") continue;
    // The circle (about the origin) misses the pillar, grown by a vehicle's
    // half span, if it passes outside it (radius >= far) or, for a pillar
    // away from the centre, inside it (radius <= near): the pillar may be
    // anywhere, in a room's corner as at the centre.
    const double d = std::hypot(o.position_m.x(), o.position_m.y());
    const double reach = o.radius_m + vehicles::QuadrotorParams{}.half_span_m();
    const double near = d - reach, far = d + reach;
    if (c.radius_m < far && c.radius_m > near)
      form["radius"].fail("radius " + Num(c.radius_m) + " m puts the vehicles inside pillar '" + o.name +
                          "' (needs at least " + Num(far) + " m" + (near > 0 ? ", or at most " + Num(near) + " m" : "") +
                          ")");
  }
  if (c.height_m > w.room.size_m.z()) form["height"].fail("above the room's height");
}

// A name that heads time-series columns (NAME.x) and names files: a letter,
// then letters, digits, '_' or '-', at most 32 characters. Returns what is
// wrong with it ("" if nothing), the name shown with control characters as
// \xNN so that the error stays one line.
std::string BadName(const std::string& name) {
  std::string shown;
  for (char c : name) {
    char b[8];
    std::snprintf(b, sizeof b, "\\x%02x", static_cast<unsigned char>(c));
    shown += static_cast<unsigned char>(c) < 0x20 || c == 0x7f ? std::string(b) : std::string(1, c);
  }
  const std::string head = "'" + shown + "' ";
  if (name.empty()) return "'' is empty";
  if (name.size() > 32) return head + "is longer than 32 characters";
  if (!std::isalpha(static_cast<unsigned char>(name[0]))) return head + "must start with a letter";
  for (char c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-')
      return head + "may hold only letters, digits, '_' and '-' (it heads CSV columns and names files)";
  if (name == "formation") return head + "is taken by the formation's columns (formation.g)";
  return "";
}

void CheckVehicleName(const Field& v, const VehicleSpec& s, const WorldSpec& w) {
  if (const std::string bad = BadName(s.name); !bad.empty()) v["name"].fail("vehicle name " + bad);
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

// A vehicle by name or by index from 0. A name starts with a letter
// (BadName), so a number ("1" quoted or not) is always an index: no name
// can be taken for one (README, "A vehicle is referred to").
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
