// Distance statistics between surfaces and the Dice overlap of closed surfaces, against the
// analytic truth of spheres (concentric, offset, nested).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "analysis/cavity_overlap.h"
#include "analysis/cavity_volume.h"
#include "analysis/surface_distance.h"
#include "core/error.h"
#include "synthetic_lv.h"

namespace proheart {
namespace {


TriMesh moved(TriMesh m, const Vec3& d) {
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) m.V.row(v) += d.transpose();
  return m;
}

// Largest distance from the icosphere's faces to its sphere (the chord sagitta): its vertices
// are on the sphere, so this bounds how far the polyhedron is from the analytic surface.
double sagitta(const TriMesh& m, double r) {
  double s = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Vec3 c = (m.V.row(m.F(f, 0)) + m.V.row(m.F(f, 1)) + m.V.row(m.F(f, 2))).transpose() / 3;
    s = std::max(s, r - c.norm());
  }
  return s;
}

TEST(SurfaceDistanceStats, ConcentricSpheresAreTheirRadiusDifferenceApart) {
  const TriMesh a = test::icosphere(5, 20), b = test::icosphere(5, 22);
  const double eps = sagitta(a, 20) + sagitta(b, 22);  // ~0.008 mm
  const SurfaceDistanceStats d = surface_distance_stats(a, b, 0.5);
  std::printf("concentric: mean %.5f p95 %.5f hausdorff %.5f (eps %.4f, samples %ld/%ld)\n", d.mean_mm, d.p95_mm,
              d.hausdorff_mm, eps, d.samples_a, d.samples_b);
  for (double v : {d.mean_mm, d.p95_mm, d.hausdorff_mm, d.mean_a_to_b_mm, d.max_b_to_a_mm}) EXPECT_NEAR(v, 2.0, eps);
  EXPECT_GT(d.samples_a, a.face_count());
  const SurfaceDistanceStats z = surface_distance_stats(a, a, 0.5);
  EXPECT_LT(z.hausdorff_mm, 1e-9);
}

// A sphere of radius R and its copy translated by d: the point R u of the first is
// |sqrt(R^2 + d^2 - 2 R d cos) - R| from the second; cos is uniform on [-1, 1] over the sphere's
// area (Archimedes), so the mean and the 95th percentile follow from a 1D sample; the Hausdorff
// distance is d (at both poles of the offset axis).
TEST(SurfaceDistanceStats, OffsetSphereGivesTheAnalyticDistances) {
  const double R = 20, dd = 3;
  const TriMesh a = test::icosphere(5, R), b = moved(a, Vec3(dd, 0, 0));
  std::vector<double> f;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double c = -1 + 2 * (i + 0.5) / n;
    f.push_back(std::abs(std::sqrt(R * R + dd * dd - 2 * R * dd * c) - R));
  }
  double mean = 0;
  for (double v : f) mean += v / n;
  std::sort(f.begin(), f.end());
  const double p95 = f[static_cast<std::size_t>(0.95 * n)];
  const double eps = 2 * sagitta(a, R) + 0.02;  // chords of both, and the 0.5 mm sampling of a 1-Lipschitz function near its maximum
  const SurfaceDistanceStats d = surface_distance_stats(a, b, 0.5);
  std::printf("offset %.1f mm: mean %.4f (analytic %.4f) p95 %.4f (%.4f) hausdorff %.4f (%.1f)\n", dd, d.mean_mm, mean,
              d.p95_mm, p95, d.hausdorff_mm, dd);
  EXPECT_NEAR(d.mean_mm, mean, eps);
  EXPECT_NEAR(d.mean_a_to_b_mm, d.mean_b_to_a_mm, eps);
  EXPECT_NEAR(d.p95_mm, p95, eps);
  EXPECT_NEAR(d.hausdorff_mm, dd, eps);
  EXPECT_THROW(surface_distance_stats(TriMesh{}, a), InputError);
  EXPECT_THROW(surface_distance_stats(a, a, 0), InputError);
}

