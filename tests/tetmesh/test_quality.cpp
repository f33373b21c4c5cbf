// Tet quality measures against hand-computed values.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "tetmesh/quality.h"

namespace proheart {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

TetMesh one_tet(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  TetMesh m;
  m.points.resize(4, 3);
  m.points << a.transpose(), b.transpose(), c.transpose(), d.transpose();
  m.tets.resize(1, 4);
  m.tets << 0, 1, 2, 3;
  return m;
}

// Regular tet of edge 2: vertices of alternate cube corners (+-1, +-1, +-1) scaled to edge 2.
TetMesh regular_tet(double edge) {
  const double s = edge / (2 * std::sqrt(2.0));
  // (1,1,1), (1,-1,-1), (-1,1,-1), (-1,-1,1): det of differences = -16 for this order, so swap.
  return one_tet(s * Vec3(1, 1, 1), s * Vec3(-1, 1, -1), s * Vec3(1, -1, -1), s * Vec3(-1, -1, 1));
}

TEST(TetQuality, RegularTetMatchesClosedForms) {
  const double a = 2.0;
  const TetQuality q = tet_quality(regular_tet(a));
  EXPECT_EQ(q.tets, 1);
  EXPECT_NEAR(q.volume_mm3, a * a * a / (6 * std::sqrt(2.0)), 1e-12);
  EXPECT_NEAR(q.min_volume_mm3, q.volume_mm3, 1e-12);
  EXPECT_NEAR(q.min_dihedral_deg, std::acos(1.0 / 3.0) * kDeg, 1e-9);
  EXPECT_NEAR(q.max_dihedral_deg, std::acos(1.0 / 3.0) * kDeg, 1e-9);
  EXPECT_NEAR(q.max_radius_edge_ratio, std::sqrt(6.0) / 4.0, 1e-12);
  EXPECT_NEAR(q.mean_radius_edge_ratio, std::sqrt(6.0) / 4.0, 1e-12);
  EXPECT_NEAR(q.mean_edge_mm, a, 1e-12);
  EXPECT_EQ(q.inverted, 0);
  EXPECT_EQ(q.flat, 0);
  ASSERT_EQ(q.dihedral_histogram.size(), 18u);
  EXPECT_EQ(q.dihedral_histogram[7], 6);  // 70.53 degrees in [70, 80)
}

// Sliver: a square's diagonals, lifted by h: (+-1, 0, 0), (0, +-1, h). Hand-computed: the two
// edges of length 2 have dihedral acos((h^2-1)/(h^2+1)); circumcentre (0,0,h/2), R =
// sqrt(1 + h^2/4); shortest edge sqrt(2 + h^2); volume 2h/3.
TEST(TetQuality, SliverMatchesHandComputedValues) {
  const double h = 0.1;
  const TetQuality q = tet_quality(one_tet(Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, -1, h), Vec3(0, 1, h)));
  EXPECT_EQ(q.inverted, 0);
  EXPECT_EQ(q.flat, 0);
  EXPECT_NEAR(q.volume_mm3, 2 * h / 3, 1e-12);
  EXPECT_NEAR(q.max_dihedral_deg, std::acos((h * h - 1) / (h * h + 1)) * kDeg, 1e-9);
  EXPECT_NEAR(q.max_radius_edge_ratio, std::sqrt(1 + h * h / 4) / std::sqrt(2 + h * h), 1e-12);
  // The other four dihedral angles, by an independent construction: the angle between the two
  // faces' third vertices projected on the plane normal to the edge.
  const Vec3 P[4] = {{1, 0, 0}, {-1, 0, 0}, {0, -1, h}, {0, 1, h}};
  double min_angle = 180;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      int o[2], n = 0;
      for (int k = 0; k < 4; ++k)
        if (k != i && k != j) o[n++] = k;
      const Vec3 e = (P[j] - P[i]).normalized();
      Vec3 u = P[o[0]] - P[i], w = P[o[1]] - P[i];
      u -= u.dot(e) * e;
      w -= w.dot(e) * e;
      min_angle = std::min(min_angle, std::acos(u.normalized().dot(w.normalized())) * kDeg);
    }
  EXPECT_NEAR(q.min_dihedral_deg, min_angle, 1e-9);
  EXPECT_LT(q.min_dihedral_deg, 10.0);  // it is a sliver
  EXPECT_GT(q.max_dihedral_deg, 160.0);
}

TEST(TetQuality, CountsInvertedAndFlatTets) {
  TetMesh m = regular_tet(1.0);
  std::swap(m.tets(0, 0), m.tets(0, 1));
  TetQuality q = tet_quality(m);
  EXPECT_EQ(q.inverted, 1);
  EXPECT_LT(q.min_volume_mm3, 0);
  q = tet_quality(one_tet(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0)));
  EXPECT_EQ(q.flat, 1);
  EXPECT_EQ(q.inverted, 0);
}

TEST(TetQuality, JsonHasTheFields) {
  const auto j = to_json(tet_quality(regular_tet(1.0)));
  EXPECT_EQ(j.at("tets").get<int>(), 1);
  EXPECT_EQ(j.at("inverted").get<int>(), 0);
  EXPECT_EQ(j.at("dihedral_histogram_10deg").size(), 18u);
  EXPECT_TRUE(j.contains("min_dihedral_deg") && j.contains("max_radius_edge_ratio") && j.contains("mean_edge_mm"));
}

TEST(BoundaryFaces, SingleTetFacesPointOutward) {
  const TetMesh m = regular_tet(1.0);
  const Triangles B = boundary_faces(m);
  ASSERT_EQ(B.rows(), 4);
  const Vec3 centre = m.points.colwise().mean().transpose();
  for (int f = 0; f < 4; ++f) {
    const Vec3 a = m.points.row(B(f, 0)), b = m.points.row(B(f, 1)), c = m.points.row(B(f, 2));
    EXPECT_GT((b - a).cross(c - a).dot((a + b + c) / 3 - centre), 0) << "face " << f;
  }
}

TEST(BoundaryFaces, SharedFaceIsInterior) {
  TetMesh m;
  m.points.resize(5, 3);
  m.points << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1;
  m.tets.resize(2, 4);
  m.tets << 0, 1, 2, 3, 0, 2, 1, 4;  // both positive, sharing face (0,1,2)
  ASSERT_EQ(tet_quality(m).inverted, 0);
  const Triangles B = boundary_faces(m);
  EXPECT_EQ(B.rows(), 6);
  // Closed: the signed volume enclosed by the boundary equals the mesh volume.
  double vol = 0;
  for (int f = 0; f < B.rows(); ++f)
    vol += Vec3(m.points.row(B(f, 0))).dot(Vec3(m.points.row(B(f, 1))).cross(Vec3(m.points.row(B(f, 2))))) / 6;
  EXPECT_NEAR(vol, tet_quality(m).volume_mm3, 1e-12);
}

TEST(BoundaryFaces, FaceInThreeTetsIsAnError) {
  TetMesh m;
  m.points.resize(6, 3);
  m.points << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 1, 1, 1;
  m.tets.resize(3, 4);
  m.tets << 0, 1, 2, 3, 0, 2, 1, 4, 0, 1, 2, 5;
  EXPECT_THROW(boundary_faces(m), InputError);
}

}  // namespace
}  // namespace proheart
