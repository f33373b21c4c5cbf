#pragma once
// Exact distances from points to a triangle surface: the closest point on a triangle, and a
// bucket grid of triangles for many queries (wall thickness, distance to an exact surface).

#include <cstdint>
#include <vector>

#include "core/types.h"
#include "surface/tri_mesh.h"

namespace proheart {

/// Closest point to p on the triangle (a, b, c) (Ericson, Real-Time Collision Detection, 5.1.5:
/// Voronoi regions of vertices, edges and face). Degenerate triangles are handled.
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

/// Distance (mm) from points to a set of triangles, exact for the triangles (closest point on
/// each triangle), accelerated by a uniform bucket grid. Built once, queried many times; const
/// queries are thread-safe.
class TriangleDistance {
 public:
  /// `mesh`: the triangles (non-empty). `cell_mm`: bucket size; 0 chooses one from the extent.
  explicit TriangleDistance(const TriMesh& mesh, double cell_mm = 0);
  /// Unsigned distance from q (mm) to the nearest triangle; `closest` receives the closest point.
  double distance(const Vec3& q, Vec3* closest = nullptr) const;

 private:
  TriMesh mesh_;
  Vec3 origin_;
  double cell_ = 1;
  Vec3i dims_;
  std::vector<std::uint32_t> start_, items_;
  std::vector<double> face_box_;  // per face: lo xyz, hi xyz (a cheap bound before the exact distance)
};

}  // namespace proheart