TEST(ClosedSurfaceOverlap, VolumesOnTheColumnsAreTheMeshVolumes) {
  const TriMesh a = test::icosphere(5, 20);
  const double v = signed_volume(a.V, a.F);
  const VolumeOverlap o = closed_surface_overlap(a, a, 0.5);
  std::printf("sphere R 20: columns %.4f mL, mesh %.4f mL (rel %.2e), open columns %ld\n", o.volume_a_mm3 / 1000,
              v / 1000, o.volume_a_mm3 / v - 1, o.open_columns);
  EXPECT_EQ(o.open_columns, 0);
  EXPECT_NEAR(o.volume_a_mm3, v, 1e-3 * v);  // the midpoint rule across 0.5 mm columns
  EXPECT_DOUBLE_EQ(o.dice, 1.0);
}

// Concentric spheres: the smaller polyhedron lies inside the larger one (both star-shaped about
// the centre), so |A n B| = |A| and Dice = 2 V_a / (V_a + V_b) of the polyhedra exactly; for the
// analytic balls 2 r^3 / (r^3 + R^3).
TEST(ClosedSurfaceOverlap, NestedSpheresGiveTheAnalyticDice) {
  const TriMesh a = test::icosphere(5, 20), b = test::icosphere(5, 24);
  const double va = signed_volume(a.V, a.F), vb = signed_volume(b.V, b.F);
  const VolumeOverlap o = closed_surface_overlap(a, b, 0.5);
  const double analytic = 2 * 8000.0 / (8000.0 + 24.0 * 24 * 24);
  std::printf("nested: dice %.5f (polyhedra %.5f, balls %.5f)\n", o.dice, 2 * va / (va + vb), analytic);
  EXPECT_NEAR(o.intersection_mm3, o.volume_a_mm3, 1e-9 * va);
  EXPECT_NEAR(o.dice, 2 * va / (va + vb), 1e-3);
  EXPECT_NEAR(o.dice, analytic, 2e-3);
}

// Two balls of radius R whose centres are d apart overlap in a lens of volume
// pi (4R + d)(2R - d)^2 / 12: Dice = lens / ball.
TEST(ClosedSurfaceOverlap, OffsetSpheresGiveTheLensVolume) {
  const double R = 20;
  const TriMesh a = test::icosphere(5, R);
  const double ball = 4.0 / 3.0 * kPi * R * R * R;
  const double deficit = 1 - signed_volume(a.V, a.F) / ball;  // chords: ~0.04 %
  for (const Vec3& d : {Vec3(3, 0, 0), Vec3(1, 2, -5)}) {
    const double dn = d.norm();
    const double lens = kPi * (4 * R + dn) * (2 * R - dn) * (2 * R - dn) / 12;
    const VolumeOverlap o = closed_surface_overlap(a, moved(a, d), 0.5);
    std::printf("offset %.2f mm: dice %.5f (analytic %.5f)\n", dn, o.dice, lens / ball);
    EXPECT_NEAR(o.dice, lens / ball, 2 * deficit + 1e-3);
    EXPECT_NEAR(o.volume_a_mm3, o.volume_b_mm3, 1e-3 * ball);
  }
}

TEST(ClosedSurfaceOverlap, OpenSurfaceColumnsAreLeftOutAndBadInputIsAnError) {
  const TriMesh s = test::icosphere(3, 10);
  TriMesh half = s;  // the faces with a vertex below z = 0: open at the top
  std::vector<int> keep;
  for (Eigen::Index f = 0; f < s.F.rows(); ++f)
    if (s.V(s.F(f, 0), 2) < 0 || s.V(s.F(f, 1), 2) < 0 || s.V(s.F(f, 2), 2) < 0) keep.push_back(static_cast<int>(f));
  half.F.resize(static_cast<Eigen::Index>(keep.size()), 3);
  for (std::size_t k = 0; k < keep.size(); ++k) half.F.row(static_cast<Eigen::Index>(k)) = s.F.row(keep[k]);
  const VolumeOverlap o = closed_surface_overlap(half, s, 0.5);
  EXPECT_GT(o.open_columns, 100);
  EXPECT_THROW(closed_surface_overlap(s, s, 0), InputError);
  EXPECT_THROW(closed_surface_overlap(TriMesh{}, s), InputError);
  EXPECT_THROW(closed_surface_overlap(s, s, 1e-4), InputError);  // too many columns
}

}  // namespace
}  // namespace proheart
