// Plain data the renderer draws: the static scene (room, obstacles, vehicle
// geometry) and one moment's state (poses, rotor effectiveness, trails,
// commands, overlay text). Filled by the caller from the simulation; the
// renderer never sees, let alone changes, the simulation itself.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace raven::render {

using Rgb = Eigen::Vector3f;  // linear 0..1 colour

struct ObstacleGeom {
  enum class Type { kPillar, kBox } type = Type::kPillar;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();     // pillar: base centre; box: centre [m]
  double radius_m = 0.15;                                   // pillar [m]
  double height_m = 3.0;                                    // pillar [m]
  Eigen::Vector3d size_m = Eigen::Vector3d::Constant(0.5);  // box full sides [m]
};

struct VehicleGeom {
  std::string name;
  double arm_m = 0.23;           // centre to rotor hub [m]
  double rotor_radius_m = 0.14;  // [m]
  double body_height_m = 0.08;   // [m]
  Rgb colour{0.2f, 0.5f, 1.0f};  // tells this vehicle apart
  // Rotor hubs in the body frame [m]; "+" layout by default (1 +x, 2 +y, 3 -x, 4 -y).
  std::array<Eigen::Vector3d, 4> hubs_B{};
};

// What does not change during a run.
struct Scene {
  std::string title;                      // scenario name, shown in the overlay
  Eigen::Vector3d room_m{8.0, 8.0, 4.0};  // x, y extent centred on the origin; height [m]
  bool walls = true;
  std::vector<ObstacleGeom> obstacles;
  std::vector<VehicleGeom> vehicles;
};

struct VehicleFrame {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // [m]
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector4d lambda = Eigen::Vector4d::Ones();     // per rotor effectiveness, < 1 is drawn red
  Eigen::Vector3d command_W = Eigen::Vector3d::Zero();  // commanded waypoint [m]
  bool show_command = true;
  bool crashed = false;
  bool down = false;  // crashed, or resting on the floor after losing altitude (worlds/sim/crashes.cpp)
  std::vector<Eigen::Vector3d> trail_W;  // oldest first [m]; fades toward the oldest
};

// A collision or crash, drawn where it happened (a ring and a cross) for a
// while after it.
struct ContactMark {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // the contact point [m]
  float strength = 1.0f;                          // 1 at the contact, fading toward 0
};

// One moment.
struct FrameState {
  double t_s = 0.0;
  std::vector<VehicleFrame> vehicles;  // parallel to Scene::vehicles
  std::vector<ContactMark> contacts;   // recent collisions and crashes
  std::vector<std::string> overlay;    // extra text lines (events etc.), top-left under the title
};

// Colours of the scene (vehicles get theirs from VehiclePalette).
struct Palette {
  Rgb background{0.10f, 0.11f, 0.13f};
  Rgb floor{0.30f, 0.33f, 0.37f};
  Rgb grid{0.42f, 0.46f, 0.51f};
  Rgb wall{0.55f, 0.58f, 0.62f};
  Rgb pillar{0.86f, 0.74f, 0.50f};  // sand
  Rgb box{0.70f, 0.62f, 0.48f};
  Rgb failed_rotor{0.95f, 0.08f, 0.06f};
  Rgb contact{1.00f, 0.10f, 0.08f};  // collision and crash marks
  Rgb alert{1.00f, 0.42f, 0.36f};    // text of a vehicle that is down
  Rgb shadow{0.0f, 0.0f, 0.0f};      // drop shadows on the floor (translucent)
  Rgb text{0.95f, 0.95f, 0.95f};
};

// Distinct colours for vehicle i (none of them red: red means a failed rotor).
Rgb VehiclePalette(int i);
// The same colour as "#rrggbb", for the plots: q2 is the same green in the
// plots as in the mission video.
std::string VehiclePaletteHex(int i);

// "+" layout hubs for an arm length [m].
std::array<Eigen::Vector3d, 4> PlusHubs(double arm_m);

}  // namespace raven::render
