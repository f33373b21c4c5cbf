#pragma once
// medit / Gamma ".mesh" files (ASCII, as written by medit, MMG, TetGen's -g, Gmsh, meshio):
// keyword sections "Vertices", "Triangles", "Tetrahedra", ... each followed by a count and
// that many entries; every entry ends with an integer reference (label); indices are 1-based.
// Binary ".meshb" is not supported.

#include <filesystem>
#include <vector>

#include "core/types.h"
#include "tetmesh/tet_mesh.h"
#include "tetmesh/vtu_io.h"

namespace proheart {

/// What a medit file holds besides the tetrahedra.
struct MeditExtras {
  std::vector<int> vertex_refs;    ///< #N reference of each vertex
  Triangles triangles;             ///< #K by 3 boundary/interface triangles (0-based)
  std::vector<int> triangle_refs;  ///< #K reference of each triangle
};

/// Reads a 3-D medit .mesh: Vertices and Tetrahedra (required), Triangles (optional); Edges,
/// Corners, Ridges, Required*, Normals, Tangents and other known sections are skipped.
/// Checks: dimension 3, counts present and complete, indices in 1..#vertices, tets not flat
/// nor inverted (TetReadOptions). tet_refs / extras may be null. Errors name the file and the
/// section ("Tetrahedra: entry 12 refers to vertex 90, expected 1..80").
TetMesh read_medit(const std::filesystem::path& path, std::vector<int>* tet_refs = nullptr,
                   MeditExtras* extras = nullptr, const TetReadOptions& opts = {});

/// Writes `mesh` as a medit .mesh file (MeshVersionFormatted 2, Dimension 3), atomically.
/// tet_refs: #M or empty (all 0); triangles with triangle_refs (#K or empty) are optional.
/// Coordinates with 17 significant digits (exact round trip).
void write_medit(const std::filesystem::path& path, const TetMesh& mesh, const std::vector<int>& tet_refs = {},
                 const Triangles& triangles = Triangles(), const std::vector<int>& triangle_refs = {});

}  // namespace proheart
