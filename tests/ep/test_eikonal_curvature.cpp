// The eikonal-diffusion (curvature) correction of the eikonal (ep/eikonal.h) against its
// analytic behaviour. With V the velocity tensor and D = d V / cv^2, the stretched coordinates
// u = V^(-1/2) x (ms) turn  sqrt(grad T^T V grad T) = 1 + div(D grad T)  into the isotropic
// |grad_u T| = 1 + (d / cv^2) lap_u T. One fixed-point pass evaluates the Laplacian on the plain
// map T = rho = |u| of a point source, whose lap_u is 2 / rho: the speed along every ray is
// divided by 1 + 2 d / (cv^2 rho), so between the stretched radii rho1 and rho2 the front
// arrives later by  2 d / cv^2 ln(rho2 / rho1)  than the plain eikonal's (exactly, were the
// plain map exact) (the fronts
// slow where they are convex, as an Aliev-Panfilov front does, c ~ cv - d kappa). A planar front
// (lap T = 0) keeps its speed.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "ep/eikonal.h"
#include "tetmesh/structured.h"

namespace proheart {
namespace {

Points fibres_along_x(const TetMesh& m) {
  Points F(m.tet_count(), 3);
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) F.row(t) << 1, 0, 0;
  return F;
}

Eigen::Index nearest_node(const TetMesh& m, const Vec3& x) {
  Eigen::Index best = 0;
  double d2 = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < m.point_count(); ++i) {
    const double e = (m.points.row(i).transpose() - x).squaredNorm();
    if (e < d2) d2 = e, best = i;
  }
  return best;
}

constexpr double kCv = 0.6, kCvAcross = 0.3, kD = 0.442;  // mm/ms, mm/ms, mm^2/ms

TEST(EikonalCurvature, PointSourceFrontsSlowByTheAnalyticDelay) {
  // A corner source in a box with fibres along x: the box's faces through the corner are planes
  // of symmetry of the ellipsoidal fronts, where the no-flux condition holds exactly.
  const TetMesh m = structured_box(Vec3::Zero(), Vec3(26, 14, 14), 0.5);
  EikonalParams p;
  p.cv_mm_per_ms = kCv;
  p.r = (kCvAcross / kCv) * (kCvAcross / kCv);
  p.fibres = fibres_along_x(m);
  p.sources = {{{static_cast<int>(nearest_node(m, Vec3::Zero()))}, 0.0}};
  const auto plain = eikonal_activation(m, p);
  p.curvature_mm2_per_ms = kD;
  const auto corrected = eikonal_activation(m, p);
  auto rho = [&](Eigen::Index i) {
    const Vec3 x = m.points.row(i).transpose();
    return std::hypot(x.x() / kCv, x.y() / kCvAcross, x.z() / kCvAcross);
  };
  // The extra delay, averaged over the nodes of a shell of stretched radius rho +- 1 ms (every
  // direction of the octant, so that the structured mesh's direction-dependent error of the
  // plain map averages out), between an inner and an outer shell (the outer one inside the box).
  auto shell_delay = [&](double r) {
    double sum = 0;
    int count = 0;
    for (Eigen::Index i = 0; i < m.point_count(); ++i)
      if (std::abs(rho(i) - r) < 1.0) {
        EXPECT_GE(corrected.activation_ms[i], plain.activation_ms[i]) << "node " << i;  // convex fronts only slow
        sum += corrected.activation_ms[i] - plain.activation_ms[i], ++count;
      }
    EXPECT_GT(count, 100);
    return sum / count;
  };
  for (const auto& [r1, r2] : {std::pair{10.0, 35.0}, std::pair{15.0, 35.0}}) {
    const double expected = 2 * kD / (kCv * kCv) * std::log(r2 / r1);
    const double delay = shell_delay(r2) - shell_delay(r1);
    // Measured: 19% below the analytic delay on this 0.5 mm mesh (2-14% below at 1 mm): the
    // discrete Laplacian of the plain map, whose error depends on the direction, is biased low.
    EXPECT_GT(delay, 0.75 * expected) << "between stretched radii " << r1 << " and " << r2 << " ms";
    EXPECT_LT(delay, 1.05 * expected) << "between stretched radii " << r1 << " and " << r2 << " ms";
  }
  for (Eigen::Index i = 0; i < m.point_count(); ++i) ASSERT_GE(corrected.activation_ms[i], 0);
}

TEST(EikonalCurvature, PlanarFrontKeepsItsSpeed) {
  const TetMesh m = structured_box(Vec3::Zero(), Vec3(26, 6, 6), 0.5);
  EikonalParams p;
  p.cv_mm_per_ms = kCv;
  p.r = 0.25;
  p.fibres = fibres_along_x(m);
  std::vector<int> face;
  for (Eigen::Index i = 0; i < m.point_count(); ++i)
    if (m.points(i, 0) < 1e-9) face.push_back(static_cast<int>(i));
  p.sources = {{face, 0.0}};
  p.curvature_mm2_per_ms = kD;
  const auto R = eikonal_activation(m, p);
  // Between x = 6 and x = 18 (away from the source face and the far face, where the front
  // crosses a no-flux wall and bends): exactly cv, at every node of both cross-sections.
  for (Eigen::Index i = 0; i < m.point_count(); ++i) {
    if (std::abs(m.points(i, 0) - 18) > 1e-9) continue;
    const Eigen::Index j = nearest_node(m, Vec3(6, m.points(i, 1), m.points(i, 2)));
    EXPECT_NEAR(R.activation_ms[i] - R.activation_ms[j], 12 / kCv, 1e-6);
  }
}

TEST(EikonalCurvature, RejectsANegativeOrNonFiniteDiffusivity) {
  const TetMesh m = structured_box(Vec3::Zero(), Vec3(2, 2, 2), 1);
  EikonalParams p;
  p.sources = {{{0}, 0.0}};
  for (double d : {-0.1, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    p.curvature_mm2_per_ms = d;
    EXPECT_THROW(eikonal_activation(m, p), InputError);
  }
}

}  // namespace
}  // namespace proheart
