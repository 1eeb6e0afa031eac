#include "engine/plane_grid.h"

#include <algorithm>
#include <random>
#include <set>

#include <gtest/gtest.h>

namespace raven::engine {
namespace {

// The points the brute-force loop would accept: |dx| <= r and |dy| <= r.
std::set<int> BruteForce(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& p, double r) {
  std::set<int> out;
  for (int j = 0; j < static_cast<int>(pts.size()); ++j)
    if (std::abs(pts[j].x() - p.x()) <= r && std::abs(pts[j].y() - p.y()) <= r) out.insert(j);
  return out;
}

std::vector<int> Query(const PlaneGrid& g, const Eigen::Vector3d& p, double r) {
  std::vector<int> out;
  g.for_each_near(p, r, [&](int j) { out.push_back(j); });
  return out;
}

TEST(PlaneGrid, FindsEveryPointTheBruteForceLoopFindsOnRandomConfigurations) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + static_cast<int>(u(rng) * 100);
    const double spread = trial % 3 == 0 ? 0.5 : trial % 3 == 1 ? 20.0 : 1000.0;
    std::vector<Eigen::Vector3d> pts(n);
    for (auto& p : pts) {
      p = Eigen::Vector3d(spread * (u(rng) - 0.5), spread * (u(rng) - 0.5), u(rng));
      if (trial % 7 == 0) p.y() = 1.0;  // all on one line: a grid one cell high
    }
    if (trial % 11 == 0 && n > 3) pts[3] = pts[1];  // coincident points
    PlaneGrid g;
    g.build(pts, 0.01 + 5.0 * u(rng));
    EXPECT_LE(g.cells(), 4 * n + 16 + 2 * (n + 5));  // widened, not a cell per metre of a large spread
    for (int q = 0; q < 20; ++q) {
      const Eigen::Vector3d p =
          q < 10 ? pts[q % n] : Eigen::Vector3d(spread * (u(rng) - 0.5), spread * (u(rng) - 0.5), 0);
      const double r = q % 5 == 0 ? 0.0 : spread * u(rng) * 0.3;
      const std::vector<int> got = Query(g, p, r);
      const std::set<int> got_set(got.begin(), got.end());
      EXPECT_EQ(got_set.size(), got.size()) << "each point once";
      for (int j : BruteForce(pts, p, r)) EXPECT_TRUE(got_set.count(j)) << "trial " << trial << " point " << j;
      // for_each_in_square: for_each_near's points in its order, less only
      // those outside the square as its bounds are rounded.
      std::vector<int> in_square, kept;
      g.for_each_in_square(pts, p, r, [&](int j) { in_square.push_back(j); });
      for (int j : got)
        if (pts[j].x() >= p.x() - r && pts[j].x() <= p.x() + r && pts[j].y() >= p.y() - r && pts[j].y() <= p.y() + r)
          kept.push_back(j);
      EXPECT_LE(in_square.size(), got.size());
      EXPECT_EQ(in_square, kept) << "trial " << trial;
      for (int j : BruteForce(pts, p, r))
        EXPECT_TRUE(std::count(in_square.begin(), in_square.end(), j)) << "trial " << trial << " point " << j;
    }
  }
}

TEST(PlaneGrid, InfiniteRadiusAndNonFiniteInputsAnswerEveryPoint) {
  std::vector<Eigen::Vector3d> pts = {{0, 0, 0}, {5, 5, 0}, {-3, 2, 1}, {100, -50, 0}};
  PlaneGrid g;
  g.build(pts, 1.0);
  EXPECT_EQ(Query(g, Eigen::Vector3d::Zero(), INFINITY).size(), pts.size());
  EXPECT_EQ(Query(g, Eigen::Vector3d(NAN, 0, 0), 1.0).size(), pts.size());
  int n_square = 0;
  g.for_each_in_square(pts, Eigen::Vector3d(NAN, 0, 0), 1.0, [&](int) { ++n_square; });
  EXPECT_EQ(n_square, 4) << "a NaN query point keeps every point";
  pts[2].x() = NAN;
  g.build(pts, 1.0);
  EXPECT_EQ(g.cells(), 1);
  EXPECT_EQ(Query(g, Eigen::Vector3d::Zero(), 0.1).size(), pts.size());
  std::vector<int> near_origin;
  g.for_each_in_square(pts, Eigen::Vector3d::Zero(), 0.1, [&](int j) { near_origin.push_back(j); });
  EXPECT_EQ(near_origin, (std::vector<int>{0, 2})) << "the point itself, and the NaN one kept";
  pts[2].x() = -INFINITY;
  g.build(pts, 1.0);
  near_origin.clear();
  g.for_each_in_square(pts, Eigen::Vector3d::Zero(), 0.1, [&](int j) { near_origin.push_back(j); });
  EXPECT_EQ(near_origin, (std::vector<int>{0, 2})) << "an infinite point kept too";
  g.build(pts, 0.0);  // a bad cell size: one cell
  EXPECT_EQ(g.cells(), 1);
  g.build({}, 1.0);
  EXPECT_TRUE(Query(g, Eigen::Vector3d::Zero(), 1.0).empty());
}

TEST(PlaneGrid, AnswersOnlyNearbyCellsForASmallRadius) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 100; ++i) pts.emplace_back(i, 0, 0);  // a row 1 m apart
  PlaneGrid g;
  g.build(pts, 1.0);
  const std::vector<int> got = Query(g, Eigen::Vector3d(50, 0, 0), 1.0);
  EXPECT_LE(got.size(), 6u);  // the cells about x = 49..51, not all 100 points
  EXPECT_GE(got.size(), 3u);
}

}  // namespace
}  // namespace raven::engine
