#include "engine/collision_world.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/halfspace.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

namespace raven::engine {
namespace {

std::shared_ptr<fcl::CollisionGeometryd> MakeGeometry(const ShapeSpec& s) {
  switch (s.type) {
    case ShapeType::kBox:
      return std::make_shared<fcl::Boxd>(s.size_m);  // FCL: full side lengths
    case ShapeType::kCylinder:
      return std::make_shared<fcl::Cylinderd>(s.radius_m, s.height_m);  // along local z
    case ShapeType::kSphere:
      return std::make_shared<fcl::Sphered>(s.radius_m);
    case ShapeType::kPlane:
      return std::make_shared<fcl::Halfspaced>(s.normal, s.offset_m);
  }
  throw std::logic_error("unknown shape type");
}

fcl::DistanceRequestd SignedRequest() {
  fcl::DistanceRequestd req;
  req.enable_signed_distance = true;
  req.enable_nearest_points = false;
  // FCL's default GJK tolerance (1e-6) stays: a tighter one trips an
  // assertion in libccd's EPA for penetrating spheres (seen here).
  req.gjk_solver_type = fcl::GJKSolverType::GST_LIBCCD;
  return req;
}

// Lowest point of a convex shape along direction n: min over the shape of
// n . p. Used for distances to half-spaces in closed form, because FCL 0.7's
// GJK path for Halfspace dereferences a null support function (seen here).
double MinAlong(const ShapeSpec& s, const Eigen::Isometry3d& X, const Eigen::Vector3d& n) {
  const Eigen::Vector3d c = X.translation();
  const Eigen::Vector3d n_S = X.linear().transpose() * n;  // n in the shape frame
  switch (s.type) {
    case ShapeType::kBox:
      return n.dot(c) - 0.5 * (s.size_m.cwiseProduct(n_S.cwiseAbs())).sum();
    case ShapeType::kSphere:
      return n.dot(c) - s.radius_m;
    case ShapeType::kCylinder: {
      const double axial = std::abs(n_S.z()) * 0.5 * s.height_m;
      const double radial = std::hypot(n_S.x(), n_S.y()) * s.radius_m;
      return n.dot(c) - axial - radial;
    }
    case ShapeType::kPlane:
      break;
  }
  throw std::logic_error("no lowest point of a plane");
}

}  // namespace

struct CollisionWorld::Impl {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;
  std::vector<std::string> names;
  std::vector<ShapeSpec> shapes;
  std::vector<Eigen::Isometry3d> poses;
  mutable fcl::DynamicAABBTreeCollisionManagerd manager;
  mutable bool dirty = true;

