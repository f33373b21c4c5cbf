#pragma once
// TetMesh: a linear tetrahedral mesh in world coordinates (mm).

#include <cstdint>
#include <utility>

#include "core/types.h"

namespace proheart {

/// points (#N by 3, mm) and tets (#M by 4, 0-based). Every tet is positively oriented:
/// det[p1-p0, p2-p0, p3-p0] > 0 (signed volume = det/6 > 0). Inverted or flat tets are a bug
/// wherever proheart makes a mesh, and an InputError where it reads one.
struct TetMesh {
  Points points;
  Tetrahedra tets;

  Eigen::Index point_count() const { return points.rows(); }
  Eigen::Index tet_count() const { return tets.rows(); }
};

/// The key of the undirected edge {a, b} of node ids >= 0 (the smaller id in the high 32
/// bits), for edge counts and lookups.
inline std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

}  // namespace proheart
