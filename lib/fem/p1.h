#pragma once
// Linear (P1) tetrahedral finite elements: shape-function gradients, volumes, mass matrices and
// the anisotropic diffusion stiffness of the monodomain / heat equation.
//
// Conventions: lengths in mm; a tet's local shape functions N0..N3 are the barycentric
// coordinates of its vertices tets(t, 0..3); grad N_i is constant on the tet (mm^-1).
// Matrices are Eigen::SparseMatrix<double> (column-major, compressed, symmetric).

#include <string>
#include <vector>

#include <Eigen/Sparse>

#include "tetmesh/tet_mesh.h"

namespace proheart {

using SparseMatrix = Eigen::SparseMatrix<double>;
using SparseMatrixRM = Eigen::SparseMatrix<double, Eigen::RowMajor>;

/// Per-tet geometry of a P1 mesh.
struct P1Geometry {
  std::vector<double> volume;                    ///< #M volumes (mm^3), all > 0
  std::vector<Eigen::Matrix<double, 4, 3>> grad; ///< #M: row i = grad N_i (mm^-1)
};

/// Volumes and shape-function gradients of every tet. A tet whose signed volume is not positive
/// (inverted), or below `flat_tolerance` times the cube of its longest edge (flat: its
/// gradients are meaningless), is an InputError naming `source`, field "tets[i]" and its
/// vertices. Slivers above that tolerance are accepted: they raise the stiffness and lower the
/// explicit stability bound, which the integrators compute from the assembled matrices.
P1Geometry p1_geometry(const TetMesh& mesh, const std::string& source = "mesh",
                       double flat_tolerance = 1e-10);

/// Lumped (row-sum) mass: #N vector, m_i = sum over tets containing i of volume/4 (mm^3).
Eigen::VectorXd lumped_mass(const TetMesh& mesh, const P1Geometry& geo);

/// Consistent mass M_ij = integral N_i N_j (mm^3): volume/10 on the diagonal, volume/20 off it.
SparseMatrix consistent_mass(const TetMesh& mesh, const P1Geometry& geo);

/// Anisotropic diffusion tensor of a tet: D = scale * d0 * (r I + (1 - r) f f^T).
struct Conductivity {
  double d0 = 1.0;  ///< longitudinal (along-fibre) diffusivity, caller's units (mm^2 per time unit)
  double r = 1.0;   ///< transverse/longitudinal ratio, in [0, 1]; 1 = isotropic
  /// #M by 3 unit fibre per tet, or empty (then r must be 1: isotropic). A zero, non-finite or
  /// non-unit (|f| differs from 1 by more than 1e-3) fibre is an InputError naming the tet.
  Points fibres;
  /// #M per-tet multipliers >= 0 (scar, slowed zones, ablation lesions: 0 = non-conducting), or
  /// empty (all 1).
  std::vector<double> tet_scale;
};

/// Stiffness K_ij = integral grad N_i . D grad N_j (units of d0 times mm): symmetric positive
/// semi-definite, constants in its null space, so M du/dt = -K u is div(D grad u) with
/// zero-flux boundaries. Throws InputError (source, "fibres[t]" / "tet_scale[t]" / "r" / "d0").
SparseMatrix anisotropic_stiffness(const TetMesh& mesh, const P1Geometry& geo,
                                   const Conductivity& cond, const std::string& source = "mesh");

/// The 3x3 tensor D of tet t (as used by anisotropic_stiffness, without validation).
Mat3 diffusion_tensor(const Conductivity& cond, Eigen::Index t);

}  // namespace proheart
