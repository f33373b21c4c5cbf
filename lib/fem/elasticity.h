#pragma once
// Linear elasticity on P1 tetrahedra: a transversely isotropic material whose axis of symmetry
// is each tet's fibre, its 3N by 3N stiffness, the nodal forces of an active fibre stress, and
// the corotational (per-tet rotation removed) internal forces for large rotations.
//
// Conventions: lengths mm, stresses and moduli kPa, so forces are kPa mm^2 = mN and stiffness
// entries kPa mm = mN/mm. Degrees of freedom are interleaved: dof 3 i + a is component a (x, y,
// z) of node i. Voigt order of stresses and strains: (xx, yy, zz, yz, xz, xy) with engineering
// shear strains (gamma = 2 eps), so sigma = C eps with C a symmetric 6 by 6 matrix.
// The internal force of a displacement u is K u; the equilibrium K u = F_ext; an active stress
// sigma_a (f f^T) adds the load -integral(sigma_a f f^T grad N_i) to F_ext (a positive,
// tensile sigma_a shortens a free fibre).

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "fem/p1.h"

namespace proheart {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

/// Transversely isotropic linear elastic material in the fibre frame (f, s, n): f is the axis
/// of symmetry, (s, n) the isotropic transverse plane. Defaults: a myocardium twice as stiff
/// along the fibre as across it and nearly incompressible, as the seed's "Lamé coefficients
/// chosen to partly represent the incompressibility" (its fig. 7); moduli of the order of the
/// linearised passive myocardium (tens of kPa).
struct TransverselyIsotropicMaterial {
  double E_along_kPa = 60.0;   ///< Young's modulus along the fibre (kPa, > 0)
  double E_across_kPa = 30.0;  ///< Young's modulus in the transverse plane (kPa, > 0)
  double nu_across = 0.45;     ///< Poisson ratio in the transverse plane (nu_sn)
  /// Poisson ratio nu_fs: transverse contraction under a fibre stretch (strain_s = -nu_fs
  /// strain_f); nu_sf = nu_fs E_across / E_along.
  double nu_along = 0.45;
  /// Shear modulus of the planes containing the fibre (G_fs = G_fn, kPa); <= 0 means
  /// E_across / (2 (1 + nu_across)), the isotropic value of the transverse plane.
  double G_along_kPa = 0.0;
};

/// Isotropic material (E, nu) as a TransverselyIsotropicMaterial.
TransverselyIsotropicMaterial isotropic_material(double E_kPa, double nu);

/// The 6 by 6 elasticity matrix C (kPa) in the fibre frame (Voigt order f, s, n, sn, fn, fs),
/// the inverse of the compliance built from the engineering constants. Throws InputError
/// (source, field "E_along_kPa", "nu_across", ...) if a modulus is not positive or the
/// compliance is not positive definite (the material would be unstable: e.g. nu_across >= 1 or
/// 1 - nu_across - 2 nu_along nu_sf <= 0).
Mat6 elasticity_matrix_fibre_frame(const TransverselyIsotropicMaterial& m,
                                   const std::string& source = "material");

/// C rotated to world axes for a unit fibre `f` (any orthonormal completion (s, n) gives the
/// same matrix: the transverse plane is isotropic).
Mat6 elasticity_matrix_world(const Mat6& C_fibre, const Vec3& f);

/// C (6 by 6, kPa) given in the orthonormal frame whose axes are the columns of `Q` (world
/// components, det Q = +1), rotated to world axes: C_world = M C M^T with M the 6 by 6 Bond
/// stress matrix of Q (sigma_world = Q sigma Q^T in Voigt form).
Mat6 elasticity_matrix_rotated(const Mat6& C_frame, const Mat3& Q);

/// The rotation R (det R = +1) of the polar decomposition F = R S of a 3 by 3 deformation
/// gradient, to ~1e-15 (tested within 1e-12 of the SVD's): scaled Newton iterations R <- (g R + R^-T / g) / 2 when
/// det F > 0, else (and if Newton does not converge) Eigen's JacobiSVD F = U Sigma V^T with
/// R = U V^T, the last column of U (smallest singular value) flipped if det(U V^T) = -1.
/// `inverted` (if given) is set to det F <= 0.
Mat3 polar_rotation(const Mat3& F, bool* inverted = nullptr);

struct ElasticityParams {
  TransverselyIsotropicMaterial material;
  /// #M by 3 unit fibre per tet, or empty: then the material must be isotropic
  /// (E_along = E_across, nu_along = nu_across and G_along <= 0), else InputError ("fibres").
  /// A zero, non-finite or non-unit (|f| off 1 by more than 1e-3) fibre is an InputError naming the tet.
  Points fibres;
  /// #M per-tet stiffness multipliers > 0 (a stiff scar), or empty (all 1).
  std::vector<double> tet_scale;
};

/// 12 by 12 element stiffness B^T C B vol (kPa mm) of one tet with shape-function gradients
/// `grad` (row i = grad N_i, mm^-1), volume `volume` (mm^3) and world elasticity matrix `C`.
/// Local dofs 3 a + c (vertex a, component c).
Mat12 element_stiffness(const Eigen::Matrix<double, 4, 3>& grad, double volume, const Mat6& C);

/// The assembled 3N by 3N stiffness: symmetric positive semi-definite, its null space exactly
/// the six rigid motions (three translations, three infinitesimal rotations) on any connected
/// mesh. Throws InputError naming `source` and the field for bad fibres or parameters.
SparseMatrix elastic_stiffness(const TetMesh& mesh, const P1Geometry& geo,
                               const ElasticityParams& params, const std::string& source = "mesh");

/// Adds to `F` (3N, mN) the nodal loads of a per-tet active stress sigma_t f_t f_t^T (kPa):
/// F_i -= vol_t sigma_t (f_t . grad N_i) f_t. `sigma_kPa` has #M entries; `fibres` #M unit rows.
/// With `rotations` (#M, from CorotationalElasticity) the fibre is the rotated R_t f_t and the
/// gradients the rotated R_t grad N_i (the stress acts along the fibre in its current direction).
void add_active_stress_forces(const TetMesh& mesh, const P1Geometry& geo, const Points& fibres,
                              const std::vector<double>& sigma_kPa, Eigen::VectorXd& F,
                              const std::vector<Mat3>* rotations = nullptr);

/// Corotational linear elasticity: per tet, the rotation R of the deformation gradient
/// F = I + sum_i u_i grad N_i^T (polar decomposition F = R S, det R = +1) is removed before the
/// linear law, so a rigid motion of any size gives no force:
///   f_t = R K_t (R^T x_t - X_t),  x = X + u (element vectors of 12).
/// The element matrices are computed once (memory: 144 doubles per tet). `mesh` and `geo` are
/// referenced, not copied: they must outlive the object. internal_forces allocates nothing once
/// `f` and `rotations` have their sizes (about 0.3 us per tet on one core).
class CorotationalElasticity {
 public:
  CorotationalElasticity(const TetMesh& mesh, const P1Geometry& geo, const ElasticityParams& params,
                         const std::string& source = "mesh");

