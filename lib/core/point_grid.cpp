#include "core/point_grid.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/grid_rings.h"

namespace proheart {

PointGrid::PointGrid(const Points& points, double cell_mm) : points_(points) {
  PROHEART_ASSERT(points.rows() > 0, "PointGrid needs at least one point");
  const BBox3 box = bounding_box(points);
  const Vec3 size = box.size().cwiseMax(1e-9);
  if (cell_mm <= 0) {
    // About two points per occupied cell for a surface-like set.
    const double area_like = size.x() * size.y() + size.y() * size.z() + size.x() * size.z();
    cell_mm = std::sqrt(2.0 * area_like / static_cast<double>(points.rows()));
    cell_mm = std::max(cell_mm, size.maxCoeff() / 256.0);
  }
  cell_ = cell_mm;
  origin_ = box.lo;
  for (int a = 0; a < 3; ++a) dims_[a] = std::max(1, static_cast<int>(std::floor(size[a] / cell_)) + 1);
  const std::size_t ncell = static_cast<std::size_t>(dims_.x()) * dims_.y() * dims_.z();
  start_.assign(ncell + 1, 0);
  std::vector<std::size_t> k(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    k[i] = key(cell_of(points.row(i).transpose()));
    ++start_[k[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start_[c + 1] += start_[c];
  items_.resize(points.rows());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (Eigen::Index i = 0; i < points.rows(); ++i) items_[fill[k[i]]++] = static_cast<std::uint32_t>(i);
}

Eigen::Vector3i PointGrid::cell_of(const Vec3& p) const {
  Eigen::Vector3i c;
  for (int a = 0; a < 3; ++a)
    c[a] = std::clamp(static_cast<int>(std::floor((p[a] - origin_[a]) / cell_)), 0, dims_[a] - 1);
  return c;
}

PointGrid::Hit PointGrid::nearest_within(const Vec3& q, double radius) const {
  const Eigen::Vector3i c0 = cell_of(q);
  // Distance from q to the grid box: rings closer than this hold nothing.
  Hit best;
  double best2 = radius < std::numeric_limits<double>::infinity() ? radius * radius : radius;
  // Cells beyond this ring are all farther than `radius` (q may lie outside the grid box).
  const Vec3 outside = ((origin_ - q).cwiseMax(q - (origin_ + cell_ * dims_.cast<double>()))).cwiseMax(0.0);
  if (outside.norm() > radius) return {-1, std::numeric_limits<double>::infinity()};
  const int max_ring = radius < std::numeric_limits<double>::infinity()
                           ? std::min(dims_.maxCoeff(), static_cast<int>(std::ceil(radius / cell_)) + 1)
                           : dims_.maxCoeff();
  for (int ring = 0; ring <= max_ring; ++ring) {
    // Lower bound of the distance from q to any cell of this ring.
    if (ring > 0) {
      const Vec3 lo = origin_ + cell_ * c0.cast<double>();
      double gap = std::numeric_limits<double>::infinity();
      for (int a = 0; a < 3; ++a)
        gap = std::min({gap, q[a] - (lo[a] - (ring - 1) * cell_), (lo[a] + ring * cell_) - q[a]});
      if (gap > 0 && gap * gap > best2) break;
    }
    for_each_ring_cell(c0, ring, dims_, [&](int x, int y, int z) {
      const std::size_t kk = key(Eigen::Vector3i(x, y, z));
      for (std::uint32_t n = start_[kk]; n < start_[kk + 1]; ++n) {
        const double d2 = (points_.row(items_[n]).transpose() - q).squaredNorm();
        if (d2 < best2) {
          best2 = d2;
          best.index = items_[n];
        }
      }
    });
  }
  if (best.index < 0) return {-1, std::numeric_limits<double>::infinity()};
  best.distance = std::sqrt(best2);
  return best;
}

}  // namespace proheart
