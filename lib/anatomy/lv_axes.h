#pragma once
// The LV long axis, apex, base and RV insertion points of a tagged heart mesh.

#include "anatomy/surface_tags.h"
#include "core/types.h"

namespace proheart {

struct LvAxes {
  Vec3 base_center = Vec3::Zero();  ///< centre of the LV base (mm): the LV endocardium's basal rim
  Vec3 axis = Vec3::UnitZ();        ///< unit long axis, pointing from base to apex
  Vec3 apex_epi = Vec3::Zero();     ///< epicardial apex (mm): the myocardium's farthest point along axis
  Vec3 apex_endo = Vec3::Zero();    ///< endocardial apex (mm): the LV cavity's farthest point
  double length_mm = 0;             ///< base_center to apex_epi along the axis (mm)
  double endo_length_mm = 0;        ///< base_center to apex_endo along the axis (mm)
  bool has_rv = false;
  /// Unit vector perpendicular to the axis, from the axis toward the RV (septum side): toward
  /// the RV cavity's centroid when the model has an "rv_endo", else the anatomical prior
  /// kSeptumPriorRas made perpendicular to the axis (septum_from_prior).
  Vec3 rv_direction = Vec3::UnitX();
  /// True when rv_direction comes from kSeptumPriorRas (an LV-only model), not from an RV.
  bool septum_from_prior = false;
  /// Unit anterior direction perpendicular to the axis: rv_direction x axis (a normal heart,
  /// seen from the apex with anterior up, has the RV on the left).
  Vec3 anterior = Vec3::UnitY();
  bool has_insertions = false;
  /// RV insertions (mm): the anterior and inferior angular ends of the RV cavity around the LV
  /// axis at mid level (the middle fifth of the LV cavity's length), where the RV free wall
  /// joins the septum.
  Vec3 anterior_insertion = Vec3::Zero();
  Vec3 inferior_insertion = Vec3::Zero();
  double inertia_ratio = 0;  ///< largest / middle principal variance of the LV endocardium (> 1.2: elongated)

  /// Axial coordinate of p (mm from the base centre toward the apex).
  double axial(const Vec3& p) const { return (p - base_center).dot(axis); }
  /// Angle of p about the axis (degrees, [0, 360)), 0 at the anterior insertion (or at the
  /// anterior direction without insertions), increasing counter-clockwise seen from the apex
  /// (toward the septum).
  double angle_deg(const Vec3& p) const;
  /// Distance of p from the axis (mm).
  double radial(const Vec3& p) const { return ((p - base_center) - axial(p) * axis).norm(); }
};

/// Where the septum lies when a model has no RV (an LV-only model, e.g. from short-axis cine
/// contours that outline the LV alone): the RV sits to the patient's right of the LV and in
/// front of it, so the direction from the LV axis to the septum is taken as Right + Anterior in
/// the NIfTI world frame (RAS+, image_io.h), made perpendicular to the long axis. It holds for a
/// model in scanner coordinates of a heart in its usual position (checked on the Sunnybrook
/// cine, whose RV lies along it as seen by eye on its mid slices: not measured as an angle); a model in another frame (a phantom's local
/// frame, a flipped image) gets a septum as wrong as its frame, which the anatomy summary
/// reports ("septum": "prior").
inline const Vec3 kSeptumPriorRas = Vec3(1, 1, 0).normalized();

enum class AxisMethod {
  inertia,    ///< principal axis of the LV endocardium's area distribution (as the seed)
  base_apex,  ///< from the base centre to the endocardial apex
};

/// Computes the axes from the tagged surfaces (needs "lv_endo"; "epi", "rv_endo" refine them;
/// without "rv_endo" the septum is the prior kSeptumPriorRas).
/// Throws InputError (field "lv_endo") if there is no LV endocardium.
LvAxes compute_lv_axes(const Points& points, const SurfaceMap& surfaces,
                       AxisMethod method = AxisMethod::inertia);

}  // namespace proheart
