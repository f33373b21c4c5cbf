#pragma once
// Distances from points to a triangle surface (for wall thickness: epicardium -> endocardium).

#include <vector>

#include "core/types.h"

namespace proheart {

/// Closest point to p on the triangle (a, b, c) (Ericson, Real-Time Collision Detection, 5.1.5:
/// Voronoi regions of vertices, edges and face). Degenerate triangles are handled.
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

/// For each index q in `queries` (rows of `P`), the distance (mm) from P.row(q) to the closest
/// point of the surface F (triangles indexing P), exact (no approximation): every triangle is
/// tested unless a bounding-sphere lower bound excludes it. `P`: #N by 3 (mm).
std::vector<double> distances_to_surface(const Points& P, const std::vector<int>& queries,
                                         const Triangles& F);

}  // namespace proheart
