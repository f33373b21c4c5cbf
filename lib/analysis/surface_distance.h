#pragma once
// Distances from points to a triangle surface (for wall thickness: epicardium -> endocardium),
// and the distance statistics between two surfaces (mean, 95th percentile, Hausdorff) that the
// comparison with a known truth reports.

#include <vector>

#include "core/types.h"
#include "surface/tri_mesh.h"
#include "surface/triangle_distance.h"

namespace proheart {

/// For each index q in `queries` (rows of `P`), the distance (mm) from P.row(q) to the closest
/// point of the surface F (triangles indexing P), exact (no approximation; a TriangleDistance
/// over F). `P`: #N by 3 (mm).
std::vector<double> distances_to_surface(const Points& P, const std::vector<int>& queries,
                                         const Triangles& F);

/// Distance statistics (mm) of one surface to another. Directed: from the samples of `a` to the
/// exact closest point of the triangles of `b` (and back). Symmetric:
///   mean      = (mean a->b + mean b->a) / 2   (each area-weighted over its surface)
///   p95       = max(p95 a->b, p95 b->a)        (area-weighted 95th percentiles)
///   hausdorff = max(max a->b, max b->a)
struct SurfaceDistanceStats {
  double mean_mm = 0, p95_mm = 0, hausdorff_mm = 0;
  double mean_a_to_b_mm = 0, p95_a_to_b_mm = 0, max_a_to_b_mm = 0;
  double mean_b_to_a_mm = 0, p95_b_to_a_mm = 0, max_b_to_a_mm = 0;
  long samples_a = 0, samples_b = 0;  ///< weighted sample points taken on each surface
};

/// Sampled distance statistics between triangle surfaces `a` and `b` (mm). Each face is split
/// into n^2 sub-triangles, n = round(longest edge / sample_spacing_mm) >= 1; their centroids, weighted
/// by their area, give the mean and the 95th percentile; the maxima also take every vertex.
/// Distances to the other surface are exact (TriangleDistance). The maxima are lower bounds of
/// the true directed Hausdorff distances, short by at most the distance from a face point to its
/// nearest sample or vertex (below sample_spacing_mm), since the distance is 1-Lipschitz.
/// Throws InputError (field "surface") if either surface has no face, or if the spacing is not > 0.
SurfaceDistanceStats surface_distance_stats(const TriMesh& a, const TriMesh& b, double sample_spacing_mm = 1.0);

}  // namespace proheart
