#include <gtest/gtest.h>

#include <map>
#include <random>

#include "tetmesh/voxel_tets.h"

namespace proheart {
namespace {

double tet_volume(const TetMesh& m, Eigen::Index t) {
  const Vec3 p0 = m.points.row(m.tets(t, 0)), p1 = m.points.row(m.tets(t, 1)),
             p2 = m.points.row(m.tets(t, 2)), p3 = m.points.row(m.tets(t, 3));
  return (p1 - p0).cross(p2 - p0).dot(p3 - p0) / 6.0;
}

// Conformity: every interior triangle is shared by exactly two tets with opposite orientation,
// and the boundary triangles have the area of the mask's exposed voxel faces.
void expect_conforming(const TetMesh& m, double exposed_area) {
  std::map<std::array<int, 3>, int> faces;
  static constexpr int opp[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (Eigen::Index t = 0; t < m.tet_count(); ++t)
    for (const auto& f : opp) {
      std::array<int, 3> key{m.tets(t, f[0]), m.tets(t, f[1]), m.tets(t, f[2])};
      std::sort(key.begin(), key.end());
      faces[key]++;
    }
  double area = 0;
  for (const auto& [key, count] : faces) {
    ASSERT_LE(count, 2);
    if (count == 1) {
      const Vec3 a = m.points.row(key[0]), b = m.points.row(key[1]), c = m.points.row(key[2]);
      area += 0.5 * (b - a).cross(c - a).norm();
    }
  }
  EXPECT_NEAR(area, exposed_area, 1e-9 * exposed_area);
}

}  // namespace

TEST(VoxelTets, RandomMaskVolumesOrientationAndConformity) {
  std::mt19937 rng(7);
  Mask3 mask(Vec3i(6, 5, 4), Vec3(1.5, 1.0, 2.0));
  std::bernoulli_distribution on(0.45);
  for (auto& v : mask.voxels()) v = on(rng);
  // Oblique affine with a negative determinant: orientation must still come out positive.
  Mat4 A = Mat4::Identity();
  A.block<3, 3>(0, 0) = Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix() *
                        Vec3(-1.5, 1.0, 2.0).asDiagonal();
  A.block<3, 1>(0, 3) = Vec3(10, -20, 5);
  mask.set_affine(A);

  std::vector<std::size_t> voxel_of_tet;
  const TetMesh m = tet_mesh_from_voxels(mask, &voxel_of_tet);
  std::size_t on_count = 0;
  double exposed = 0;
  const Vec3 s(1.5, 1.0, 2.0);
  const double face_area[3] = {s.y() * s.z(), s.x() * s.z(), s.x() * s.y()};
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 6; ++i) {
        if (!mask(i, j, k)) continue;
        ++on_count;
        const int nb[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k}, {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
        for (int n = 0; n < 6; ++n)
          if (!mask.inside(nb[n][0], nb[n][1], nb[n][2]) || !mask(nb[n][0], nb[n][1], nb[n][2]))
            exposed += face_area[n / 2];
      }
  ASSERT_EQ(m.tet_count(), static_cast<Eigen::Index>(6 * on_count));
  double volume = 0;
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) {
    const double v = tet_volume(m, t);
    EXPECT_GT(v, 0) << "tet " << t;
    volume += v;
  }
  EXPECT_NEAR(volume, on_count * mask.voxel_volume(), 1e-9 * volume);
  EXPECT_EQ(voxel_of_tet.size(), static_cast<std::size_t>(m.tet_count()));
  expect_conforming(m, exposed);
}

}  // namespace proheart
