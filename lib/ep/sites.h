#pragma once
// Where activation starts and where tissue is changed: node/tet selections by sphere or label,
// the default early-activation sites (after Durrer et al. 1970) placed from the anatomy tags,
// and the pathologies of the seed (scar, slowed zone, RF lesion, bundle branch blocks).

#include <map>
#include <string>
#include <vector>

#include "anatomy/lv_axes.h"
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
  /// ... and at least this many (the nearest ones): on a coarse mesh a site of one or two nodes
  /// cannot drive the diffusive load of its neighbours (source-sink mismatch) and the
  /// Aliev-Panfilov front starts late or not at all.
  int min_nodes = 8;
  double lv_onset_ms = 0.0;      ///< LV sites' onset
  double rv_onset_ms = 5.0;      ///< RV site's onset (Durrer: the RV starts ~5-10 ms later)
  double duration_ms = 4.0;
  double amplitude = 1.0;        ///< du/dt per model time unit
};

/// Default early sites in the spirit of Durrer et al., placed from the anatomy's LV axes
/// (anatomy/lv_axes.h: base centre, endocardial apex, septal direction toward the RV, anterior
/// = rv_direction x axis) on the LV and RV endocardium nodes ("lv_endo", "rv_endo" triangles of
/// `surfaces`). Height h in [0, 1] from the endocardial apex (0) to the base centre (1) along the
/// axis; angle theta about the axis, 0 toward the septum, +90 deg anterior:
///  - "lv_septal" (theta 0, h 0.5), "lv_anterior_paraseptal" (theta +45 deg, h 0.65: high
///    anterior), "lv_posterior_paraseptal" (theta -45 deg, h 0.35: a third from the apex),
///    "rv_anterior" (on rv_endo at theta +60 deg, h 0.5: near the anterior papillary muscle).
/// Each centre is the endocardial node nearest the target (height and angle); the site's nodes
/// are that surface's nodes within radius_mm, or its min_nodes nearest if those are fewer.
/// An LV-only model (no "rv_endo" surface, e.g. from short-axis contours of the LV alone) gets
/// the three LV sites, the septum from the axes' anatomical prior (lv_axes.h, kSeptumPriorRas).
/// Throws InputError (field "surfaces/lv_endo" or "surfaces/rv_endo") if lv_endo is missing,
/// or if the model has an rv_endo but the axes have no RV direction.
std::vector<ActivationSite> durrer_sites(const TetMesh& mesh, const SurfaceMap& surfaces,
                                         const LvAxes& axes, const DurrerSiteParams& params = {},
                                         const std::string& source = "model");

/// The same with the axes computed by compute_lv_axes (AxisMethod::inertia) from `surfaces`.
std::vector<ActivationSite> durrer_sites(const TetMesh& mesh, const SurfaceMap& surfaces,
                                         const DurrerSiteParams& params = {},
                                         const std::string& source = "model");

}  // namespace proheart