  /// Internal forces f (3N, mN) of the displacement `u` (3N, mm), and the per-tet rotations
  /// (resized to #M). A tet whose deformation gradient has det <= 0 (inverted) is counted in
  /// `inverted` (if given) and uses the rotation of its polar decomposition with the sign fixed.
  void internal_forces(const Eigen::VectorXd& u, Eigen::VectorXd& f, std::vector<Mat3>& rotations,
                       long* inverted = nullptr) const;

  /// The assembled rest stiffness (as elastic_stiffness): the tangent at u = 0.
  const SparseMatrix& rest_stiffness() const { return K0_; }

  /// out = sum_t R_t K_t R_t^T v (3N, mN, for `v` 3N mm): the rotated ("warped") stiffness of
  /// the rotations of internal_forces (#M), applied without assembling it; symmetric positive
  /// semi-definite, the corotational tangent without the variation of R. `out` is resized.
  void apply_rotated_stiffness(const std::vector<Mat3>& rotations, const Eigen::VectorXd& v,
                               Eigen::VectorXd& out) const;

 private:
  const TetMesh* mesh_;
  const P1Geometry* geo_;
  std::vector<Mat12> Ke_;
  SparseMatrix K0_;
};

/// Adds to `F` (3N, mN) the nodal forces of a uniform pressure `p_kPa` on the triangles `tris`
/// at positions `X` (#N by 3, mm; pass the current configuration for a follower load): each
/// triangle adds p A n / 3 to each of its vertices, n its unit normal along (v1-v0) x (v2-v0).
/// For a closed surface oriented out of a cavity (the TriMesh convention) this is p dV/dx, V the
/// enclosed volume: the pressure pushes the wall outward. (A heart model's endocardium is
/// oriented into its cavity: use the closed cavity of lib/analysis, which is flipped.)
void add_pressure_forces(const Points& X, const Triangles& tris, double p_kPa, Eigen::VectorXd& F);

/// Solves K u = F for a free (unsupported) body under a self-equilibrated load `F` (3N, mN;
/// zero net force and moment, as pressure on a closed surface or an active stress), `K` 3N by
/// 3N from elastic_stiffness. The six rigid modes are removed by the constraints
/// sum_i m_i u_i = 0 and sum_i m_i (X_i - c) x u_i = 0 (m the lumped mass, c its centroid),
/// which is what Lagrange multipliers on those constraints give: K is factored (CHOLMOD) with
/// three nodes held by six statically determinate supports (3-2-1: no reaction for an
/// equilibrated load), then the rigid part of the solution is projected out. Returns u (3N, mm).
/// `residual` (if given) gets |K u - F| / |F|, which is the load's imbalance.
Eigen::VectorXd solve_free_body(const TetMesh& mesh, const P1Geometry& geo, const SparseMatrix& K,
                                const Eigen::VectorXd& F, double* residual = nullptr);

/// Removes from `u` (3N, mm) its rigid part: u <- u - G c with G the six rigid modes
/// (translations, rotations about the lumped-mass centroid) and c making the result
/// lumped-mass orthogonal to G.
void remove_rigid_motion(const TetMesh& mesh, const P1Geometry& geo, Eigen::VectorXd& u);

/// Number of tets whose deformed signed volume (at points X + u, `u` 3N mm) is <= 0, and the
/// smallest ratio deformed/rest volume (through `min_ratio`, if given).
long count_inverted_tets(const TetMesh& mesh, const P1Geometry& geo, const Eigen::VectorXd& u,
                         double* min_ratio = nullptr);

}  // namespace proheart
