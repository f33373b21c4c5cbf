#pragma once
// Surface decimation by edge collapse (CGAL Surface_mesh_simplification), keeping a closed,
// 2-manifold triangle surface closed and 2-manifold, with the distance to the input reported.

#include "surface/tri_mesh.h"

namespace proheart {

/// What to decimate to. Give exactly one of target_faces and target_edge_mm (both 0: no
/// decimation, the input is returned with zero distances).
struct DecimateParams {
  /// Number of faces to reach (> 0), within a few faces: edges are collapsed until the surface
  /// has at most this many faces. Ignored if 0.
  int target_faces = 0;
  /// Target mean edge length (mm, > 0): converted to a face count from the surface area,
  /// F = area / (sqrt(3)/4 * L^2) (equilateral triangles of side L). Ignored if 0.
  double target_edge_mm = 0;
  /// true: Garland-Heckbert quadric cost and placement (CGAL's GarlandHeckbert_plane_policies);
  /// false: Lindstrom-Turk cost and placement.
  bool garland_heckbert = true;
};

struct DecimateResult {
  TriMesh mesh;             ///< the decimated surface, closed, 2-manifold, same orientation
  double hausdorff_mm;      ///< symmetric Hausdorff distance to the input (sampled, mm)
  double mean_distance_mm;  ///< symmetric area-weighted mean distance to the input (mm)
};

/// Decimates `surface` (closed, 2-manifold, consistently oriented; several components allowed)
/// to the target of `p`. Collapses that would flip a face normal are refused (CGAL's
/// Bounded_normal_change_filter), and edge collapse keeps the topology (link condition), so the
/// result has the genus and components of the input; this is checked again on the output.
/// Collapses can still make thin walls pass through each other: a self-intersecting result is
/// redone from the input with a target 1.5 times larger (a warning says so), up to four times,
/// then InputError (field "target_faces").
/// Throws InputError (field "surface") if the input is not closed, not manifold or not
/// consistently oriented, and (field "target_faces" / "target_edge_mm") for negative targets or
/// both targets set. A target above the input's face count returns the input unchanged.
DecimateResult decimate(const TriMesh& surface, const DecimateParams& p);

}  // namespace proheart
