// Taubin smoothing on a voxelised sphere: volume kept within 1 % of the unsmoothed surface's,
// distance to the true sphere reduced.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "surface/marching_cubes.h"
#include "surface/smoothing.h"
#include "surface/surface_measures.h"

namespace proheart {
namespace {


struct SphereMesh {
  TriMesh mesh;
  Vec3 centre;
  double radius;
};

SphereMesh voxelised_sphere(double radius_mm, double h_mm) {
  const int n = static_cast<int>(std::ceil(2 * radius_mm / h_mm)) + 4;
  Mask3 m(ImageGeometry::axis_aligned(Vec3i(n, n, n), Vec3::Constant(h_mm), Vec3(-5.0, 3.0, 7.0)));
  const Vec3 c = m.index_to_world(Vec3::Constant((n - 1) / 2.0 + 0.17));
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) m(i, j, k) = (m.index_to_world(Vec3(i, j, k)) - c).norm() < radius_mm;
  return {marching_cubes(m), c, radius_mm};
}

double mean_distance(const TriMesh& m, const Vec3& c, double r) {
  double s = 0;
  for (Eigen::Index v = 0; v < m.vertex_count(); ++v) s += std::abs((Vec3(m.V.row(v)) - c).norm() - r);
  return s / static_cast<double>(m.vertex_count());
}

TEST(TaubinSmoothing, VoxelisedSphereKeepsItsVolumeAndGetsCloserToTheSphere) {
  for (double h : {1.0, 0.5}) {
    SphereMesh s = voxelised_sphere(10.0, h);
    const double v0 = signed_volume(s.mesh), d0 = mean_distance(s.mesh, s.centre, s.radius);
    const double a0 = surface_area(s.mesh);
    const TopologyReport t0 = check_topology(s.mesh);
    TriMesh smooth = s.mesh;
    taubin_smooth(smooth, TaubinParams{});
    const double v1 = signed_volume(smooth), d1 = mean_distance(smooth, s.centre, s.radius);
    const double a1 = surface_area(smooth), exact_area = 4 * kPi * 100.0, exact_vol = 4.0 / 3.0 * kPi * 1000.0;
    std::printf("h=%.2f mm: volume %.2f -> %.2f mm^3 (%.3f %%; exact %.2f), mean distance to sphere %.4f -> %.4f mm, "
                "area error %.2f %% -> %.2f %%\n",
                h, v0, v1, 100 * (v1 / v0 - 1), exact_vol, d0, d1, 100 * (a0 / exact_area - 1),
                100 * (a1 / exact_area - 1));
    EXPECT_LT(std::abs(v1 / v0 - 1), 0.01);
    EXPECT_LT(d1, d0);
    EXPECT_LT(std::abs(a1 / exact_area - 1), std::abs(a0 / exact_area - 1));
    EXPECT_EQ(smooth.F, s.mesh.F);
    const TopologyReport t1 = check_topology(smooth);
    EXPECT_EQ(t1.euler, t0.euler);
    EXPECT_TRUE(t1.watertight());
  }
}

TEST(TaubinSmoothing, ZeroIterationsChangeNothingAndBadParametersAreInputErrors) {
  SphereMesh s = voxelised_sphere(3.0, 1.0);
  TriMesh m = s.mesh;
  taubin_smooth(m, TaubinParams{0.5, -0.53, 0});
  EXPECT_EQ(m.V, s.mesh.V);
  EXPECT_THROW(taubin_smooth(m, TaubinParams{0.0, -0.53, 5}), InputError);
  EXPECT_THROW(taubin_smooth(m, TaubinParams{0.5, -0.4, 5}), InputError);
  EXPECT_THROW(taubin_smooth(m, TaubinParams{0.5, -0.53, -1}), InputError);
  m.F(0, 0) = -1;
  EXPECT_THROW(taubin_smooth(m, TaubinParams{}), InputError);
}

}  // namespace
}  // namespace proheart
