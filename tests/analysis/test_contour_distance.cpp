// Sections of a surface by a slice plane and their distance to an expert contour, against the
// analytic circles of a sphere (analysis/contour_distance.h).

#include <gtest/gtest.h>

#include <cmath>

#include "analysis/contour_distance.h"
#include "core/error.h"
#include "image/image3.h"
#include "surface/marching_cubes.h"

namespace proheart {
namespace {

constexpr double kR = 20;  // sphere radius (mm)

// The sphere |x| = 20 mm as the marching-cubes surface of its signed distance on a 0.4 mm grid.
const TriMesh& sphere() {
  static const TriMesh s = [] {
    ImageGeometry g;
    const int n = 111;  // 44 mm wide
    g.dims = Vec3i(n, n, n);
    g.affine = Mat4::Identity();
    g.affine.block<3, 3>(0, 0) *= 0.4;
    g.affine.block<3, 1>(0, 3) = Vec3::Constant(-0.4 * (n - 1) / 2.0);
    Image3<float> f(g);
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) f(i, j, k) = static_cast<float>(kR - g.index_to_world(Vec3(i, j, k)).norm());
    return marching_cubes(f, 0.0f);
  }();
  return s;
}

// A circle of radius r about c in the plane of unit normal n, as a polygon of m vertices.
std::vector<Vec3> circle(const Vec3& c, const Vec3& n, double r, int m = 360) {
  const Vec3 u = n.unitOrthogonal(), v = n.cross(u);
  std::vector<Vec3> p;
  for (int k = 0; k < m; ++k) {
    const double a = 2 * kPi * k / m;
    p.push_back(c + r * (std::cos(a) * u + std::sin(a) * v));
  }
  return p;
}

}  // namespace

TEST(ContourDistance, ASphereCutByAPlaneIsItsCircle) {
  const TriMesh& s = sphere();
  for (const Vec3& n : {Vec3(0, 0, 1), Vec3(1, 1, 1).normalized(), Vec3(0.3, -0.8, 0.2).normalized()}) {
    const double h = 8;  // plane at 8 mm from the centre
    const PlaneSection sec = section_by_plane(s.V, s.F, h * n, n);
    const double r = std::sqrt(kR * kR - h * h);
    ASSERT_FALSE(sec.empty());
    EXPECT_NEAR(sec.length_mm, 2 * kPi * r, 0.005 * 2 * kPi * r);
    for (const auto& [a, b] : sec.segments) {
      EXPECT_NEAR((a - h * n).dot(n), 0.0, 1e-9);  // in the plane
      EXPECT_NEAR((a - h * n).norm(), r, 0.05);     // on the circle (marching cubes' error)
    }
    // An expert circle 1.5 mm outside: 1.5 mm both ways.
    const ContourDistance d = contour_distance(sec, circle(h * n, n, r + 1.5));
    EXPECT_TRUE(d.model_present);
    EXPECT_NEAR(d.expert_to_model_mm, 1.5, 0.05);
    EXPECT_NEAR(d.model_to_expert_mm, 1.5, 0.05);
    EXPECT_NEAR(d.mean_mm, 1.5, 0.05);
    EXPECT_NEAR(d.hausdorff_mm, 1.5, 0.08);
    EXPECT_NEAR(d.expert_length_mm, 2 * kPi * (r + 1.5), 0.01);
  }
}

TEST(ContourDistance, AShiftedCircleIsOnAverageTwoOverPiOfTheShiftAway) {
  // Two circles of one radius, centres d apart: a point at angle a on one is |d cos a| from the
  // other (to first order in d / r), so the mean distance is 2 d / pi and the largest d.
  const TriMesh& s = sphere();
  const Vec3 n(0, 0, 1);
  const PlaneSection sec = section_by_plane(s.V, s.F, Vec3(0, 0, 5), n);
  const double r = std::sqrt(kR * kR - 25), shift = 2;
  const ContourDistance d = contour_distance(sec, circle(Vec3(shift, 0, 5), n, r));
  EXPECT_NEAR(d.expert_to_model_mm, 2 * shift / kPi, 0.03);
  EXPECT_NEAR(d.model_to_expert_mm, 2 * shift / kPi, 0.03);
  EXPECT_NEAR(d.hausdorff_mm, shift, 0.05);
}

TEST(ContourDistance, APlaneThatMissesTheSurfaceHasNoModelContour) {
  const TriMesh& s = sphere();
  const PlaneSection sec = section_by_plane(s.V, s.F, Vec3(0, 0, 21), Vec3(0, 0, 1));
  EXPECT_TRUE(sec.empty());
  const ContourDistance d = contour_distance(sec, circle(Vec3(0, 0, 21), Vec3(0, 0, 1), 5));
  EXPECT_FALSE(d.model_present);
  EXPECT_THROW(contour_distance(sec, {Vec3::Zero(), Vec3::UnitX()}), InputError);
}

}  // namespace proheart
