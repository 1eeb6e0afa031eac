#include "render/camera.h"

#include <algorithm>
#include <cmath>

namespace raven::render {

Eigen::Matrix4d Camera::view() const {
  // gluLookAt.
  const Eigen::Vector3d f = (target_W - eye_W).normalized();
  Eigen::Vector3d up = up_W.normalized();
  if (std::abs(f.dot(up)) > 0.999) up = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d s = f.cross(up).normalized();
  const Eigen::Vector3d u = s.cross(f);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye_W);
  m(1, 3) = -u.dot(eye_W);
  m(2, 3) = f.dot(eye_W);
  return m;
}

Eigen::Matrix4d Camera::projection(double aspect) const {
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  const double n = near_m, f = far_m;
  if (orthographic) {
    const double t = ortho_half_h_m, r = t * aspect;
    p(0, 0) = 1.0 / r;
    p(1, 1) = 1.0 / t;
    p(2, 2) = -2.0 / (f - n);
    p(2, 3) = -(f + n) / (f - n);
    p(3, 3) = 1.0;
  } else {
    const double c = 1.0 / std::tan(0.5 * fov_y_deg * M_PI / 180.0);
    p(0, 0) = c / aspect;
    p(1, 1) = c;
    p(2, 2) = (f + n) / (n - f);
    p(2, 3) = 2.0 * f * n / (n - f);
    p(3, 2) = -1.0;
  }
  return p;
}

Camera BirdseyeCamera(const Scene& scene, double aspect) {
  Camera c;
  c.orthographic = true;
  const double h = scene.room_m.z();
  c.target_W = Eigen::Vector3d(0, 0, 0);
  c.eye_W = Eigen::Vector3d(0, 0, h + 10.0);
  c.up_W = Eigen::Vector3d::UnitY();
  const double margin = 1.06;
  c.ortho_half_h_m = margin * 0.5 * std::max(scene.room_m.y(), scene.room_m.x() / aspect);
  c.near_m = 1.0;
  c.far_m = h + 20.0;
  return c;
}

Camera PerspectiveCamera(const Scene& scene) {
  Camera c;
  const Eigen::Vector3d r = scene.room_m;
  // Just inside the (-x, -y) corner, near the ceiling, looking at the middle.
  c.eye_W = Eigen::Vector3d(-0.45 * r.x(), -0.45 * r.y(), 0.85 * r.z());
  c.target_W = Eigen::Vector3d(0.05 * r.x(), 0.05 * r.y(), 0.1 * r.z());
  c.fov_y_deg = 48.0;
  return c;
}

Camera FollowCamera(const Scene& scene, const Eigen::Vector3d& p_W) {
  Camera c;
  const Eigen::Vector3d r = scene.room_m;
  // From the side away from the room's centre, so the room (and what is in
  // its middle) is the backdrop instead of an obstruction.
  Eigen::Vector2d out = p_W.head<2>();
  if (out.norm() < 0.3) out = Eigen::Vector2d(-1.0, -1.0);
  out.normalize();
  Eigen::Vector3d eye = p_W + Eigen::Vector3d(1.8 * out.x(), 1.8 * out.y(), 1.0);
  eye.x() = std::clamp(eye.x(), -0.48 * r.x(), 0.48 * r.x());
  eye.y() = std::clamp(eye.y(), -0.48 * r.y(), 0.48 * r.y());
  eye.z() = std::clamp(eye.z(), 0.3, 0.97 * r.z());
  c.eye_W = eye;
  c.target_W = p_W;
  c.fov_y_deg = 60.0;
  c.near_m = 0.02;
  return c;
}

static int VehicleIndex(const Scene& scene, const std::string& name) {
  for (size_t i = 0; i < scene.vehicles.size(); ++i)
    if (scene.vehicles[i].name == name) return static_cast<int>(i);
  return -1;
}

std::string ValidateCameraName(const Scene& scene, const std::string& name) {
  if (name == "birdseye" || name == "perspective") return "";
  if (name.rfind("follow:", 0) == 0) {
    const std::string v = name.substr(7);
    if (VehicleIndex(scene, v) >= 0) return "";
    std::string names;
    for (const auto& g : scene.vehicles) names += (names.empty() ? "" : ", ") + g.name;
    return "no vehicle named '" + v + "' to follow (vehicles: " + names + ")";
  }
  return "unknown camera '" + name + "' (birdseye, perspective, follow:NAME)";
}

Camera CameraByName(const Scene& scene, const FrameState& state, const std::string& name, double aspect) {
  if (name == "perspective") return PerspectiveCamera(scene);
  if (name.rfind("follow:", 0) == 0) {
    const int i = VehicleIndex(scene, name.substr(7));
    if (i >= 0 && i < static_cast<int>(state.vehicles.size())) return FollowCamera(scene, state.vehicles[i].p_W);
  }
  return BirdseyeCamera(scene, aspect);
}

std::optional<Eigen::Vector2d> ProjectToPixel(const Camera& cam, const Eigen::Vector3d& p_W, int width, int height) {
  const Eigen::Vector4d clip = cam.projection(static_cast<double>(width) / height) * cam.view() * p_W.homogeneous();
  if (clip.w() <= 0.0) return std::nullopt;
  const Eigen::Vector3d ndc = clip.head<3>() / clip.w();
  return Eigen::Vector2d((ndc.x() + 1.0) * 0.5 * width, (1.0 - ndc.y()) * 0.5 * height);
}

}  // namespace raven::render
