#pragma once
// Structured tetrahedral meshes of a box (or thin slab): each hexahedral cell of a regular grid
// is split into 6 positively oriented tetrahedra around its main diagonal (Kuhn/Freudenthal
// split), which is conforming across cells. Useful for convergence studies and cables.

#include "tetmesh/tet_mesh.h"

namespace proheart {

struct StructuredBoxParams {
  Vec3 origin = Vec3::Zero();      ///< corner of the box with the smallest coordinates (mm)
  Vec3i cells = Vec3i(1, 1, 1);    ///< number of cells along x, y, z (each >= 1)
  Vec3 spacing = Vec3(1, 1, 1);    ///< cell size along x, y, z (mm, each > 0)
};

/// Box mesh [origin, origin + cells*spacing]. Points are numbered i + (nx+1)*(j + (ny+1)*k)
/// for grid index (i, j, k), so point (i,j,k) is at origin + (i*hx, j*hy, k*hz).
/// #points = (nx+1)(ny+1)(nz+1), #tets = 6 nx ny nz, every tet positively oriented.
/// Throws InputError (field "cells" or "spacing") for non-positive values.
TetMesh structured_box(const StructuredBoxParams& params);

/// Box of the given size (mm) with cells of about `h` mm: cells = max(1, round(size / h)) per
/// axis, spacing = size / cells. Throws InputError for non-positive size or h.
TetMesh structured_box(const Vec3& origin, const Vec3& size, double h);

/// Index of grid point (i, j, k) in a mesh made by structured_box with `cells`.
inline Eigen::Index structured_index(const Vec3i& cells, int i, int j, int k) {
  return static_cast<Eigen::Index>(i) +
         static_cast<Eigen::Index>(cells.x() + 1) *
             (static_cast<Eigen::Index>(j) + static_cast<Eigen::Index>(cells.y() + 1) * k);
}

}  // namespace proheart
