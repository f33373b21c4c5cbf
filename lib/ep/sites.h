#pragma once
// Where activation starts and where tissue is changed: node/tet selections by sphere or label,
// the default early-activation sites (after Durrer et al. 1970) placed from the anatomy tags,
// and the pathologies of the seed (scar, slowed zone, RF lesion, bundle branch blocks).

#include <map>
#include <string>
#include <vector>

#include "ep/monodomain.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

/// Nodes within `radius_mm` of `center` (mm).
std::vector<int> nodes_in_sphere(const Points& points, const Vec3& center, double radius_mm);

/// Tets whose centroid is within `radius_mm` of `center`.
std::vector<int> tets_in_sphere(const TetMesh& mesh, const Vec3& center, double radius_mm);

/// Multiplies tet_scale (resized to #M ones if empty) by `factor` (>= 0; 0 = non-conducting
/// scar or ablation lesion, (0,1) = slowed) on the given tets.
void scale_conductivity(std::vector<double>& tet_scale, Eigen::Index tet_count,
                        const std::vector<int>& tets, double factor);

/// Tets whose label is in `labels` (labels: #M per-tet anatomical labels).
std::vector<int> tets_with_labels(const std::vector<int>& tet_labels, const std::vector<int>& labels);

/// An early-activation site: a stimulus and the ventricle it belongs to ("lv" or "rv").
struct ActivationSite {
  Stimulus stimulus;
  std::string side;
  Vec3 center;  ///< mm
};

struct DurrerSiteParams {
  double radius_mm = 6.0;        ///< each site: endocardial nodes within this radius of its centre
  double lv_onset_ms = 0.0;      ///< LV sites' onset
  double rv_onset_ms = 5.0;      ///< RV site's onset (Durrer: the RV starts ~5-10 ms later)
  double duration_ms = 4.0;
  double amplitude = 1.0;        ///< du/dt per model time unit
  /// World direction taken as anterior (NIfTI RAS+: +y). Only its component orthogonal to the
  /// LV axis and the septal direction matters; it decides which paraseptal site is anterior.
  Vec3 anterior_hint = Vec3(0, 1, 0);
};

/// Default early sites in the spirit of Durrer et al., placed geometrically from the LV and RV
/// endocardium node sets ("lv_endo", "rv_endo" triangles of `surfaces`; "base" optional):
///  - LV axis: the principal axis of the lv_endo nodes, pointing toward the "base" surface's
///    centroid (without a base surface: toward the wider end); height h in [0, 1] from the
///    apex (lowest lv_endo projection) to the base (highest); angle theta about the axis, 0 toward the septum
///    (the direction from the LV axis to the rv_endo centroid), +90 deg anterior.
///  - "lv_septal" (theta 0, h 0.5), "lv_anterior_paraseptal" (theta +45 deg, h 0.65: high
///    anterior), "lv_posterior_paraseptal" (theta -45 deg, h 0.35: a third from the apex),
///    "rv_anterior" (on rv_endo at theta +60 deg, h 0.5: near the anterior papillary muscle).
/// Each centre is the endocardial node nearest the target point (axis point at h + its wall
/// radius at theta); the site's nodes are that surface's nodes within radius_mm.
/// Throws InputError (field "surfaces/lv_endo" or "surfaces/rv_endo") if a surface is missing.
std::vector<ActivationSite> durrer_sites(const TetMesh& mesh,
                                         const std::map<std::string, Triangles>& surfaces,
                                         const DurrerSiteParams& params = {},
                                         const std::string& source = "model");

}  // namespace proheart
