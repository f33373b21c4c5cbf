#include <gtest/gtest.h>

#include <cmath>

#include "analysis/cavity_volume.h"
#include "analysis/long_axis.h"
#include "core/error.h"
#include "synthetic_lv.h"

namespace proheart {
namespace {

// Volume of closed icospheres and ellipsoids (icosphere scaled by diag(a, b, c)) against the
// analytic values: the inscribed polyhedron is smaller, and the error falls ~4x per subdivision.
TEST(SignedVolume, IcosphereAndEllipsoidConverge) {
  const double r = 10.0, a = 30, b = 20, c = 12;
  double prev_s = 1e9, prev_e = 1e9;
  for (int level = 1; level <= 5; ++level) {
    TriMesh s = test::icosphere(level, r);
    const double vs = signed_volume(s.V, s.F);
    const double es = 4.0 / 3.0 * M_PI * r * r * r - vs;
    TriMesh e = test::icosphere(level, 1.0);
    for (Eigen::Index i = 0; i < e.V.rows(); ++i) e.V.row(i) = e.V.row(i).cwiseProduct(Eigen::RowVector3d(a, b, c));
    const double ve = signed_volume(e.V, e.F);
    const double ee = 4.0 / 3.0 * M_PI * a * b * c - ve;
    EXPECT_GT(es, 0);
    EXPECT_GT(ee, 0);
    if (level > 1) {
      EXPECT_GT(prev_s / es, 3.5) << "level " << level;
      EXPECT_GT(prev_e / ee, 3.5) << "level " << level;
    }
    prev_s = es;
    prev_e = ee;
  }
  EXPECT_LT(prev_s / (4.0 / 3.0 * M_PI * r * r * r), 1e-3);
  EXPECT_LT(prev_e / (4.0 / 3.0 * M_PI * a * b * c), 1e-3);
  // Orientation: flipping the faces flips the sign; moving the mesh does not change it.
  TriMesh s = test::icosphere(3, r);
  const double v = signed_volume(s.V, s.F);
  Triangles flipped = s.F;
  flipped.col(1).swap(flipped.col(2));
  EXPECT_NEAR(signed_volume(s.V, flipped), -v, 1e-9 * v);
  Points moved = s.V.rowwise() + Eigen::RowVector3d(1e4, -3e3, 2e3);
  EXPECT_NEAR(signed_volume(moved, s.F), v, 1e-9 * v);
  const SolidMoments m = solid_moments(s.V, s.F);
  EXPECT_NEAR(m.volume, v, 1e-9 * v);
  EXPECT_LT(m.centroid.norm(), 1e-9);
}

// A closed surface given as an "endocardium" (oriented into the cavity): no loop, volume > 0.
TEST(CavityVolume, ClosedInwardSurface) {
  TriMesh s = test::icosphere(3, 5.0);
  Triangles inward = s.F;
  inward.col(1).swap(inward.col(2));
  const CavityTopology t = cavity_topology(inward, "lv_endo");
  EXPECT_TRUE(t.loops.empty());
  EXPECT_NEAR(cavity_volume(s.V, t), signed_volume(s.V, s.F), 1e-9);
}

// The inner surface of a truncated spheroidal shell (only the cavity surface, open at z = h)
// closed by the fan cap, against the analytic truncated spheroid; converging with resolution.
TEST(CavityVolume, OpenTruncatedSpheroidConverges) {
  for (double h : {0.0, 15.0, -10.0}) {
    double prev = 1e9;
    for (int n : {8, 16, 32, 64}) {
      test::ShellSpec spec;
      spec.a_in = 20, spec.c_in = 40, spec.z_cut = h;
      spec.n_theta = 2 * n, spec.n_v = n, spec.n_layers = 1;
      const test::SyntheticLV lv = test::make_shell(spec);
      const CavityTopology t = cavity_topology(lv.surfaces.at("lv_endo"), "lv_endo");
      ASSERT_EQ(t.loops.size(), 1u);
      EXPECT_EQ(t.loops[0].size(), static_cast<std::size_t>(2 * n));
      const double v = cavity_volume(lv.mesh.points, t);
      const double exact = test::truncated_spheroid_volume(20, 40, h);
      const double err = std::abs(exact - v) / exact;
      if (prev < 1e9) {
        EXPECT_GT(prev / err, 3.5) << "h " << h << " n " << n;
      }
      prev = err;
      if (n == 64) {
        EXPECT_LT(err, 2e-3) << "h " << h;
      }
      // The closed cavity is outward oriented (TriMesh convention) and watertight.
      const TriMesh closed = closed_cavity(lv.mesh.points, t);
      Triangles flipped = closed.F;
      flipped.col(1).swap(flipped.col(2));
      EXPECT_TRUE(cavity_topology(flipped).loops.empty());
      EXPECT_NEAR(signed_volume(closed.V, closed.F), v, 1e-9 * v);
    }
  }
}

TEST(CavityVolume, TwoOpeningsCappedSeparately) {
  // A sphere with two polar caps removed: the two loops are closed by two fans; the volume is
  // the polyhedron's (compared with the closed icosphere minus the removed caps' pyramids is
  // hard), so compare with the closed mesh volume when caps coincide with the removed fans.
  test::ShellSpec spec;
  spec.a_in = 10, spec.c_in = 10, spec.z_cut = 5, spec.n_theta = 32, spec.n_v = 16, spec.n_layers = 1;
  test::SyntheticLV lv = test::make_shell(spec);
  // Remove the apical fan (the triangles around the pole vertex 0): a second opening.
  const Triangles& F = lv.surfaces.at("lv_endo");
  std::vector<int> keep;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    if (F(f, 0) != 0 && F(f, 1) != 0 && F(f, 2) != 0) keep.push_back(static_cast<int>(f));
  Triangles G(static_cast<Eigen::Index>(keep.size()), 3);
  for (std::size_t i = 0; i < keep.size(); ++i) G.row(static_cast<Eigen::Index>(i)) = F.row(keep[i]);
  const CavityTopology t2 = cavity_topology(G, "lv_endo");
  ASSERT_EQ(t2.loops.size(), 2u);
  const double v1 = cavity_volume(lv.mesh.points, cavity_topology(F));
  const double v2 = cavity_volume(lv.mesh.points, t2);
  // The apical fan and the cap over the first ring differ only by the pyramid between the pole
  // and the ring's centre, of volume (1/3) * ring polygon area * height.
  const int nt = spec.n_theta;
  const Vec3 p0 = lv.mesh.points.row(0).transpose();
  const Vec3 q = lv.mesh.points.row(2).transpose();  // ring(0,1,0) = (nl+1) + 0 = 2
  const double rr = std::hypot(q.x(), q.y());
  const double area = 0.5 * nt * rr * rr * std::sin(2 * M_PI / nt);
  const double height = q.z() - p0.z();
  EXPECT_NEAR(v1 - v2, area * height / 3.0, 1e-9 * v1);
}

TEST(CavityTopology, BadSurfacesAreInputErrors) {
  Triangles empty(0, 3);
  EXPECT_THROW(cavity_topology(empty, "lv_endo"), InputError);
  Triangles twice(2, 3);
  twice << 0, 1, 2, 0, 1, 3;  // edge 0->1 in both: inconsistent orientation
  try {
    cavity_topology(twice, "lv_endo");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "lv_endo");
    EXPECT_NE(std::string(e.what()).find("orientation"), std::string::npos);
  }
}

// The long axis of a truncated prolate cavity is its symmetry axis, oriented base -> apex,
// tilted arbitrarily in space; the base-apex length is z_cut + c.
TEST(LongAxis, TruncatedProlateCavity) {
  test::ShellSpec spec;
  spec.n_layers = 1;
  const test::SyntheticLV lv = test::make_shell(spec);
  const Mat3 R = test::rotation(Vec3(1, 2, 3), 37.0);
  const Vec3 b(5, -7, 11);
  Points P = (lv.mesh.points * R.transpose()).rowwise() + b.transpose();
  const LongAxis ax = lv_long_axis(P, cavity_topology(lv.surfaces.at("lv_endo")));
  EXPECT_NEAR(ax.direction.dot(R * Vec3(0, 0, -1)), 1.0, 1e-12);
  EXPECT_NEAR(ax.length_mm, spec.z_cut + spec.c_in, 1e-9);
  EXPECT_NEAR((ax.apex_point - (R * Vec3(0, 0, -spec.c_in) + b)).norm(), 0, 1e-9);
  EXPECT_NEAR((ax.base_point - (R * Vec3(0, 0, spec.z_cut) + b)).norm(), 0, 1e-9);
  EXPECT_NEAR(ax.axial(R * Vec3(3, 1, spec.z_cut) + b), 0.0, 1e-12);
  EXPECT_NEAR(ax.radius(R * Vec3(3, 4, -2) + b), 5.0, 1e-9);
}

// Sign convention checked against an observer at the apex: a camera at the apex looking toward
// the base (forward f = apex->base) with some up vector u has right = f x u; counter-clockwise
// in its image means the image angle atan2(p.u, p.right) increases.
TEST(LongAxis, RotationPositiveCounterClockwiseSeenFromApex) {
  LongAxis ax;
  ax.origin = Vec3(1, 2, 3);
  ax.direction = Vec3(1, -1, 2).normalized();  // base -> apex
  ax.base_point = ax.origin;
  ax.length_mm = 10;
  const Vec3 f = -ax.direction;  // the observer at the apex looks toward the base
  const Vec3 up = f.unitOrthogonal();
  const Vec3 right = f.cross(up);
  auto image_angle = [&](const Vec3& p) {
    const Vec3 d = p - ax.origin;
    return std::atan2(d.dot(up), d.dot(right)) * 180 / M_PI;
  };
  const Vec3 p0 = ax.origin + 4.0 * up + 2.0 * ax.direction;
  for (double deg : {10.0, -25.0}) {
    // A small counter-clockwise move in the observer's image: increase the image angle.
    const double th = (90.0 + deg) * M_PI / 180;
    const Vec3 p1 = ax.origin + 4.0 * (std::cos(th) * right + std::sin(th) * up) + 2.0 * ax.direction;
    EXPECT_NEAR(image_angle(p1) - image_angle(p0), deg, 1e-9);
    EXPECT_NEAR(rotation_about_axis_deg(ax, p0, p1), deg, 1e-9);
  }
}

}  // namespace
}  // namespace proheart
