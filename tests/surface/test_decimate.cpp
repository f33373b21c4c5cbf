// Decimation (CGAL edge collapse) and the sampled surface distance.

#include <gtest/gtest.h>

#include <cmath>

#include "../tetmesh/analytic_surfaces.h"
#include "core/error.h"
#include "surface/decimate.h"
#include "surface/hausdorff.h"

namespace proheart {
namespace {

using test::check_closed_manifold;
using test::join;
using test::sphere;

double max_radial_error(const TriMesh& m, double r) {
  double e = 0;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) e = std::max(e, std::abs(m.V.row(i).norm() - r));
  return e;
}

TEST(SurfaceDistance, ConcentricSpheresAreOneMillimetreApart) {
  const SurfaceDistance d = surface_distance(sphere(4, 10), sphere(4, 11));
  // Both polyhedra sit inside their spheres by at most r(1 - cos(edge/2r)) ~ 0.03 mm here.
  EXPECT_NEAR(d.hausdorff_mm, 1.0, 0.05);
  EXPECT_NEAR(d.mean_mm, 1.0, 0.05);
  EXPECT_NEAR(d.max_a_to_b_mm, d.max_b_to_a_mm, 0.05);
  const SurfaceDistance z = surface_distance(sphere(3, 10), sphere(3, 10));
  EXPECT_NEAR(z.hausdorff_mm, 0.0, 1e-9);
  EXPECT_THROW(surface_distance(TriMesh{}, sphere(1, 1)), InputError);
}

void expect_decimation(bool gh) {
  const double r = 10;
  const TriMesh s = sphere(5, r);  // 20480 faces
  DecimateParams p;
  p.target_faces = 2000;
  p.garland_heckbert = gh;
  const DecimateResult d = decimate(s, p);
  EXPECT_NEAR(static_cast<double>(d.mesh.face_count()), 2000.0, 200.0);
  EXPECT_LE(d.mesh.face_count(), 2000);
  const auto topo = check_closed_manifold(d.mesh.F);
  EXPECT_TRUE(topo.closed_oriented_manifold);
  EXPECT_EQ(topo.euler, 2);
  EXPECT_GT(test::signed_volume(d.mesh.V, d.mesh.F), 0);  // orientation kept
  // The Hausdorff distance is reported and consistent with the analytic sphere: the decimated
  // vertices stray from the sphere by e, the input polyhedron is within 0.01 mm of it, so the
  // Hausdorff distance is at least e - 0.01; and it is small.
  const double e = max_radial_error(d.mesh, r);
  EXPECT_GE(d.hausdorff_mm, e - 0.01 - 1e-9);
  EXPECT_LT(d.hausdorff_mm, 0.02 * r);
  EXPECT_GT(d.mean_distance_mm, 0);
  EXPECT_LT(d.mean_distance_mm, d.hausdorff_mm);
}
TEST(Decimate, GarlandHeckbertToTargetFaces) { expect_decimation(true); }
TEST(Decimate, LindstromTurkToTargetFaces) { expect_decimation(false); }

TEST(Decimate, TargetEdgeLength) {
  const TriMesh s = sphere(5, 10);
  DecimateParams p;
  p.target_edge_mm = 2.0;
  const DecimateResult d = decimate(s, p);
  const double area = 4 * 3.14159265358979 * 100;
  const double expected = area / (std::sqrt(3.0) / 4 * 4.0);
  EXPECT_NEAR(static_cast<double>(d.mesh.face_count()), expected, 0.1 * expected);
  double sum = 0;
  for (Eigen::Index f = 0; f < d.mesh.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) sum += (d.mesh.V.row(d.mesh.F(f, c)) - d.mesh.V.row(d.mesh.F(f, (c + 1) % 3))).norm();
  EXPECT_NEAR(sum / (3.0 * d.mesh.F.rows()), 2.0, 0.3);
  EXPECT_TRUE(check_closed_manifold(d.mesh.F).closed_oriented_manifold);
}

TEST(Decimate, SeveralComponentsKeepTheirTopology) {
  const TriMesh s = join(sphere(4, 10), sphere(4, 5, Vec3::Zero(), true));
  DecimateParams p;
  p.target_faces = 1500;
  const DecimateResult d = decimate(s, p);
  const auto topo = check_closed_manifold(d.mesh.F);
  EXPECT_TRUE(topo.closed_oriented_manifold);
  EXPECT_EQ(topo.euler, 4);
  EXPECT_NEAR(static_cast<double>(d.mesh.face_count()), 1500.0, 150.0);
}

TEST(Decimate, TargetAboveInputReturnsInput) {
  const TriMesh s = sphere(2, 10);
  DecimateParams p;
  p.target_faces = 100000;
  const DecimateResult d = decimate(s, p);
  EXPECT_EQ(d.mesh.F, s.F);
  EXPECT_EQ(d.hausdorff_mm, 0);
}

TEST(Decimate, BadInputs) {
  DecimateParams p;
  p.target_faces = 100;
  TriMesh open = sphere(3, 10);
  open.F.conservativeResize(open.F.rows() - 3, 3);
  try {
    decimate(open, p);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "surface");
    EXPECT_NE(std::string(e.what()).find("not closed"), std::string::npos) << e.what();
  }
  TriMesh three = sphere(3, 10);  // an edge with three faces
  three.V.conservativeResize(three.V.rows() + 1, 3);
  three.V.row(three.V.rows() - 1) << 0, 0, 0;
  three.F.conservativeResize(three.F.rows() + 1, 3);
  three.F.row(three.F.rows() - 1) << three.F(0, 0), three.F(0, 1), static_cast<int>(three.V.rows() - 1);
  EXPECT_THROW(decimate(three, p), InputError);
  DecimateParams both;
  both.target_faces = 100;
  both.target_edge_mm = 1;
  EXPECT_THROW(decimate(sphere(3, 10), both), InputError);
  DecimateParams neg;
  neg.target_faces = -5;
  EXPECT_THROW(decimate(sphere(3, 10), neg), InputError);
}

}  // namespace
}  // namespace proheart
