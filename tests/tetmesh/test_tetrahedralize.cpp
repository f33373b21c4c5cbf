// CGAL Mesh_3 from closed surfaces (polyhedral domain): volumes against analytic values,
// boundary closed and manifold, quality invariants, determinism, bad input.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "analytic_surfaces.h"
#include "core/error.h"
#include "tetmesh/quality.h"
#include "tetmesh/tetrahedralize.h"

namespace proheart {
namespace {

using test::check_closed_manifold;
using test::ellipsoid;
using test::join;
using test::signed_volume;
using test::sphere;

TetCriteria coarse() {
  TetCriteria c;
  c.facet_size_mm = 1.5;
  c.facet_distance_mm = 0.1;
  c.cell_size_mm = 1.5;
  return c;
}

// The invariants every mesh we make must satisfy, plus its boundary's topology.
void expect_valid(const TetMesh& m, int boundary_components, const char* what) {
  SCOPED_TRACE(what);
  const TetQuality q = tet_quality(m);
  ASSERT_GT(q.tets, 0);
  EXPECT_EQ(q.inverted, 0);
  EXPECT_EQ(q.flat, 0);
  EXPECT_GT(q.min_volume_mm3, 0);
  EXPECT_GE(q.min_dihedral_deg, 10.0);
  const Triangles B = boundary_faces(m);
  const auto topo = check_closed_manifold(B);
  EXPECT_TRUE(topo.closed_oriented_manifold);
  EXPECT_EQ(topo.euler, 2 * boundary_components);  // spheres: chi = 2 each
  // Outward orientation: the boundary encloses the mesh volume with a positive sign.
  EXPECT_NEAR(signed_volume(m.points, B), q.volume_mm3, 1e-6 * q.volume_mm3);
  // Points compacted: every point is used.
  std::vector<char> used(static_cast<std::size_t>(m.point_count()), 0);
  for (Eigen::Index t = 0; t < m.tet_count(); ++t)
    for (int c = 0; c < 4; ++c) used[static_cast<std::size_t>(m.tets(t, c))] = 1;
  EXPECT_EQ(std::count(used.begin(), used.end(), 1), m.point_count());
}

TEST(TetrahedralizeSurface, SphereVolumeAndQuality) {
  const double r = 10;
  const TriMesh s = sphere(4, r);
  const TetMesh m = tetrahedralize_surface(s, coarse());
  expect_valid(m, 1, "sphere");
  const double v = tet_quality(m).volume_mm3;
  // The boundary facets are chords of the input surface, within facet_distance of it: the
  // volume lost is at most area * facet_distance, and the mesh cannot stick out much.
  const double area = 4 * kPi * r * r, v_poly = signed_volume(s.V, s.F);
  EXPECT_LE(v_poly - v, area * coarse().facet_distance_mm);
  EXPECT_LE(v, v_poly * 1.001);
  EXPECT_NEAR(v, 4.0 / 3.0 * kPi * r * r * r, 0.03 * v);  // the analytic sphere
}

TEST(TetrahedralizeSurface, EllipsoidVolume) {
  const Vec3 radii(12, 8, 6);
  const TriMesh s = ellipsoid(4, radii, Vec3(5, -3, 100));
  const TetMesh m = tetrahedralize_surface(s, coarse());
  expect_valid(m, 1, "ellipsoid");
  const double v = tet_quality(m).volume_mm3;
  EXPECT_NEAR(v, 4.0 / 3.0 * kPi * radii.prod(), 0.02 * v);
}

// Hollow sphere shell: outer r=10, inner r=6, with the inner surface oriented inward (as a
// cavity's boundary seen from the wall) or outward (as a separate closed surface).
void shell_test(bool inner_inward) {
  const double R = 10, r = 6;
  const TriMesh s = join(sphere(4, R), sphere(4, r, Vec3::Zero(), inner_inward));
  const TetMesh m = tetrahedralize_surface(s, coarse());
  expect_valid(m, 2, inner_inward ? "shell, inner inward" : "shell, inner outward");
  const double v = tet_quality(m).volume_mm3;
  EXPECT_NEAR(v, 4.0 / 3.0 * kPi * (R * R * R - r * r * r), 0.03 * v);
  // No tet inside the cavity: every tet centroid lies between the spheres.
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) {
    Vec3 c = Vec3::Zero();
    for (int k = 0; k < 4; ++k) c += m.points.row(m.tets(t, k)).transpose() / 4;
    ASSERT_GT(c.norm(), r - 0.5) << "tet " << t << " in the cavity";
    ASSERT_LT(c.norm(), R + 0.5);
  }
}
TEST(TetrahedralizeSurface, HollowShellInnerInward) { shell_test(true); }
TEST(TetrahedralizeSurface, HollowShellInnerOutward) { shell_test(false); }

TEST(TetrahedralizeSurface, SizeCriterionControlsElementCount) {
  const TriMesh s = sphere(4, 10);
  TetCriteria fine = coarse();
  fine.cell_size_mm = 1.0;
  const auto n_coarse = tetrahedralize_surface(s, coarse()).tet_count();
  const TetMesh m = tetrahedralize_surface(s, fine);
  expect_valid(m, 1, "fine sphere");
  EXPECT_GT(m.tet_count(), 2 * n_coarse);
  EXPECT_LT(tet_quality(m).mean_edge_mm, 2.0);
}

TEST(TetrahedralizeSurface, SameSeedSameMesh) {
  const TriMesh s = sphere(3, 10);
  const TetMesh a = tetrahedralize_surface(s, coarse());
  const TetMesh b = tetrahedralize_surface(s, coarse());
  ASSERT_EQ(a.tet_count(), b.tet_count());
  ASSERT_EQ(a.point_count(), b.point_count());
  EXPECT_EQ(a.tets, b.tets);
  EXPECT_EQ(a.points, b.points);
}

TEST(TetrahedralizeSurface, AutomaticSizesWork) {
  const TetMesh m = tetrahedralize_surface(sphere(3, 10), TetCriteria{});
  expect_valid(m, 1, "automatic sizes");
}

void expect_input_error(const TriMesh& s, const TetCriteria& c, const std::string& field) {
  try {
    tetrahedralize_surface(s, c);
    ADD_FAILURE() << "no error for field " << field;
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
  }
}

TEST(TetrahedralizeSurface, OpenSurfaceIsAnInputError) {
  TriMesh s = sphere(2, 10);
  s.F.conservativeResize(s.F.rows() - 1, 3);
  expect_input_error(s, coarse(), "surface");
}

TEST(TetrahedralizeSurface, NonManifoldSurfaceIsAnInputError) {
  // Two spheres sharing one vertex: a non-manifold vertex.
  TriMesh a = sphere(2, 10), b = sphere(2, 10, Vec3(20, 0, 0));
  TriMesh s = join(a, b);
  // Glue b's leftmost vertex onto a's rightmost one (b's faces there stretch to meet it).
  Eigen::Index ia = 0, ib = 0;
  s.V.col(0).head(a.V.rows()).maxCoeff(&ia);
  s.V.col(0).tail(b.V.rows()).minCoeff(&ib);
  ib += a.V.rows();
  for (Eigen::Index f = 0; f < s.F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (s.F(f, c) == ib) s.F(f, c) = static_cast<int>(ia);
  expect_input_error(s, coarse(), "surface");
  // An edge with three faces: a duplicated face with a new apex.
  TriMesh t = sphere(2, 10);
  t.V.conservativeResize(t.V.rows() + 1, 3);
  t.V.row(t.V.rows() - 1) << 0, 0, 0;
  t.F.conservativeResize(t.F.rows() + 1, 3);
  t.F.row(t.F.rows() - 1) << t.F(0, 0), t.F(0, 1), static_cast<int>(t.V.rows() - 1);
  expect_input_error(t, coarse(), "surface");
}

TEST(TetrahedralizeSurface, SelfIntersectingSurfaceIsAnInputError) {
  expect_input_error(join(sphere(2, 10), sphere(2, 10, Vec3(5, 0, 0))), coarse(), "surface");
}

TEST(TetrahedralizeSurface, ImpossibleCriteriaAreInputErrors) {
  const TriMesh s = sphere(2, 10);
  TetCriteria c = coarse();
  c.facet_angle_deg = 35;
  expect_input_error(s, c, "facet_angle_deg");
  c = coarse();
  c.facet_angle_deg = 0;
  expect_input_error(s, c, "facet_angle_deg");
  c = coarse();
  c.cell_radius_edge_ratio = 1.5;
  expect_input_error(s, c, "cell_radius_edge_ratio");
  c = coarse();
  c.cell_size_mm = -1;
  expect_input_error(s, c, "cell_size_mm");
  c = coarse();
  c.facet_size_mm = -1;
  expect_input_error(s, c, "facet_size_mm");
  c = coarse();
  c.facet_distance_mm = std::nan("");
  expect_input_error(s, c, "facet_distance_mm");
  expect_input_error(TriMesh{}, coarse(), "surface");
}

TEST(CompactAndOrient, FixesOrientationAndDropsUnusedPoints) {
  Points P(6, 3);
  P << 9, 9, 9, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 7, 7, 7;
  Tetrahedra T(1, 4);
  T << 1, 3, 2, 4;  // negative
  const TetMesh m = compact_and_orient(P, T);
  EXPECT_EQ(m.point_count(), 4);
  const TetQuality q = tet_quality(m);
  EXPECT_EQ(q.inverted, 0);
  EXPECT_NEAR(q.volume_mm3, 1.0 / 6.0, 1e-12);
  Points F(4, 3);
  F << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0;
  Tetrahedra T2(1, 4);
  T2 << 0, 1, 2, 3;
  EXPECT_THROW(compact_and_orient(F, T2), std::logic_error);
}

}  // namespace
}  // namespace proheart
