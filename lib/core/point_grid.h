#pragma once
// Nearest-point queries on a fixed point set through a uniform bucket grid: build O(N), query
// close to O(1) for points near the set. Exact (it searches rings of cells until no closer
// point can exist).

#include <cstdint>
#include <limits>
#include <vector>

#include "core/types.h"

namespace proheart {

class PointGrid {
 public:
  /// `points`: #N by 3 (mm), N > 0. `cell_mm`: bucket size; 0 picks one from the density.
  explicit PointGrid(const Points& points, double cell_mm = 0);

  struct Hit {
    Eigen::Index index = -1;  ///< row of the nearest point
    double distance = 0;      ///< its distance (mm)
  };
  /// The nearest point of the set to `q`.
  Hit nearest(const Vec3& q) const { return nearest_within(q, std::numeric_limits<double>::infinity()); }
  /// The nearest point within `radius` (mm) of `q`, or index -1 (distance infinity) if none:
  /// cheap far from the set, where nearest() has to search far.
  Hit nearest_within(const Vec3& q, double radius) const;

 private:
  Eigen::Vector3i cell_of(const Vec3& p) const;
  std::size_t key(const Eigen::Vector3i& c) const {
    return static_cast<std::size_t>(c.x()) +
           static_cast<std::size_t>(dims_.x()) *
               (static_cast<std::size_t>(c.y()) + static_cast<std::size_t>(dims_.y()) * static_cast<std::size_t>(c.z()));
  }
  const Points& points_;
  Vec3 origin_;
  double cell_ = 1;
  Eigen::Vector3i dims_;
  std::vector<std::uint32_t> start_;  ///< CSR offsets per cell
  std::vector<std::uint32_t> items_;  ///< point rows, grouped by cell
};

}  // namespace proheart
