#pragma once
// Volume meshing with CGAL Mesh_3: from a closed surface (polyhedral domain) or straight from a
// label image (labelled-image domain). Only CGAL's .cpp files see CGAL; this header exposes
// proheart types only.

#include <vector>

#include "image/image3.h"
#include "surface/tri_mesh.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

/// Mesh_3 criteria, lengths in mm. A size of 0 means "automatic" (see each function); negative
/// or non-finite values are an InputError.
struct TetCriteria {
  /// Lower bound on the angles of the boundary triangles (degrees), in (0, 30]: Mesh_3
  /// guarantees termination only up to 30 degrees.
  double facet_angle_deg = 25;
  /// Upper bound on the circumradius of the boundary triangles' surface Delaunay balls (mm).
  double facet_size_mm = 0;
  /// Upper bound on the distance between a boundary triangle's circumcentre and its surface
  /// Delaunay ball centre (mm): the surface approximation error.
  double facet_distance_mm = 0;
  /// Upper bound on circumradius / shortest edge of the tets, >= 2 (termination bound).
  double cell_radius_edge_ratio = 3;
  /// Upper bound on the circumradius of the tets (mm).
  double cell_size_mm = 0;
  bool perturb = true;  ///< sliver perturbation after refinement
  bool exude = true;    ///< sliver exudation (weighted Delaunay) last
  /// The perturbation moves the vertices of tets whose smallest dihedral angle is below this
  /// (degrees) until none is, or none can be improved.
  double perturb_sliver_bound_deg = 12;
  /// The exudation pumps the weights of the vertices of tets whose smallest dihedral angle is
  /// below this (degrees). CGAL's default, 0, pumps every tet: on the sample heart that took
  /// 4.1 of the 5.6 s of tetrahedra for 20 % fewer angles between 10 and 20 degrees than 18
  /// does (1,146 against 905), with the same minimum (12.0 degrees, from the perturbation).
  double exude_sliver_bound_deg = 18;
  int seed = 0;         ///< seed of CGAL's random generator: equal seeds give equal meshes
};

/// Meshes the volume bounded by `closed_surface` with tetrahedra. The surface may hold several
/// closed components: a point is inside when a ray from it crosses the surface an odd number of
/// times, so an outer surface (epicardium) with inner closed surfaces (cavities) meshes only the
/// wall between them, whatever the orientation of each component. Every component is seeded so
/// none is missed. Automatic sizes (0): facet and cell size = the mean edge length of the
/// surface, facet distance = a tenth of it.
/// Returns only the tets of the complex, points compacted and renumbered, every tet positively
/// oriented; asserts no inverted or flat tet.
/// Throws InputError: field "surface" if it is empty, not closed, not 2-manifold, not
/// consistently oriented per component, or self-intersecting; the criterion's name for
/// impossible criteria (facet_angle_deg outside (0,30], cell_radius_edge_ratio < 2, negative
/// sizes); "criteria" if meshing produced no tet.
TetMesh tetrahedralize_surface(const TriMesh& closed_surface, const TetCriteria& criteria);

/// Meshes the voxels of `labels` whose value is in `keep_labels` (all nonzero labels if empty),
/// one subdomain per label, with interfaces between labels. The image's affine maps the mesh to
/// world mm (a label is sampled at the nearest voxel centre). Automatic sizes (0): facet and cell
/// size = 2 voxels (the largest spacing), facet distance = half a voxel.
/// `cell_labels` (optional out): the label of each output tet.
/// Throws InputError: "labels" if the image is empty or no kept label is present; criteria as
/// for tetrahedralize_surface.
TetMesh tetrahedralize_labels(const Labels3& labels, const std::vector<int>& keep_labels,
                              const TetCriteria& criteria, std::vector<int>* cell_labels = nullptr);

/// Throws InputError naming the criterion if `c` cannot be met: facet_angle_deg outside (0, 30],
/// cell_radius_edge_ratio < 2, negative or non-finite sizes.
void check_criteria(const TetCriteria& c);

/// Keeps the points used by `tets` (renumbered in order of first use) and makes every tet
/// positively oriented (swaps two vertices of negative ones). `points` #N by 3 (mm), `tets` #M
/// by 4. Asserts (std::logic_error) that no tet is flat (|volume| <= 1e-12 * longest edge^3).
TetMesh compact_and_orient(const Points& points, const Tetrahedra& tets);

}  // namespace proheart
