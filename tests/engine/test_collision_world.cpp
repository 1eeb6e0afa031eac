// FCL distances against closed forms at random seeded poses.
#include "engine/collision_world.h"

#include <gtest/gtest.h>

#include "engine/random.h"

namespace raven::engine {
namespace {

Eigen::Isometry3d At(const Eigen::Vector3d& p, double yaw = 0.0) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = p;
  return X;
}

TEST(CollisionWorld, SphereSphereDistanceAtRandomPoses) {
  RandomStream rng(42, "test");
  for (int k = 0; k < 200; ++k) {
    CollisionWorld cw;
    const double r1 = rng.uniform(0.05, 0.5), r2 = rng.uniform(0.05, 0.5);
    const Eigen::Vector3d c1(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    const Eigen::Vector3d c2(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    const int a = cw.add("a", ShapeSpec::Sphere(r1), At(c1));
    const int b = cw.add("b", ShapeSpec::Sphere(r2), At(c2));
    const double exact = (c1 - c2).norm() - r1 - r2;
    // GJK converges to FCL's tolerance of 1e-6; 10 um is the accuracy we rely on.
    EXPECT_NEAR(cw.distance(a, b), exact, 1e-5) << "case " << k;
    EXPECT_EQ(cw.collide(a, b), exact < 0) << "case " << k;
  }
}

TEST(CollisionWorld, BoxCylinderDistanceAtRandomPoses) {
  RandomStream rng(7, "test");
  for (int k = 0; k < 200; ++k) {
    CollisionWorld cw;
    const Eigen::Vector3d size(rng.uniform(0.2, 1.0), rng.uniform(0.2, 1.0), rng.uniform(0.05, 0.3));
    const double r = rng.uniform(0.05, 0.3), h = rng.uniform(0.5, 3.0);
    // A vertical cylinder beside the box along the box's x axis, both turned by
    // the same random yaw and moved by the same random offset: the distance is
    // the gap between the box face and the cylinder side.
    const double yaw = rng.uniform(-M_PI, M_PI);
    const Eigen::Vector3d offset(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(0, 2));
    const double gap = rng.uniform(0.01, 1.0);
    const Eigen::Vector3d beside(0.5 * size.x() + r + gap, rng.uniform(-0.4, 0.4) * size.y(), 0.0);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const int box = cw.add("box", ShapeSpec::Box(size), At(offset, yaw));
    const int cyl = cw.add("cyl", ShapeSpec::Cylinder(r, h), At(offset + R * beside, yaw));
    EXPECT_NEAR(cw.distance(box, cyl), gap, 1e-4) << "case " << k;
    EXPECT_FALSE(cw.collide(box, cyl));
  }
}

// separation_bound: never above FCL's distance (beyond FCL's tolerance) for
// boxes, cylinders and spheres at random poses, and for separated shapes
// mostly close to it (the centre line or a face normal separates them).
TEST(CollisionWorld, SeparationBoundIsALowerBoundOfTheDistance) {
  RandomStream rng(11, "test");
  int separated = 0, close = 0, tight_boxes = 0;
  for (int k = 0; k < 600; ++k) {
    CollisionWorld cw;
    auto shape = [&](int kind) {
      if (kind == 0)
        return ShapeSpec::Box(Eigen::Vector3d(rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0), rng.uniform(0.05, 0.5)));
      if (kind == 1) return ShapeSpec::Cylinder(rng.uniform(0.05, 0.4), rng.uniform(0.2, 3.0));
      return ShapeSpec::Sphere(rng.uniform(0.05, 0.5));
    };
    auto pose = [&](double spread, bool level) {
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      const Eigen::Vector3d axis(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
      X.linear() = level ? Eigen::AngleAxisd(rng.uniform(-M_PI, M_PI), Eigen::Vector3d::UnitZ()).toRotationMatrix()
                         : Eigen::AngleAxisd(rng.uniform(0, M_PI), axis.normalized()).toRotationMatrix();
      X.translation() = Eigen::Vector3d(rng.uniform(-spread, spread), rng.uniform(-spread, spread), rng.uniform(-1, 1));
      return X;
    };
    const int kind_a = k % 3, kind_b = (k / 3) % 3;
    const double spread = k % 4 == 0 ? 0.3 : 1.5;
    const bool level = k % 2 == 0;  // yawed only, as vehicles and pillars mostly are
    const int a = cw.add("a", shape(kind_a), pose(spread, level));
    const int b = cw.add("b", shape(kind_b), pose(spread, level));
    const double d = cw.distance(a, b), lb = cw.separation_bound(a, b);
    if (lb > 0.0) {
      EXPECT_LE(lb, d + 1e-5) << "case " << k;
    }
    if (d > 0.0) {
      ++separated;
      close += lb > 0.95 * d;
      tight_boxes += kind_a == 0 && kind_b == 0 && level && lb > 0.95 * d;
    }
  }
  EXPECT_GT(separated, 300);
  EXPECT_GT(close, separated / 3);
  EXPECT_GT(tight_boxes, 20);
}

TEST(CollisionWorld, BoxAboveCylinderAndPenetration) {
  CollisionWorld cw;
  const int cyl = cw.add("pillar", ShapeSpec::Cylinder(0.15, 2.0), At({0, 0, 1.0}));
  const int box = cw.add("vehicle", ShapeSpec::Box({0.6, 0.6, 0.1}), At({0, 0, 2.5}));
  EXPECT_NEAR(cw.distance(box, cyl), 2.5 - 0.05 - 2.0, 1e-6);
  cw.set_pose(box, At({0.3, 0, 1.0}));  // the box's -x face 0.15 m inside the pillar axis
  EXPECT_TRUE(cw.collide(box, cyl));
  EXPECT_LT(cw.distance(box, cyl), 0.0);
  EXPECT_NEAR(cw.distance(box, cyl), -(0.15 - 0.0), 1e-3);  // penetration depth along x
}

TEST(CollisionWorld, PlaneDistanceIsSignedAndClosedForm) {
  CollisionWorld cw;
  const int floor = cw.add("floor", ShapeSpec::Plane(Eigen::Vector3d::UnitZ(), 0.0));
  const int wall = cw.add("wall", ShapeSpec::Plane(-Eigen::Vector3d::UnitX(), -3.0));  // solid for x >= 3
  const int box = cw.add("box", ShapeSpec::Box({0.4, 0.4, 0.1}), At({1.0, 0, 0.5}));
  EXPECT_NEAR(cw.distance(box, floor), 0.45, 1e-12);
  EXPECT_NEAR(cw.distance(floor, box), 0.45, 1e-12);
  EXPECT_NEAR(cw.distance(box, wall), 3.0 - 1.2, 1e-12);
  // Tilted 90 degrees about x: the 0.4 m side now points down.
  Eigen::Isometry3d X = At({1.0, 0, 0.1});
  X.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  cw.set_pose(box, X);
  EXPECT_NEAR(cw.distance(box, floor), -0.1, 1e-12);
  EXPECT_TRUE(cw.collide(box, floor));
  const int s = cw.add("ball", ShapeSpec::Sphere(0.2), At({0, 0, 1.0}));
  EXPECT_NEAR(cw.distance(s, floor), 0.8, 1e-12);
}

TEST(CollisionWorld, NearestThroughBroadphaseMatchesAllPairs) {
  RandomStream rng(3, "test");
  for (int trial = 0; trial < 20; ++trial) {
    CollisionWorld cw;
    cw.add("floor", ShapeSpec::Plane(Eigen::Vector3d::UnitZ(), 0.0));
    cw.add("pillar", ShapeSpec::Cylinder(0.15, 3.0), At({0, 0, 1.5}));
    std::vector<int> vs;
    for (int i = 0; i < 4; ++i)
      vs.push_back(cw.add("v" + std::to_string(i), ShapeSpec::Box({0.7, 0.7, 0.08}),
                          At({rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(0.5, 2.5)}, rng.uniform(-3, 3))));
    for (int v : vs) {
      double best = 1e9;
      int who = -1;
      for (int o = 0; o < cw.size(); ++o) {
        if (o == v) continue;
        const double d = cw.distance(v, o);
        if (d < best) best = d, who = o;
      }
      const NearestResult r = cw.nearest(v);
      EXPECT_NEAR(r.distance_m, best, 1e-9);
      EXPECT_EQ(r.other, who);
      EXPECT_NE(r.other, v);  // never itself
      const NearestResult r2 = cw.nearest(v, {who});
      EXPECT_GE(r2.distance_m, best - 1e-12);
      EXPECT_NE(r2.other, who);
    }
  }
}

}  // namespace
}  // namespace raven::engine
