#include "engine/shapes.h"

namespace raven::engine {

ShapeSpec ShapeSpec::Box(const Eigen::Vector3d& size_m) {
  ShapeSpec s;
  s.type = ShapeType::kBox;
  s.size_m = size_m;
  return s;
}
ShapeSpec ShapeSpec::Cylinder(double radius_m, double height_m) {
  ShapeSpec s;
  s.type = ShapeType::kCylinder;
  s.radius_m = radius_m;
  s.height_m = height_m;
  return s;
}
ShapeSpec ShapeSpec::Sphere(double radius_m) {
  ShapeSpec s;
  s.type = ShapeType::kSphere;
  s.radius_m = radius_m;
  return s;
}
ShapeSpec ShapeSpec::Plane(const Eigen::Vector3d& normal, double offset_m) {
  ShapeSpec s;
  s.type = ShapeType::kPlane;
  s.normal = normal.normalized();
  s.offset_m = offset_m;
  return s;
}

}  // namespace raven::engine
