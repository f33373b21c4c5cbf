// Resampling reproduces linear functions of world coordinates exactly and keeps the world
// extent; cropping keeps every voxel at its world position.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "image/resample.h"

namespace proheart {
namespace {

Mat4 oblique_affine(const Vec3& spacing) {
  Mat4 A = Mat4::Identity();
  const Mat3 R = Eigen::AngleAxisd(0.6, Vec3(0.2, 1, -0.4).normalized()).toRotationMatrix();
  A.block<3, 3>(0, 0) = R * spacing.asDiagonal();
  A.block<3, 1>(0, 3) = Vec3(-30, 20, 11);
  return A;
}

double linear(const Vec3& x) { return 2.0 + 0.5 * x.x() - 1.25 * x.y() + 0.75 * x.z(); }

TEST(Resample, LinearFunctionIsReproducedExactly) {
  const Vec3 spacing(1.0, 1.2, 2.0);
  Image3<double> img(ImageGeometry{Vec3i(20, 16, 10), oblique_affine(spacing)});
  for (int k = 0; k < img.nz(); ++k)
    for (int j = 0; j < img.ny(); ++j)
      for (int i = 0; i < img.nx(); ++i) img(i, j, k) = linear(img.index_to_world(Vec3(i, j, k)));
  for (const Vec3& to : {Vec3(2.5, 1.7, 3.0), Vec3(0.6, 0.5, 1.1)}) {
    const Image3<double> r = resample_to_spacing(img, to, Interpolation::linear);
    EXPECT_TRUE(r.spacing().isApprox(to, 1e-12));
    // Same orientation: the columns are parallel to the old ones.
    for (int a = 0; a < 3; ++a) {
      const Vec3 c_new = r.affine().block<3, 1>(0, a).normalized();
      const Vec3 c_old = img.affine().block<3, 1>(0, a).normalized();
      EXPECT_NEAR(c_new.dot(c_old), 1.0, 1e-12);
    }
    // Same world extent, up to the rounding of the voxel count (half a new voxel per side).
    for (int a = 0; a < 3; ++a) EXPECT_LE(std::abs(r.dims()[a] * to[a] - img.dims()[a] * spacing[a]), 0.5 * to[a] + 1e-9);
    std::size_t checked = 0;
    for (int k = 0; k < r.nz(); ++k)
      for (int j = 0; j < r.ny(); ++j)
        for (int i = 0; i < r.nx(); ++i) {
          const Vec3 x = r.index_to_world(Vec3(i, j, k));
          const Vec3 p = img.world_to_index(x);
          // Exact wherever the sample lies between the old outer voxel centres.
          if ((p.array() < -1e-9).any() || (p.array() > (img.dims().cast<double>().array() - 1 + 1e-9)).any()) continue;
          ASSERT_NEAR(r(i, j, k), linear(x), 1e-9) << i << " " << j << " " << k;
          ++checked;
        }
    EXPECT_GT(checked, r.size() / 2);
  }
}

TEST(Resample, NearestKeepsLabelsAndFirstFaceStays) {
  Labels3 lab({12, 9, 6}, {1.0, 1.0, 3.0});
  std::mt19937 rng(4);
  for (auto& v : lab.voxels()) v = static_cast<std::int32_t>(rng() % 4) * 10;
  const Labels3 r = resample_to_spacing(lab, Vec3(0.5, 1.5, 1.0), Interpolation::nearest);
  EXPECT_EQ(r.dims(), Vec3i(24, 6, 18));
  // The outer face of voxel 0: old centre - w/2 = new centre - w'/2.
  const Vec3 old_face = lab.index_to_world(Vec3(-0.5, -0.5, -0.5));
  const Vec3 new_face = r.index_to_world(Vec3(-0.5, -0.5, -0.5));
  EXPECT_NEAR((old_face - new_face).norm(), 0.0, 1e-12);
  for (int k = 0; k < r.nz(); ++k)
    for (int j = 0; j < r.ny(); ++j)
      for (int i = 0; i < r.nx(); ++i) {
        const Vec3 p = lab.world_to_index(r.index_to_world(Vec3(i, j, k)));
        const Vec3i q = (p.array() + 0.5).floor().cast<int>().cwiseMax(0).cwiseMin(lab.dims().array() - 1);
        ASSERT_EQ(r(i, j, k), lab(q.x(), q.y(), q.z()));
      }
  // Linear on integers rounds: a uint8 ramp stays within its range.
  Image3<std::uint8_t> u({4, 1, 1}, {1, 1, 1});
  for (int i = 0; i < 4; ++i) u(i, 0, 0) = static_cast<std::uint8_t>(i * 85);
  const auto ur = resample_to_spacing(u, Vec3(0.5, 1, 1), Interpolation::linear);
  EXPECT_EQ(ur(0, 0, 0), 0);
  EXPECT_EQ(ur(2, 0, 0), 64);  // old index 0.75 -> 63.75, rounded
  EXPECT_EQ(ur(7, 0, 0), 255);
  EXPECT_THROW(resample_to_spacing(u, Vec3(0, 1, 1), Interpolation::linear), InputError);
}

TEST(Crop, KeepsWorldPositionsAndMargin) {
  Image3<float> img(ImageGeometry{Vec3i(20, 18, 12), oblique_affine(Vec3(0.5, 1.0, 2.0))});
  for (std::size_t n = 0; n < img.size(); ++n) img[n] = static_cast<float>(n);
  Mask3 m = img.like<std::uint8_t>(0);
  m(8, 5, 4) = 1;
  m(11, 9, 6) = 1;
  const IndexBox b = mask_bounding_box(m);
  EXPECT_EQ(b.lo, Vec3i(8, 5, 4));
  EXPECT_EQ(b.hi, Vec3i(12, 10, 7));
  // 2 mm margin: 4 voxels along x (0.5 mm), 2 along y, 1 along z.
  const Image3<float> c = crop_to_mask(img, m, 2.0);
  EXPECT_EQ(c.dims(), Vec3i(4 + 8, 5 + 4, 3 + 2));
  for (int k = 0; k < c.nz(); ++k)
    for (int j = 0; j < c.ny(); ++j)
      for (int i = 0; i < c.nx(); ++i) {
        const Vec3 p = img.world_to_index(c.index_to_world(Vec3(i, j, k)));
        const Vec3i q = p.array().round().cast<int>();
        ASSERT_NEAR((p - q.cast<double>()).norm(), 0.0, 1e-9);
        ASSERT_EQ(c(i, j, k), img(q.x(), q.y(), q.z()));
      }
  // The margin is clipped at the grid.
  const Image3<float> big = crop_to_mask(img, m, 100.0);
  EXPECT_EQ(big.dims(), img.dims());
  EXPECT_TRUE(big.geometry().same_grid(img.geometry()));
  // Empty masks and other grids are refused.
  try {
    crop_to_mask(img, img.like<std::uint8_t>(0), 1.0);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "mask");
  }
  EXPECT_THROW(crop_to_mask(img, Mask3({3, 3, 3}, {1, 1, 1}, 1), 1.0), InputError);
  EXPECT_THROW(crop_to_mask(img, m, -1.0), InputError);
}

}  // namespace
}  // namespace proheart
