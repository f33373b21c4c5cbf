#pragma once
// A conforming tetrahedral mesh of the voxels of a mask: each voxel cube split into the six
// Kuhn (Freudenthal) tetrahedra around its main diagonal, nodes shared between voxels. The
// boundary is the exact union of the voxel cubes, so volumes and surfaces are known exactly:
// a reference mesh for tests and a fallback mesher that never fails.

#include "image/image3.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

/// Tetrahedra filling the nonzero voxels of `mask`, in the mask's world frame (mm). Voxel
/// (i,j,k) is the cube of index-space corners (i±0.5, j±0.5, k±0.5). 6 tets per voxel, all
/// positively oriented (also for an affine with negative determinant). If `voxel_of_tet` is not
/// null it receives, per tet, the linear index of its voxel.
TetMesh tet_mesh_from_voxels(const Mask3& mask, std::vector<std::size_t>* voxel_of_tet = nullptr);

}  // namespace proheart
