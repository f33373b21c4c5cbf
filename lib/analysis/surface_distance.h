#pragma once
// Distances from points to a triangle surface (for wall thickness: epicardium -> endocardium).

#include <vector>

#include "core/types.h"
#include "surface/triangle_distance.h"

namespace proheart {

/// For each index q in `queries` (rows of `P`), the distance (mm) from P.row(q) to the closest
/// point of the surface F (triangles indexing P), exact (no approximation; a TriangleDistance
/// over F). `P`: #N by 3 (mm).
std::vector<double> distances_to_surface(const Points& P, const std::vector<int>& queries,
                                         const Triangles& F);

}  // namespace proheart
