// PlaneGrid: a uniform grid of square cells over the (x, y) plane, for the
// broad phases that must find, among N points, those horizontally near
// another in O(N) rather than testing every pair (prop-wash sources,
// separation queries). It only ever answers a superset of the points within
// a square of half-side r; the caller's exact test decides, so a broad
// phase built on it finds exactly the pairs of its all-pairs loop.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>

namespace raven::engine {

class PlaneGrid {
 public:
  // Bins points[0..n)'s (x, y) into cells of side about `cell` m (> 0;
  // widened so that there are at most about 4 n + 16 cells). Non-finite
  // coordinates (or a non-finite or non-positive cell) put every point into
  // one cell: every query then answers every point. Reuses its storage.
  void build(const std::vector<Eigen::Vector3d>& points, double cell);

  // Calls f(j) once for every point j whose x lies in [p.x - r, p.x + r]
  // and y in [p.y - r, p.y + r] as rounded to doubles, and possibly for
  // others near them (binning and query use the same monotone arithmetic,
  // so none is missed; callers whose exact test is in other arithmetic add
  // a margin to r). r may be infinite (every point). Order: by cell, then
  // by index within a cell.
  template <typename F>
  void for_each_near(const Eigen::Vector3d& p, double r, F&& f) const {
    int ix0 = 0, ix1 = nx_ - 1, iy0 = 0, iy1 = ny_ - 1;
    if (nx_ * ny_ > 1 && std::isfinite(p.x()) && std::isfinite(p.y()) && r >= 0.0) {
      ix0 = index(p.x() - r, x0_, nx_);
      ix1 = index(p.x() + r, x0_, nx_);
      iy0 = index(p.y() - r, y0_, ny_);
      iy1 = index(p.y() + r, y0_, ny_);
    }
    for (int iy = iy0; iy <= iy1; ++iy)
      for (int ix = ix0; ix <= ix1; ++ix) {
        const int c = iy * nx_ + ix;
        for (int k = start_[c]; k < start_[c + 1]; ++k) f(order_[k]);
      }
  }

  // for_each_near less the finite points of its cells outside that square:
  // f(j) for each point j (of `points`, as passed to build) whose x is not
  // below p.x - r nor above p.x + r and whose y likewise, those bounds
  // rounded as for_each_near rounds them, so that every point it promises
  // is kept; a point with a non-finite x or y is kept, and every point when
  // a bound is not finite. Same order.
  template <typename F>
  void for_each_in_square(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& p, double r, F&& f) const {
    const double x0 = p.x() - r, x1 = p.x() + r, y0 = p.y() - r, y1 = p.y() + r;
    if (!(std::isfinite(x0) && std::isfinite(x1) && std::isfinite(y0) && std::isfinite(y1))) {
      for_each_near(p, r, f);
      return;
    }
    for_each_near(p, r, [&](int j) {
      const Eigen::Vector3d& c = points[j];
      if (!(c.x() >= x0 && c.x() <= x1 && c.y() >= y0 && c.y() <= y1) && std::isfinite(c.x()) && std::isfinite(c.y()))
        return;
      f(j);
    });
  }
  int cells() const { return nx_ * ny_; }

 private:
  // Cell index along one axis of coordinate v, clamped to [0, n).
  int index(double v, double origin, int n) const {
    const double u = std::floor((v - origin) / cell_);
    if (!(u > 0.0)) return 0;  // NaN too
    if (u >= n - 1) return n - 1;
    return static_cast<int>(u);
  }

  double x0_ = 0.0, y0_ = 0.0, cell_ = 1.0;
  int nx_ = 1, ny_ = 1;
  std::vector<int> start_;           // cell c holds order_[start_[c] .. start_[c+1])
  std::vector<int> order_;           // point indices by cell, ascending within a cell
  std::vector<int> cell_of_, fill_;  // build()'s scratch
};

}  // namespace raven::engine
