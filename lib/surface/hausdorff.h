#pragma once
// Distances between two triangle surfaces, by sampling each on a barycentric grid and querying
// the closest point on the other (AABB tree).

#include "surface/tri_mesh.h"

namespace proheart {

struct SurfaceDistance {
  double hausdorff_mm = 0;  ///< max(max_a_to_b_mm, max_b_to_a_mm)
  double mean_mm = 0;       ///< area-weighted mean of both one-sided distances (mm)
  double max_a_to_b_mm = 0; ///< max over samples of a of the distance to b (mm)
  double max_b_to_a_mm = 0; ///< max over samples of b of the distance to a (mm)
  double mean_a_to_b_mm = 0;
  double mean_b_to_a_mm = 0;
};

/// Symmetric sampled distance between surfaces `a` and `b` (any triangle soups, mm).
/// Each face is sampled on a barycentric grid with spacing at most `sample_spacing_mm`
/// (0: the mean edge length of the finer surface), vertices included, so the
/// Hausdorff value is a lower bound that converges as the spacing shrinks.
/// Throws InputError (field "surface") if either surface has no face.
SurfaceDistance surface_distance(const TriMesh& a, const TriMesh& b, double sample_spacing_mm = 0);

}  // namespace proheart
