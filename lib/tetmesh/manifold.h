#pragma once
// Making the boundary of a tet mesh a 2-manifold.
//
// Mesh_3 can leave two groups of tets that touch only along an edge or at a vertex where a thin
// part of the domain (a cavity's tip, a wall one or two cells thick) pinches: the boundary then
// has an edge shared by four boundary triangles, or a vertex whose boundary triangles form two
// separate fans. Every boundary surface cut out of such a mesh (an endocardium, for its cavity
// volume and pressure) is then non-manifold, and the tools that close it refuse it.
//
// The repair removes tets, never moves a point: at a non-manifold boundary edge, the tets around
// the edge fall into fans (tets joined through the faces that hold the edge); at a non-manifold
// boundary vertex, the tets around the vertex fall into groups joined through the faces that
// hold the vertex. All but the largest fan or group go: the one in the largest face-connected part
// of the mesh, then the one with the most tets, then the largest volume. Removing
// tets can pinch elsewhere, so the passes repeat until the boundary is manifold.

#include <cstddef>
#include <vector>

#include "tetmesh/tet_mesh.h"

namespace proheart {

struct ManifoldRepair {
  std::size_t removed_tets = 0;   ///< tets removed in all
  std::size_t edges = 0;          ///< non-manifold boundary edges met (over all passes)
  std::size_t vertices = 0;       ///< non-manifold boundary vertices met (over all passes)
  int passes = 0;
};

/// Tet indices of `mesh` to keep so that its boundary is 2-manifold at every edge and vertex, in
/// increasing order (all of them when it already is). `report` (optional) says what was done.
std::vector<Eigen::Index> manifold_boundary_tets(const TetMesh& mesh, ManifoldRepair* report = nullptr);

/// Counts of non-manifold boundary edges and vertices of `mesh` (both 0 for a manifold boundary).
ManifoldRepair count_non_manifold_boundary(const TetMesh& mesh);

}  // namespace proheart
