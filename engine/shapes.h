// Collision shapes shared by the physics world (Bullet) and the collision
// world (FCL). One description, two back ends, so the two never disagree.
#pragma once

#include <Eigen/Core>

namespace raven::engine {

enum class ShapeType { kBox, kCylinder, kSphere, kPlane };

// A shape in its own frame. Conventions (SI units):
//  - box: full side lengths `size_m` (x, y, z), centred on the origin;
//  - cylinder: `radius_m` and `height_m`, axis along local z, centred;
//  - sphere: `radius_m`;
//  - plane: the solid half-space {p : normal . p <= offset_m}, in world frame.
struct ShapeSpec {
  ShapeType type = ShapeType::kBox;
  Eigen::Vector3d size_m = Eigen::Vector3d::Constant(0.1);  // box full sides [m]
  double radius_m = 0.1;                                    // cylinder/sphere [m]
  double height_m = 0.1;                                    // cylinder [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();        // plane unit normal
  double offset_m = 0.0;                                    // plane offset [m]

  static ShapeSpec Box(const Eigen::Vector3d& size_m);
  static ShapeSpec Cylinder(double radius_m, double height_m);
  static ShapeSpec Sphere(double radius_m);
  static ShapeSpec Plane(const Eigen::Vector3d& normal, double offset_m);
};

}  // namespace raven::engine
