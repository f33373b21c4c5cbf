#pragma once
// Myocardial fibre directions: rule-based (Bayer et al. 2012, "A novel rule-based algorithm for
// assigning myocardial fiber orientation to computational heart models", the LDRB method), and
// mapping of fibres given as a vector image (atlas or DTI).

#include <string>

#include "anatomy/atlas_alignment.h"
#include "anatomy/surface_tags.h"
#include "image/image3.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

struct LdrbParams {
  double alpha_endo_deg = 60;   ///< helix angle at the endocardium (degrees; + = right-handed helix)
  double alpha_epi_deg = -60;   ///< helix angle at the epicardium (degrees)
  double beta_endo_deg = 0;     ///< sheet angle at the endocardium (degrees)
  double beta_epi_deg = 0;      ///< sheet angle at the epicardium (degrees)
};

/// Laplace coordinates of the LDRB method, per mesh node (P1, Dirichlet, CHOLMOD).
struct LdrbFields {
  Eigen::VectorXd phi_lv;  ///< 1 on lv_endo, 0 on rv_endo and epi
  Eigen::VectorXd phi_rv;  ///< 1 on rv_endo, 0 on lv_endo and epi (zero without an RV)
  Eigen::VectorXd psi_ab;  ///< apico-basal: 0 at the apex, 1 on the base
};

/// Solves the LDRB Laplace problems on `mesh` with the tagged `surfaces` ("lv_endo" and "epi"
/// required; "rv_endo" and "base" used when present: without a base the apico-basal
/// coordinate is the normalised position along the LV long axis).
LdrbFields ldrb_fields(const TetMesh& mesh, const SurfaceMap& surfaces);

struct FibreField {
  Points fibres;  ///< #M by 3 unit fibre per tet
  Points sheets;  ///< #M by 3 unit sheet direction per tet (orthogonal to the fibre)
  Eigen::VectorXd transmural;  ///< #M transmural depth per tet: 0 at the endocardium, 1 at the epicardium
};

/// Rule-based fibres per tet. In each ventricle a local frame is built from the gradients of
/// the Laplace coordinates: e_t (transmural, endo -> epi), e_l (apico-basal, toward the base,
/// made orthogonal to e_t) and e_c = e_l x e_t (circumferential). The fibre is e_c rotated by
/// the helix angle alpha about e_t, f = cos(alpha) e_c + sin(alpha) e_l, with alpha linear in
/// the transmural depth from alpha_endo to alpha_epi. The LV frame spans the LV free wall and
/// the septum (depth 1 - phi_lv runs from the LV endocardium to the RV endocardium, so the
/// septal helix goes from +alpha_endo to -alpha_endo, as in Bayer's alpha_s); the RV frame spans
/// the RV free wall (depth 1 - phi_rv). The two frames are blended by
/// d = phi_rv / (phi_lv + phi_rv) with Bayer's bislerp (quaternion slerp after choosing, among
/// the frame's symmetric equivalents, the one closest to the other frame). Simplification:
/// Bayer's second bislerp between endo and epi frames is replaced by the helix angle varying
/// linearly inside one frame, which coincides when the frames' axes agree.
FibreField ldrb_fibres(const TetMesh& mesh, const SurfaceMap& surfaces, const LdrbParams& params = {});

/// Helix angle (degrees) of fibre f in the frame (e_c, e_l) of a point: atan2(f.e_l, f.e_c),
/// folded into (-90, 90] because f and -f are the same fibre.
double helix_angle_deg(const Vec3& f, const Vec3& e_circ, const Vec3& e_long);

/// Fibres from a vector image (an atlas's fibre field, or a DTI principal eigenvector), per tet.
/// The tet's centroid is mapped into the image's world frame by `mesh_to_image`; the vectors
/// of the 8 voxels around it are averaged as axes, not arrows (f and -f are one fibre): the
/// trilinear weights sum the unit tensors f f^T / |f|^2 of the non-zero, finite vectors and
/// the principal eigenvector is taken. Where all 8 are zero (the centroid at the border of the
/// image's myocardium) the nearest non-zero voxel within `search_voxels` gives the fibre. The
/// direction is then carried back to the mesh by the inverse map's linear part B =
/// mesh_to_image.A^-1 (a fibre is a material line: f_mesh = B f / |B f|; for rigid + scale this
/// is the rotation) and normalised.
struct VectorFibreParams {
  int search_voxels = 2;
};

struct VectorFibres {
  Points fibres;                ///< #M by 3, unit
  std::size_t interpolated = 0; ///< tets whose fibre came from the 8 voxels around the centroid
  std::size_t nearest = 0;      ///< tets whose fibre came from the nearest non-zero voxel
  /// Mean coherence of the averaged tensors, (l1 - l2) / (l1 + l2 + l3) in [0, 1] (1 = all
  /// 8 vectors parallel): low values mean the image's field varies at the voxel scale.
  double mean_coherence = 0;
};

/// Throws InputError(source, "vectors") if some tet finds no non-zero vector within reach,
/// naming how many and the first one's position: no zero or NaN fibre is ever returned.
VectorFibres map_vector_fibres(const TetMesh& mesh, const VectorImage3& vectors, const AffineMap& mesh_to_image,
                               const VectorFibreParams& params = {}, const std::string& source = "vectors");

/// Sheet directions for fibres that came from elsewhere (a vector image): LDRB's sheet direction
/// (transmural at beta = 0) of `mesh` with its tagged `surfaces` ("lv_endo", "epi" needed),
/// made orthogonal to each fibre and normalised; where it is (nearly) parallel to the fibre,
/// any unit normal to the fibre.
Points sheets_for_fibres(const TetMesh& mesh, const SurfaceMap& surfaces, const Points& fibres,
                         const LdrbParams& params = {});

/// The voxels with a non-zero, finite vector, as a mask (to align a vector image without
/// zones to a mesh).
Mask3 vector_support(const VectorImage3& vectors);

}  // namespace proheart
