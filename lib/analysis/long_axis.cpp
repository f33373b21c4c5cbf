#include "analysis/long_axis.h"

#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "core/error.h"

namespace proheart {

LongAxis lv_long_axis(const Points& P, const CavityTopology& lv) {
  PROHEART_REQUIRE(!lv.loops.empty(), "", "lv_endo",
                   "the LV endocardium is a closed surface: expected it open at the base (at "
                   "least one boundary loop) to find the base of the long axis");
  const TriMesh closed = closed_cavity(P, lv);
  const SolidMoments m = solid_moments(closed.V, closed.F);
  Eigen::SelfAdjointEigenSolver<Mat3> eig(m.covariance);
  const Eigen::Vector3d ev = eig.eigenvalues();  // increasing
  // Base centre: mean of all boundary-loop vertices.
  Vec3 base = Vec3::Zero();
  std::size_t nb = 0;
  for (const auto& loop : lv.loops)
    for (int v : loop) {
      base += P.row(v).transpose();
      ++nb;
    }
  base /= static_cast<double>(nb);
  // The principal axis closest to the base -> centroid direction: the axis of least inertia of
  // a prolate LV, and still the symmetry axis of a cavity truncated above its equator (where
  // that axis has the smallest second moment).
  const Vec3 to_centroid = m.centroid - base;
  PROHEART_REQUIRE(to_centroid.norm() > 0, "", "lv_endo", "the base centre coincides with the cavity centroid");
  int best = 2;
  for (int k = 0; k < 3; ++k)
    if (std::abs(eig.eigenvectors().col(k).dot(to_centroid)) > std::abs(eig.eigenvectors().col(best).dot(to_centroid)))
      best = k;
  for (int k = 0; k < 3; ++k)
    PROHEART_REQUIRE(k == best || std::abs(ev(k) - ev(best)) > 1e-9 * ev(2), "", "lv_endo",
                     "the LV cavity has no distinct long axis (second moments " << ev.transpose() << " mm^2)");
  Vec3 d = eig.eigenvectors().col(best).normalized();
  if ((base - m.centroid).dot(d) > 0) d = -d;  // base on the negative side: d points to the apex
  double s_apex = -std::numeric_limits<double>::infinity();
  for (Eigen::Index f = 0; f < lv.surface.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      s_apex = std::max(s_apex, (P.row(lv.surface(f, k)).transpose() - m.centroid).dot(d));
  const double s_base = (base - m.centroid).dot(d);
  LongAxis a;
  a.origin = m.centroid;
  a.direction = d;
  a.base_point = m.centroid + s_base * d;
  a.apex_point = m.centroid + s_apex * d;
  a.length_mm = s_apex - s_base;
  PROHEART_REQUIRE(a.length_mm > 0, "", "lv_endo", "degenerate base-apex length");
  return a;
}

double rotation_about_axis_deg(const LongAxis& axis, const Vec3& p_ref, const Vec3& p) {
  const Vec3 d = axis.direction;
  Vec3 r0 = p_ref - axis.origin;
  r0 -= r0.dot(d) * d;
  Vec3 r1 = p - axis.origin;
  r1 -= r1.dot(d) * d;
  if (r0.squaredNorm() == 0 || r1.squaredNorm() == 0) return std::numeric_limits<double>::quiet_NaN();
  return std::atan2(d.dot(r0.cross(r1)), r0.dot(r1)) * 180.0 / M_PI;
}

}  // namespace proheart
