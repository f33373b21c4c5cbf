#pragma once
// Cavity volumes of ventricles from their endocardial surfaces (open at the base), closed by a
// fan cap over each boundary loop, and the volume moments (centroid, second moments) of the
// closed cavity.
//
// Orientation convention (lib/io/heart_model.h): the endocardial triangles of a heart model are
// oriented outward from the myocardium, so their normals (v1-v0)x(v2-v0) point INTO the cavity.
// The closed cavity returned here is flipped to the TriMesh convention (normals out of the
// cavity), so its signed volume, by the divergence theorem, is the positive cavity volume.

#include <string>
#include <vector>

#include "core/types.h"
#include "surface/tri_mesh.h"

namespace proheart {

/// Topology of an open cavity surface: its triangles and its boundary loops, computed once and
/// reused for every frame of a sequence (the connectivity does not change with motion).
struct CavityTopology {
  Triangles surface;  ///< #F by 3 endocardial triangles, indices into the model points
  /// Boundary loops (one per valve opening): vertex indices in the direction the boundary edges
  /// run in their triangles (edge a->b of triangle (a,b,c)). Empty for a closed surface.
  std::vector<std::vector<int>> loops;
};

/// Boundary loops of the triangle surface `F` (indices into some point list). Throws InputError
/// (field `name`) if `F` is empty, if an edge is shared by more than two triangles, or if two
/// triangles sharing an edge are inconsistently oriented (the edge runs the same way in both).
CavityTopology cavity_topology(const Triangles& F, const std::string& name = "surface");

/// The cavity closed by one fan cap per boundary loop (apex of the fan: the mean of the loop's
/// vertices at these positions), as a compact TriMesh oriented outward of the cavity (the
/// endocardial triangles flipped). `P`: #N by 3 point positions (mm) indexed by the topology.
/// Vertex order: the used points in increasing index order, then one cap centre per loop.
TriMesh closed_cavity(const Points& P, const CavityTopology& cavity);

/// Signed volume (mm^3) enclosed by the closed triangle surface (V, F): (1/6) sum over triangles
/// of (v0-o).((v1-o)x(v2-o)), o the mean vertex (for round-off). Positive for outward normals.
double signed_volume(const Points& V, const Triangles& F);

/// Volume (mm^3) of the cavity bounded by the endocardium and its caps, at positions `P` (#N by
/// 3, mm). Positive when the endocardium is oriented into the cavity (the heart-model
/// convention); negative if the surface is oriented the other way.
double cavity_volume(const Points& P, const CavityTopology& cavity);

/// Gradient dV/dx (#N by 3, mm^2) of cavity_volume with respect to every point of `P` (#N by
/// 3, mm), and the volume itself (mm^3) through `volume` if given, in one pass without building
/// the closed mesh. Each cap centre is the mean of its loop, so its part is shared equally by
/// the loop's vertices; points outside the surface get zero rows. p * dV/dx are the nodal forces
/// of a cavity pressure p on the wall (caps included: the valve plane is pushed too), and dV/dx
/// is the Jacobian of an isovolumetric constraint: the same vector serves both.
Points cavity_volume_gradient(const Points& P, const CavityTopology& cavity, double* volume = nullptr);

/// Volume moments of the solid bounded by a closed, outward-oriented surface.
struct SolidMoments {
  double volume = 0;                ///< mm^3
  Vec3 centroid = Vec3::Zero();     ///< mm
  Mat3 covariance = Mat3::Zero();   ///< (1/V) integral of (x-c)(x-c)^T dV, mm^2
};

/// Volume, centroid and second moments of the solid bounded by (V, F), computed exactly by
/// summing signed tetrahedra (o, v0, v1, v2): integral of x x^T over a tet with vertices a..d
/// is vol/20 (sum_i v_i v_i^T + s s^T), s = sum_i v_i. Throws InputError if the volume is not
/// positive (open or inward-oriented surface).
SolidMoments solid_moments(const Points& V, const Triangles& F);

}  // namespace proheart
