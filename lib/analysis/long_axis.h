#pragma once
// The LV long axis from the inertia of the closed LV cavity (Sermesant's thesis, section 4.2.2),
// and the cylindrical measures around it: axial level, distance to the axis, rotation.

#include <array>
#include <string>

#include "analysis/cavity_volume.h"
#include "core/types.h"

namespace proheart {

/// A fixed long axis (computed once, at end-diastole, and used for the whole sequence).
struct LongAxis {
  Vec3 origin = Vec3::Zero();         ///< cavity centroid (mm), on the axis
  Vec3 direction = Vec3::UnitZ();     ///< unit vector from base to apex
  Vec3 base_point = Vec3::Zero();     ///< base centre (mean of the boundary-loop vertices) projected on the axis (mm)
  Vec3 apex_point = Vec3::Zero();     ///< projection on the axis of the endocardial vertex farthest from the base (mm)
  double length_mm = 0;               ///< base-apex length |apex_point - base_point| (mm)

  /// Normalised axial coordinate: 0 at the base plane, 1 at the endocardial apex (may fall
  /// outside [0, 1], e.g. for epicardial points beyond the endocardial apex).
  double axial(const Vec3& p) const { return (p - base_point).dot(direction) / length_mm; }
  /// Distance of p to the axis line (mm).
  double radius(const Vec3& p) const {
    const Vec3 d = p - origin;
    return (d - d.dot(direction) * direction).norm();
  }
  /// Unit radial direction at p (from the axis to p, perpendicular to it); zero on the axis.
  Vec3 radial(const Vec3& p) const {
    const Vec3 d = p - origin;
    const Vec3 r = d - d.dot(direction) * direction;
    const double n = r.norm();
    return n > 0 ? Vec3(r / n) : Vec3::Zero();
  }
};

/// The long axis of the LV cavity closed by its base caps at positions `P` (#N by 3, mm): a
/// principal axis of inertia of the solid cavity (eigenvector of its VOLUME second-moment
/// matrix: a volume inertia, so the result does not depend on how the surface is triangulated),
/// namely the one most aligned with the direction from the base centre (mean of the
/// boundary-loop vertices) to the cavity centroid. For a prolate LV that is the axis of least
/// inertia (largest second moment). It passes through the cavity centroid and is oriented from
/// the base toward the apex. Throws InputError if the surface has no boundary loop (no base) or
/// the chosen eigenvalue is degenerate (within 1e-9 relative: no distinct axis).
LongAxis lv_long_axis(const Points& P, const CavityTopology& lv);

/// Rotation (degrees, in (-180, 180]) about the axis of the point that moved from `p_ref` to
/// `p`. Sign: counter-clockwise seen from the apex is positive, i.e. right-handed about the
/// axis direction base -> apex (that direction points toward an observer at the apex).
/// Returns NaN if either point lies on the axis.
double rotation_about_axis_deg(const LongAxis& axis, const Vec3& p_ref, const Vec3& p);

/// Level (0 base, 1 equator, 2 apex) of a normalised axial coordinate: 0 if xi < bounds[0],
/// 1 if xi < bounds[1], else 2 (points above the base plane count as base, points beyond the
/// apex as apex).
inline int level_of(double xi, const std::array<double, 2>& bounds) {
  return xi < bounds[0] ? 0 : (xi < bounds[1] ? 1 : 2);
}

inline const std::array<std::string, 3>& level_names() {
  static const std::array<std::string, 3> names{"base", "equator", "apex"};
  return names;
}

}  // namespace proheart
