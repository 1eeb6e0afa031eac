// Cameras: where the picture is taken from, as explicit view and projection
// matrices so that tests (and overlays) can project world points to pixels
// exactly as the renderer does.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>

#include "render/scene.h"

namespace raven::render {

struct Camera {
  Eigen::Vector3d eye_W{0.0, -6.0, 4.0};    // [m]
  Eigen::Vector3d target_W{0.0, 0.0, 1.0};  // [m]
  Eigen::Vector3d up_W{0.0, 0.0, 1.0};
  bool orthographic = false;
  double fov_y_deg = 50.0;      // perspective: vertical field of view [deg]
  double ortho_half_h_m = 4.5;  // orthographic: half the visible height [m]
  double near_m = 0.05, far_m = 100.0;

  Eigen::Matrix4d view() const;
  Eigen::Matrix4d projection(double aspect) const;
};

// Top-down orthographic view of the whole room (figs. 3-5, 6-9): +x right, +y up.
Camera BirdseyeCamera(const Scene& scene, double aspect);
// The room seen from high in one corner.
Camera PerspectiveCamera(const Scene& scene);
// Behind and above a vehicle at p_W, looking at it; kept inside the room.
Camera FollowCamera(const Scene& scene, const Eigen::Vector3d& p_W);

// Camera names: "birdseye", "perspective", "follow:NAME".
// Empty string if `name` is valid for the scene, else why not.
std::string ValidateCameraName(const Scene& scene, const std::string& name);
// The camera for a name at this moment (follow cameras track their vehicle).
Camera CameraByName(const Scene& scene, const FrameState& state, const std::string& name, double aspect);

// Pixel (x right, y down from the top-left corner) of a world point on a
// width x height image, or nothing if it is behind the camera.
std::optional<Eigen::Vector2d> ProjectToPixel(const Camera& cam, const Eigen::Vector3d& p_W, int width, int height);

}  // namespace raven::render
