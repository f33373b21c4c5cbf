// CGAL Mesh_3 from a label image (labelled-image domain).

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>

#include "analytic_surfaces.h"
#include "core/error.h"
#include "tetmesh/quality.h"
#include "tetmesh/tetrahedralize.h"

namespace proheart {
namespace {


// Ball of radius r1 labelled 1 inside a shell up to r2 labelled 2, on a 1 mm grid with a
// rotated, translated affine (the mesh must come out in world coordinates).
Labels3 ball_and_shell(double r1, double r2, Mat4* affine_out) {
  const int n = 32;
  const Vec3 spacing(1.0, 1.0, 1.2);
  Labels3 L(Vec3i(n, n, n), spacing, 0);
  const Vec3 c = Vec3::Constant((n - 1) / 2.0);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double d = (Vec3(i, j, k) - c).cwiseProduct(spacing).norm();
        L(i, j, k) = d <= r1 ? 1 : (d <= r2 ? 2 : 0);
      }
  Mat4 A = Mat4::Identity();
  A.block<3, 3>(0, 0) = Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()).toRotationMatrix() * spacing.asDiagonal();
  A.block<3, 1>(0, 3) = Vec3(-10, 20, 50);
  L.set_affine(A);
  *affine_out = A;
  return L;
}

TetCriteria criteria() {
  TetCriteria c;
  c.facet_size_mm = 2;
  c.facet_distance_mm = 0.5;
  c.cell_size_mm = 2;
  return c;
}

TEST(TetrahedralizeLabels, KeepsOneLabelWithItsVolume) {
  Mat4 A;
  const Labels3 L = ball_and_shell(7, 12, &A);
  std::vector<int> cl;
  const TetMesh m = tetrahedralize_labels(L, {1}, criteria(), &cl);
  const TetQuality q = tet_quality(m);
  EXPECT_EQ(q.inverted, 0);
  EXPECT_EQ(q.flat, 0);
  EXPECT_GE(q.min_dihedral_deg, 10.0);
  ASSERT_EQ(cl.size(), static_cast<std::size_t>(m.tet_count()));
  for (int l : cl) ASSERT_EQ(l, 1);
  const double voxels = static_cast<double>(std::count(L.voxels().begin(), L.voxels().end(), 1)) * L.voxel_volume();
  EXPECT_NEAR(q.volume_mm3, voxels, 0.06 * voxels);
  EXPECT_NEAR(q.volume_mm3, 4.0 / 3.0 * kPi * 343, 0.08 * q.volume_mm3);
  // World frame: the centroid maps to the affine image of the grid centre.
  const Vec3 centre = (A.block<3, 3>(0, 0) * Vec3::Constant(15.5) + A.block<3, 1>(0, 3));
  Vec3 g = Vec3::Zero();
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) {
    const Vec3 p0 = m.points.row(m.tets(t, 0)), p1 = m.points.row(m.tets(t, 1)),
               p2 = m.points.row(m.tets(t, 2)), p3 = m.points.row(m.tets(t, 3));
    g += (p1 - p0).dot((p2 - p0).cross(p3 - p0)) / 6 * (p0 + p1 + p2 + p3) / 4;
  }
  g /= q.volume_mm3;
  EXPECT_LT((g - centre).norm(), 0.3);  // volume centroid, within a third of a voxel
  const auto topo = test::check_closed_manifold(boundary_faces(m));
  EXPECT_TRUE(topo.closed_oriented_manifold);
  EXPECT_EQ(topo.euler, 2);
}

TEST(TetrahedralizeLabels, AllLabelsGiveSubdomainsAndTotalVolume) {
  Mat4 A;
  const Labels3 L = ball_and_shell(7, 12, &A);
  std::vector<int> cl;
  const TetMesh m = tetrahedralize_labels(L, {}, criteria(), &cl);
  const TetQuality q = tet_quality(m);
  EXPECT_EQ(q.inverted, 0);
  EXPECT_EQ(q.flat, 0);
  const std::set<int> present(cl.begin(), cl.end());
  EXPECT_EQ(present, (std::set<int>{1, 2}));
  double v1 = 0;
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) {
    if (cl[static_cast<std::size_t>(t)] != 1) continue;
    const Vec3 p0 = m.points.row(m.tets(t, 0)), p1 = m.points.row(m.tets(t, 1)),
               p2 = m.points.row(m.tets(t, 2)), p3 = m.points.row(m.tets(t, 3));
    v1 += (p1 - p0).dot((p2 - p0).cross(p3 - p0)) / 6;
  }
  EXPECT_NEAR(v1, 4.0 / 3.0 * kPi * 343, 0.08 * v1);
  EXPECT_NEAR(q.volume_mm3, 4.0 / 3.0 * kPi * 1728, 0.05 * q.volume_mm3);
}

TEST(TetrahedralizeLabels, BadInputs) {
  Mat4 A;
  const Labels3 L = ball_and_shell(7, 12, &A);
  try {
    tetrahedralize_labels(L, {5}, criteria());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "labels");
  }
  EXPECT_THROW(tetrahedralize_labels(Labels3{}, {}, criteria()), InputError);
  EXPECT_THROW(tetrahedralize_labels(L, {0}, criteria()), InputError);
  TetCriteria c = criteria();
  c.facet_angle_deg = 40;
  EXPECT_THROW(tetrahedralize_labels(L, {1}, c), InputError);
}

}  // namespace
}  // namespace proheart
