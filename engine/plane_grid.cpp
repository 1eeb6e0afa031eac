#include "engine/plane_grid.h"

namespace raven::engine {

void PlaneGrid::build(const std::vector<Eigen::Vector3d>& points, double cell) {
  const int n = static_cast<int>(points.size());
  double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
  bool finite = std::isfinite(cell) && cell > 0.0;
  for (const Eigen::Vector3d& p : points) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) finite = false;
    xmin = std::min(xmin, p.x());
    xmax = std::max(xmax, p.x());
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  }
  nx_ = ny_ = 1;
  x0_ = y0_ = 0.0;
  cell_ = 1.0;
  if (finite && n > 1) {
    // At most about 4 n + 16 cells: a cell much smaller than the spread of
    // the points would only make empty cells to walk through.
    const double w = xmax - xmin, h = ymax - ymin;
    const double max_cells = 4.0 * n + 16.0;
    double c = cell;
    if ((w / c + 1.0) * (h / c + 1.0) > max_cells) c = std::max(c, std::sqrt(w * h / max_cells) + (w + h) / max_cells);
    while ((w / c + 1.0) * (h / c + 1.0) > max_cells) c *= 1.5;
    x0_ = xmin;
    y0_ = ymin;
    cell_ = c;
    nx_ = static_cast<int>(std::floor(w / c)) + 1;
    ny_ = static_cast<int>(std::floor(h / c)) + 1;
  }
  const int nc = nx_ * ny_;
  start_.assign(nc + 1, 0);
  cell_of_.resize(n);
  for (int j = 0; j < n; ++j) {
    cell_of_[j] = nc == 1 ? 0 : index(points[j].y(), y0_, ny_) * nx_ + index(points[j].x(), x0_, nx_);
    ++start_[cell_of_[j] + 1];
  }
  for (int c = 0; c < nc; ++c) start_[c + 1] += start_[c];
  order_.resize(n);
  fill_.assign(start_.begin(), start_.end() - 1);
  for (int j = 0; j < n; ++j) order_[fill_[cell_of_[j]]++] = j;  // ascending j within each cell
}

}  // namespace raven::engine
