// Shape-based interpolation of thick-slice label images against analytic shapes rendered at the
// slice centres: an oblique slab (its 2D signed distance is linear along the slice axis, so the
// interpolation is exact up to the pixels, where the staircase is off by up to half a slice times
// the slope), a sphere (chord error s^2 / 8R), the caps at half a slice, nested labels with a thin
// moving wall (no leak, no gap), the apex closure, any slice axis, and bad input.

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <functional>

#include "image/resample.h"
#include "image/shape_interpolation.h"
#include "test_support.h"

namespace proheart {
namespace {

using Shape = std::function<int(const Vec3&)>;  // world point -> label

Labels3 render(const Vec3i& dims, const Vec3& spacing, const Shape& shape, const Vec3& origin = Vec3::Zero()) {
  Labels3 L(ImageGeometry::axis_aligned(dims, spacing, origin), 0);
  for (int k = 0; k < dims.z(); ++k)
    for (int j = 0; j < dims.y(); ++j)
      for (int i = 0; i < dims.x(); ++i) L(i, j, k) = shape(L.index_to_world(Vec3(i, j, k)));
  return L;
}

/// Largest distance (from `boundary_distance`) of a voxel whose label differs from the truth,
/// over the voxels whose centre lies within the world z range [zlo, zhi], and 8 pixels or more
/// from the in-plane border of the grid (beyond it a slice's distance transform sees background:
/// a label that touches the border has its inner distances capped by the distance to it).
double worst_mislabel(const Labels3& L, const Shape& truth, const std::function<double(const Vec3&)>& boundary_distance,
                      double zlo = -1e9, double zhi = 1e9, std::size_t* wrong = nullptr) {
  double worst = 0;
  std::size_t n = 0;
  for (int k = 0; k < L.nz(); ++k)
    for (int j = 0; j < L.ny(); ++j)
      for (int i = 0; i < L.nx(); ++i) {
        const Vec3 x = L.index_to_world(Vec3(i, j, k));
        if (x.z() < zlo || x.z() > zhi || std::min({i, j, L.nx() - 1 - i, L.ny() - 1 - j}) < 8) continue;
        if (L(i, j, k) != truth(x)) {
          worst = std::max(worst, boundary_distance(x));
          ++n;
        }
      }
  if (wrong) *wrong = n;
  return worst;
}

TEST(ShapeInterpolation, ObliqueSlabIsExactUpToThePixelsWhereTheStaircaseIsHalfASliceOff) {
  // Between two planes of normal n (45 degrees to the slices), 12 mm apart.
  const Vec3 n = Vec3(1, 0, 1).normalized();
  const Vec3 c(60, 20, 40);  // the slab's cross-section stays inside every slice
  const Shape slab = [&](const Vec3& x) { return std::abs((x - c).dot(n)) < 6.0 ? 1 : 0; };
  const auto dist = [&](const Vec3& x) { return std::abs(std::abs((x - c).dot(n)) - 6.0); };
  const Labels3 thick = render(Vec3i(96, 32, 11), Vec3(1.25, 1.25, 8), slab);
  ShapeInterpolationReport rep;
  const Labels3 fine = interpolate_slices(thick, {}, &rep);
  EXPECT_EQ(rep.input.axis, 2);
  EXPECT_EQ(rep.fine_slices_per_slice, 6);  // 8 / 1.25 = 6.4
  EXPECT_NEAR(fine.spacing().z(), 8.0 / 6, 1e-12);
  EXPECT_NEAR(fine.spacing().x(), 1.25, 1e-12);
  // Inside the stack, away from its two end half-slices (where the slab is cut flat).
  const double zlo = 8.0, zhi = 72.0;
  std::size_t wrong = 0;
  const double err = worst_mislabel(fine, slab, dist, zlo, zhi, &wrong);
  EXPECT_GT(wrong, 0u);
  // Pixel effects only: the zero level is exact to within about half a pixel diagonal.
  EXPECT_LT(err, 1.25) << wrong << " voxels";
  // The staircase (nearest slice) of the same stack: off by up to half a slice along z, i.e.
  // 4 mm x cos 45 = 2.8 mm from the plane.
  const Labels3 stair = resample_to_spacing(thick, fine.spacing(), Interpolation::nearest);
  EXPECT_GT(worst_mislabel(stair, slab, dist, zlo, zhi), 2.0);
}

TEST(ShapeInterpolation, SphereWithinTheChordErrorAndCapsAtHalfASlice) {
  const double R = 24;
  const Vec3 c(40, 40, 44);
  const Shape ball = [&](const Vec3& x) { return (x - c).norm() < R ? 1 : 0; };
  const auto dist = [&](const Vec3& x) { return std::abs((x - c).norm() - R); };
  const Labels3 thick = render(Vec3i(64, 64, 11), Vec3(1.25, 1.25, 8), ball);
  const Labels3 fine = interpolate_slices(thick);
  // Between the labelled slices' centres (z = 20 .. 68, both inside): the in-plane radius
  // rho(z) is interpolated linearly through the signed distance; its chord error grows toward
  // the poles (rho'' = -R^2 / rho^3), 0.33 mm at the equator, 2.4 mm on the chord next to the
  // pole slices (rho 13 -> 21 mm over 8 mm), plus half a pixel.
  EXPECT_LT(worst_mislabel(fine, ball, dist, 28, 60), 1.5);
  EXPECT_LT(worst_mislabel(fine, ball, dist, 20, 68), 3.0);
  // The caps: the first and last labelled slices are held to their outer faces, then nothing.
  int first = -1, last = -1;
  for (int k = 0; k < fine.nz(); ++k) {
    bool any = false;
    for (int j = 0; j < fine.ny() && !any; ++j)
      for (int i = 0; i < fine.nx() && !any; ++i) any = fine(i, j, k) != 0;
    if (any && first < 0) first = k;
    if (any) last = k;
  }
  ASSERT_GE(first, 0);
  const double z_first = fine.index_to_world(Vec3(0, 0, first)).z(), z_last = fine.index_to_world(Vec3(0, 0, last)).z();
  const double dz = fine.spacing().z();
  // Labelled thick slices: k = 3 (z 24) .. 8 (z 64); faces at 20 and 68.
  EXPECT_NEAR(z_first, 20 + dz / 2, 1e-9);
  EXPECT_NEAR(z_last, 68 - dz / 2, 1e-9);
}

TEST(ShapeInterpolation, NestedLabelsThinMovingWallNoLeakNoGap) {
  // A tilted tube: cavity 1 (radius 14 mm) inside a 2.5 mm wall 2, its axis at 40 degrees to the
  // slices, so the wall moves sideways by 6.7 mm (2.7 wall thicknesses) from slice to slice.
  const Vec3 axis = Vec3(std::sin(0.7), 0, std::cos(0.7));
  const Vec3 c(50, 40, 0);
  auto radial = [&](const Vec3& x) {
    const Vec3 d = x - c;
    return (d - d.dot(axis) * axis).norm();
  };
  const Shape tube = [&](const Vec3& x) {
    const double r = radial(x);
    return r < 14 ? 1 : r < 16.5 ? 2 : 0;
  };
  const Labels3 thick = render(Vec3i(96, 64, 8), Vec3(1.25, 1.25, 8), tube, Vec3(0, 0, 4));
  ShapeInterpolationReport rep;
  const Labels3 fine = interpolate_slices(thick, {}, &rep);
  EXPECT_EQ(rep.apex_slice, -1);  // no closure asked for
  // Interpolating each label's own distance would leak here; the nested unions do not, and the
  // seal counts what it closed.
  std::size_t leaks = 0, cavity = 0;
  for (int k = 0; k < fine.nz(); ++k)
    for (int j = 0; j < fine.ny(); ++j)
      for (int i = 0; i < fine.nx(); ++i) {
        if (fine(i, j, k) != 1) continue;
        ++cavity;
        const int nb[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
        for (const auto& o : nb) {
          const int a = i + o[0], b = j + o[1], cc = k + o[2];
          if (!fine.inside(a, b, cc)) continue;
          // beyond the stack's end faces the tube is open, like a base
          const double z = fine.index_to_world(Vec3(a, b, cc)).z();
          if (z < 0 || z > 64) continue;
          if (fine(a, b, cc) == 0) ++leaks;
        }
      }
  EXPECT_GT(cavity, 10000u);
  EXPECT_EQ(leaks, 0u);
  // No gap: every voxel whose interpolated heart (union) holds it has a label, and the wall sits
  // where the truth has it, to within the interpolation error of a 2.5 mm wall.
  const auto dist = [&](const Vec3& x) {
    const double r = radial(x);
    return std::min(std::abs(r - 14), std::abs(r - 16.5));
  };
  EXPECT_LT(worst_mislabel(fine, tube, dist, 8, 56), 1.6);
}

TEST(ShapeInterpolation, ApexClosureCapsTheCavityWithTheWallThickness) {
  // A cavity (1) in a 4 mm wall (2) narrowing from base (z 60, radius 20) to the stack's end
  // (z 4, radius 10): the cavity is in both end slices. The narrow end is the apex and gets a
  // cap of the wall's thickness beyond the stack; the wide end, the base, stays open.
  const Shape cup = [&](const Vec3& x) {
    const double rc = 10 + 10 * (x.z() - 4) / 56, r = std::hypot(x.x() - 40, x.y() - 40);
    return r < rc ? 1 : r < rc + 4 ? 2 : 0;
  };
  const Labels3 thick = render(Vec3i(64, 64, 8), Vec3(1.25, 1.25, 8), cup, Vec3(0, 0, 4));
  ShapeInterpolationParams p;
  p.cavity_label = 1;
  p.wall_label = 2;
  ShapeInterpolationReport rep;
  const Labels3 fine = interpolate_slices(thick, p, &rep);
  EXPECT_EQ(rep.apex_slice, 0);
  EXPECT_EQ(rep.base_slice, 7);
  EXPECT_NEAR(rep.base_normal.z(), 1.0, 1e-12);
  EXPECT_NEAR(rep.base_point_mm.z(), 64.0, 1e-9);  // the last slice's outer face
  EXPECT_NEAR(rep.apex_cap_mm, 4.0, 1.3);           // the wall thickness, to a pixel
  EXPECT_GT(rep.slices_beyond_image, 0);
  // The cavity ends at the apex slice's outer face (z 0) and the wall covers it to -cap.
  double cavity_min_z = 1e9, wall_min_z = 1e9;
  std::size_t open_below = 0, open_above = 0;
  for (int k = 0; k < fine.nz(); ++k)
    for (int j = 0; j < fine.ny(); ++j)
      for (int i = 0; i < fine.nx(); ++i) {
        const double z = fine.index_to_world(Vec3(i, j, k)).z();
        if (fine(i, j, k) == 1) {
          cavity_min_z = std::min(cavity_min_z, z);
          // a cavity voxel whose neighbour along z is background
          for (int dk : {-1, 1})
            if (fine.inside(i, j, k + dk) && fine(i, j, k + dk) == 0) ++(dk < 0 ? open_below : open_above);
        }
        if (fine(i, j, k) == 2) wall_min_z = std::min(wall_min_z, z);
      }
  const double dz = fine.spacing().z();
  EXPECT_NEAR(cavity_min_z, dz / 2, 1e-9);
  EXPECT_LT(wall_min_z, -rep.apex_cap_mm + dz);
  EXPECT_EQ(open_below, 0u);  // closed at the apex
  EXPECT_GT(open_above, 500u);  // open at the base: the whole cavity's last section
}

TEST(ShapeInterpolation, AnySliceAxisAndWorldPositionsKept) {
  // The same oblique slab with the thick axis along i and a rotated affine.
  const Vec3 n = Vec3(1, 1, 0).normalized();
  const Mat3 Rot = Eigen::AngleAxisd(0.5, Vec3(0.3, -1, 0.2).normalized()).toRotationMatrix();
  const Vec3 c(40, 60, 20);
  ImageGeometry g;
  g.dims = Vec3i(11, 96, 32);
  g.affine.block<3, 3>(0, 0) = Rot * Vec3(8, 1.25, 1.25).asDiagonal();
  g.affine.block<3, 1>(0, 3) = Vec3(3, -2, 5);
  const Shape slab = [&](const Vec3& x) { return std::abs((Rot.transpose() * x - c).dot(n)) < 6 ? 1 : 0; };
  Labels3 thick(g, 0);
  for (int k = 0; k < g.dims.z(); ++k)
    for (int j = 0; j < g.dims.y(); ++j)
      for (int i = 0; i < g.dims.x(); ++i) thick(i, j, k) = slab(thick.index_to_world(Vec3(i, j, k)));
  ShapeInterpolationReport rep;
  const Labels3 fine = interpolate_slices(thick, {}, &rep);
  EXPECT_EQ(rep.input.axis, 0);
  EXPECT_NEAR(fine.spacing().x(), 8.0 / 6, 1e-9);
  EXPECT_NEAR(fine.spacing().y(), 1.25, 1e-9);
  // Columns parallel to the input's.
  for (int a = 0; a < 3; ++a) {
    const double cos_a = fine.affine().block<3, 1>(0, a).normalized().dot(g.affine.block<3, 1>(0, a).normalized());
    EXPECT_NEAR(cos_a, 1, 1e-12);
  }
  const auto dist = [&](const Vec3& x) { return std::abs(std::abs((Rot.transpose() * x - c).dot(n)) - 6.0); };
  double worst = 0;
  for (int k = 0; k < fine.nz(); ++k)
    for (int j = 0; j < fine.ny(); ++j)
      for (int i = 0; i < fine.nx(); ++i) {
        const Vec3 x = fine.index_to_world(Vec3(i, j, k));
        const double u = thick.world_to_index(x).x();
        if (u < 1 || u > 9) continue;  // the end slices' half-slabs are cut flat
        if (std::min({j, k, fine.ny() - 1 - j, fine.nz() - 1 - k}) < 8) continue;  // near the grid border
        if (fine(i, j, k) != slab(x)) worst = std::max(worst, dist(x));
      }
  EXPECT_LT(worst, 1.25);
}

TEST(ShapeInterpolation, BadInput) {
  const Labels3 empty(Vec3i(8, 8, 4), Vec3(1, 1, 8), 0);
  EXPECT_EQ(test::input_error([&] { interpolate_slices(empty); }, "empty").field(), "labels");
  Labels3 one = empty;
  one(4, 4, 2) = 1;
  ShapeInterpolationParams p;
  p.slice_spacing_mm = -1;
  EXPECT_EQ(test::input_error([&] { interpolate_slices(one, p); }, "negative spacing").field(), "slice_spacing_mm");
  p = {};
  p.cavity_label = 1;
  EXPECT_EQ(test::input_error([&] { interpolate_slices(one, p); }, "cavity without wall").field(), "wall_label");
  // A single labelled voxel: a 1-pixel column half a slice either side of its slice.
  const Labels3 f = interpolate_slices(one);
  std::size_t n = 0;
  for (std::size_t i = 0; i < f.size(); ++i) n += f[i] != 0;
  EXPECT_EQ(n, 8u);  // 8 mm slices of 1 mm pixels -> 8 fine slices of 1 mm
}

}  // namespace
}  // namespace proheart