  fcl::CollisionObjectd* obj(int id) const {
    if (id < 0 || id >= static_cast<int>(objects.size()))
      throw std::out_of_range("invalid collision object id " + std::to_string(id));
    return objects[id].get();
  }
  bool is_plane(int id) const { return shapes[id].type == ShapeType::kPlane; }
  // Signed distance from a non-plane object to a half-space.
  double plane_distance(int plane, int other) const {
    const ShapeSpec& p = shapes[plane];
    // The solid is {n . x <= offset}; a point's clearance is n . x - offset.
    return MinAlong(shapes[other], poses[other], p.normal) - p.offset_m;
  }
  void refresh() const {
    if (dirty) {
      manager.update();
      dirty = false;
    }
  }
};

CollisionWorld::CollisionWorld() : impl_(std::make_unique<Impl>()) {}
CollisionWorld::~CollisionWorld() = default;

int CollisionWorld::add(const std::string& name, const ShapeSpec& shape, const Eigen::Isometry3d& X_WS) {
  auto o = std::make_unique<fcl::CollisionObjectd>(MakeGeometry(shape));
  o->setTransform(fcl::Transform3d(X_WS.matrix()));
  o->computeAABB();
  const int id = static_cast<int>(impl_->objects.size());
  o->setUserData(reinterpret_cast<void*>(static_cast<intptr_t>(id)));
  // Half-spaces are answered in closed form and stay out of the tree.
  if (shape.type != ShapeType::kPlane) impl_->manager.registerObject(o.get());
  impl_->objects.push_back(std::move(o));
  impl_->names.push_back(name);
  impl_->shapes.push_back(shape);
  impl_->poses.push_back(X_WS);
  impl_->dirty = true;
  return id;
}

int CollisionWorld::size() const { return static_cast<int>(impl_->objects.size()); }
const std::string& CollisionWorld::name(int id) const {
  impl_->obj(id);
  return impl_->names[id];
}

void CollisionWorld::set_pose(int id, const Eigen::Isometry3d& X_WS) {
  fcl::CollisionObjectd* o = impl_->obj(id);
  o->setTransform(fcl::Transform3d(X_WS.matrix()));
  o->computeAABB();  // before the manager's update()
  impl_->poses[id] = X_WS;
  impl_->dirty = true;
}

bool CollisionWorld::collide(int a, int b) const {
  impl_->obj(a);
  impl_->obj(b);
  if (impl_->is_plane(a) || impl_->is_plane(b)) return distance(a, b) <= 0.0;
  fcl::CollisionRequestd req;
  fcl::CollisionResultd res;
  return fcl::collide(impl_->obj(a), impl_->obj(b), req, res) > 0;
}

double CollisionWorld::distance(int a, int b) const {
  const fcl::CollisionObjectd* oa = impl_->obj(a);
  const fcl::CollisionObjectd* ob = impl_->obj(b);
  if (impl_->is_plane(a) && impl_->is_plane(b)) throw std::invalid_argument("distance between two planes is undefined");
  if (impl_->is_plane(a)) return impl_->plane_distance(a, b);
  if (impl_->is_plane(b)) return impl_->plane_distance(b, a);
  fcl::DistanceResultd res;
  fcl::distance(oa, ob, SignedRequest(), res);
  return res.min_distance;
}

namespace {

// Half the width of convex shape s's projection on the unit direction n
// (pose X): max over s of n . (x - centre). A box's own face normal k may be
// given as face = k, whose half-width is its half side.
double Extent(const ShapeSpec& s, const Eigen::Isometry3d& X, const Eigen::Vector3d& n, int face = -1) {
  if (s.type == ShapeType::kBox && face >= 0) return 0.5 * s.size_m[face];
  const Eigen::Vector3d n_S = X.linear().transpose() * n;  // n in the shape frame
  switch (s.type) {
    case ShapeType::kBox:
      return 0.5 * (s.size_m.cwiseProduct(n_S.cwiseAbs())).sum();
    case ShapeType::kSphere:
      return s.radius_m;
    case ShapeType::kCylinder:
      return std::abs(n_S.z()) * 0.5 * s.height_m + std::hypot(n_S.x(), n_S.y()) * s.radius_m;
    case ShapeType::kPlane:
      break;
  }
  throw std::logic_error("no extent of a plane");
}

}  // namespace

// The gap of two convex shapes along a unit direction n is |n . D| (D: from
// centre to centre) less both half-widths; the shapes are at least that far
// apart. Tried: the centre line (exact for spheres, and for boxes whose
// nearest features face each other along it), each box's face normals
// (exact for faces side by side), a cylinder's axis and the direction from
// its axis to the other centre (a box beside a pillar).
double CollisionWorld::separation_bound(int a, int b) const {
  impl_->obj(a);
  impl_->obj(b);
  if (impl_->is_plane(a) && impl_->is_plane(b)) return -INFINITY;
  if (impl_->is_plane(a)) return impl_->plane_distance(a, b);  // exact, as distance() computes it
  if (impl_->is_plane(b)) return impl_->plane_distance(b, a);
  const ShapeSpec* sh[2] = {&impl_->shapes[a], &impl_->shapes[b]};
  const Eigen::Isometry3d* X[2] = {&impl_->poses[a], &impl_->poses[b]};
  const Eigen::Vector3d D = X[1]->translation() - X[0]->translation();
  double best = -INFINITY;
  auto gap = [&](const Eigen::Vector3d& n, int owner, int face) {
    const double ea = Extent(*sh[0], *X[0], n, owner == 0 ? face : -1);
    const double eb = Extent(*sh[1], *X[1], n, owner == 1 ? face : -1);
    best = std::max(best, std::abs(n.dot(D)) - ea - eb);
  };
  const double len = D.norm();
  if (len > 0.0) gap(D / len, -1, -1);
  for (int o = 0; o < 2; ++o) {
    const Eigen::Matrix3d R = X[o]->linear();
    if (sh[o]->type == ShapeType::kBox) {
      for (int k = 0; k < 3; ++k) gap(Eigen::Vector3d(R.col(k)), o, k);
    } else if (sh[o]->type == ShapeType::kCylinder) {
      const Eigen::Vector3d w = R.col(2);
      gap(w, -1, -1);
      const Eigen::Vector3d d = X[1 - o]->translation() - X[o]->translation();
      const Eigen::Vector3d radial = d - d.dot(w) * w;
      const double r = radial.norm();
      if (r > 0.0) gap(radial / r, -1, -1);
    }
  }
  return best;
}

namespace {
struct NearestData {
  const fcl::CollisionObjectd* self;
  const std::vector<int>* ignore;
  fcl::DistanceRequestd request = SignedRequest();
  NearestResult best{std::numeric_limits<double>::infinity(), -1};
};

bool NearestCallback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* cdata, double& dist) {
  auto* d = static_cast<NearestData*>(cdata);
  fcl::CollisionObjectd* other = (o1 == d->self) ? o2 : o1;
  if (other == d->self) return false;  // a query object finds itself in its own manager
  const int id = static_cast<int>(reinterpret_cast<intptr_t>(other->getUserData()));
  if (std::find(d->ignore->begin(), d->ignore->end(), id) != d->ignore->end()) return false;
  fcl::DistanceResultd res;
  fcl::distance(d->self, other, d->request, res);
  if (res.min_distance < d->best.distance_m) {
    d->best.distance_m = res.min_distance;
    d->best.other = id;
  }
  dist = d->best.distance_m;  // lets the tree prune farther nodes
  return false;
}
}  // namespace

NearestResult CollisionWorld::nearest(int id, const std::vector<int>& ignore) const {
  impl_->refresh();
  NearestData data;
  data.self = impl_->obj(id);
  data.ignore = &ignore;
  if (impl_->is_plane(id)) throw std::invalid_argument("nearest() of a plane is not supported");
  impl_->manager.distance(impl_->objects[id].get(), &data, NearestCallback);
  for (int p = 0; p < size(); ++p) {
    if (!impl_->is_plane(p) || std::find(ignore.begin(), ignore.end(), p) != ignore.end()) continue;
    const double d = impl_->plane_distance(p, id);
    if (d < data.best.distance_m) data.best = NearestResult{d, p};
  }
  if (data.best.other < 0) data.best.distance_m = std::numeric_limits<double>::infinity();
  return data.best;
}

}  // namespace raven::engine
