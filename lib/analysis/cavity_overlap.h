#pragma once
// Overlap (Dice) of two solids bounded by closed triangle surfaces (e.g. a model's LV cavity
// closed by its base and the true cavity), on a common grid of columns.
//
// Method: the xy plane is covered by square columns of side grid_mm over the union of both
// bounding boxes; at each column centre the line parallel to z crosses each surface at the
// points where it passes through its triangles. Sorted by z, a crossing of a face whose normal
// points down (-z) enters the solid (winding +1), one pointing up leaves it (-1): the solid is
// where the winding number is positive, a union of exact intervals along the line. Volumes and
// the intersection are the sums of interval lengths times grid_mm^2: exact along z, the
// midpoint rule across (its error shrinks with grid_mm; at 0.5 mm a 20 mm sphere's volume is
// within 0.1 %). Column centres are offset by an irrational fraction of the spacing so that no
// line passes exactly through a vertex or an edge of a structured mesh.

#include "surface/tri_mesh.h"

namespace proheart {

struct VolumeOverlap {
  double grid_mm = 0;            ///< column spacing used
  double volume_a_mm3 = 0;       ///< |A| on the columns
  double volume_b_mm3 = 0;       ///< |B|
  double intersection_mm3 = 0;   ///< |A n B|
  double dice = 0;               ///< 2 |A n B| / (|A| + |B|) (1 if both are empty)
  double jaccard = 0;            ///< |A n B| / |A u B|
  long columns = 0;              ///< columns of the grid
  /// Columns where a surface's winding number did not return to 0 above it (a surface that is
  /// not closed, or a line through an edge): those columns are left out of both volumes.
  long open_columns = 0;
};

/// Overlap of the solids bounded by the closed, outward-oriented surfaces `a` and `b` (mm).
/// Throws InputError (field "grid_mm") unless grid_mm > 0, (field "surface") if a surface has no
/// face, or if the grid would exceed 4e7 columns.
VolumeOverlap closed_surface_overlap(const TriMesh& a, const TriMesh& b, double grid_mm = 0.5);

}  // namespace proheart
