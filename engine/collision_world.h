// Proximity queries over FCL: collision, signed distance, and each object's
// minimum distance to every other object through a broadphase manager.
//
// Objects are registered once and then moved with set_pose() to follow the
// physics world's bodies. Distances are signed: negative means penetration
// depth. FCL types stay in the implementation.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "engine/shapes.h"

namespace raven::engine {

// Result of a minimum-distance query for one object.
struct NearestResult {
  double distance_m = 0.0;  // signed minimum distance to any other object [m]
  int other = -1;           // id of the nearest object, -1 if there is none
};

class CollisionWorld {
 public:
  CollisionWorld();
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  // Registers a shape at pose X_WS; returns its id (0, 1, 2, ...).
  int add(const std::string& name, const ShapeSpec& shape,
          const Eigen::Isometry3d& X_WS = Eigen::Isometry3d::Identity());
  int size() const;
  const std::string& name(int id) const;

  void set_pose(int id, const Eigen::Isometry3d& X_WS);

  bool collide(int a, int b) const;
  // Signed distance between two objects [m] (negative: penetration depth).
  double distance(int a, int b) const;
  // A lower bound of distance(a, b) when it is positive (a separating-axis
  // gap: the largest, over the centre line, each box's face normals and each
  // cylinder's axis and radial direction, of the gap between the shapes'
  // projections), in closed form and far cheaper than distance(); zero or
  // negative says nothing. Exact arithmetic would make it at most the true
  // distance; it differs from distance() by rounding and FCL's tolerance
  // (1e-6), which a caller pruning on it allows for. Two planes: -infinity.
  double separation_bound(int a, int b) const;
  // Minimum signed distance from `id` to every other registered object,
  // found through the broadphase tree (objects in `ignore` are skipped).
  NearestResult nearest(int id, const std::vector<int>& ignore = {}) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace raven::engine
