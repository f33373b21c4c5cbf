// Gaussian smoothing against its moments (an impulse spreads to mass 1 and variance sigma^2 in
// mm^2 along each world axis) and gradients of linear ramps, exact also on oblique affines.

#include <gtest/gtest.h>

#include <cmath>

#include "image/filters.h"

namespace proheart {
namespace {

struct Moments {
  double mass = 0;
  Vec3 mean = Vec3::Zero();
  Mat3 cov = Mat3::Zero();
};

Moments moments(const Image3<double>& img) {
  Moments m;
  for (int k = 0; k < img.nz(); ++k)
    for (int j = 0; j < img.ny(); ++j)
      for (int i = 0; i < img.nx(); ++i) {
        const double v = img(i, j, k);
        m.mass += v;
        m.mean += v * img.index_to_world(Vec3(i, j, k));
      }
  m.mean /= m.mass;
  for (int k = 0; k < img.nz(); ++k)
    for (int j = 0; j < img.ny(); ++j)
      for (int i = 0; i < img.nx(); ++i) {
        const Vec3 d = img.index_to_world(Vec3(i, j, k)) - m.mean;
        m.cov += img(i, j, k) * d * d.transpose();
      }
  m.cov /= m.mass;
  return m;
}

TEST(Gaussian, ImpulseHasUnitMassAndVarianceSigmaSquared) {
  const Vec3 spacing(0.8, 1.0, 1.5);
  Image3<double> img({41, 41, 41}, spacing, 0.0);
  img(20, 20, 20) = 1.0;
  const double sigma = 2.0;
  // With a wide cut the sampled Gaussian's variance equals sigma^2 to ~1e-7 (the tail beyond 6
  // sigma and the aliasing of a sampled Gaussian with >= 1.3 voxels per sigma are both below).
  GaussianParams wide{sigma, 6.0};
  const Moments m = moments(gaussian_smooth(img, wide));
  EXPECT_NEAR(m.mass, 1.0, 1e-12);
  EXPECT_NEAR((m.mean - img.index_to_world(Vec3(20, 20, 20))).norm(), 0.0, 1e-9);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(m.cov(a, a), sigma * sigma, 1e-6 * sigma * sigma);
  EXPECT_NEAR(m.cov(0, 1), 0.0, 1e-9);
  EXPECT_NEAR(m.cov(1, 2), 0.0, 1e-9);
  // The default cut at 4 sigma loses the tail: variance smaller by at most the tail's share,
  // 2 (4 phi(4) + Q(4)) = 1.1e-3 of sigma^2 (more of the tail is kept by the ceil of the radius).
  const Moments d = moments(gaussian_smooth(img, GaussianParams{sigma, 4.0}));
  EXPECT_NEAR(d.mass, 1.0, 1e-12);
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(d.cov(a, a), sigma * sigma);
    EXPECT_GE(d.cov(a, a), sigma * sigma * (1 - 1.2e-3));
  }
}

TEST(Gaussian, ConstantImageUnchangedAndBordersClamped) {
  Image3<float> c({17, 9, 12}, {0.7, 1.2, 2.0}, 3.25f);
  const Image3<float> s = gaussian_smooth(c, GaussianParams{3.0, 4.0});
  for (float v : s.voxels()) EXPECT_NEAR(v, 3.25f, 3.25f * 4e-7f);
  // A step along x: smoothing keeps the values within the range and is symmetric about it.
  Image3<double> step({30, 3, 3}, {1, 1, 1}, 0.0);
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 15; i < 30; ++i) step(i, j, k) = 1.0;
  const Image3<double> t = gaussian_smooth(step, GaussianParams{2.0, 4.0});
  for (int i = 0; i < 15; ++i) EXPECT_NEAR(t(i, 1, 1) + t(29 - i, 1, 1), 1.0, 1e-12);
  EXPECT_NEAR(t(0, 1, 1), 0.0, 1e-12);  // the border is extended by its own value (0)
  EXPECT_NEAR(t(29, 0, 2), 1.0, 1e-12);
}

TEST(Gaussian, BadParameters) {
  const Image3<float> c({3, 3, 3}, {1, 1, 1}, 1.0f);
  EXPECT_THROW(gaussian_smooth(c, GaussianParams{-1.0, 4.0}), InputError);
  EXPECT_THROW(gaussian_smooth(c, GaussianParams{1.0, 0.5}), InputError);
  const Image3<float> same = gaussian_smooth(c, GaussianParams{0.0, 4.0});
  EXPECT_EQ(same.voxels(), c.voxels());
}

void expect_ramp_gradient(const Mat4& affine, const Vec3& a) {
  Image3<double> img(ImageGeometry{Vec3i(9, 7, 6), affine}, 0.0);
  for (int k = 0; k < img.nz(); ++k)
    for (int j = 0; j < img.ny(); ++j)
      for (int i = 0; i < img.nx(); ++i) img(i, j, k) = a.dot(img.index_to_world(Vec3(i, j, k))) + 4.0;
  const Gradient3<double> g = gradient(img);
  for (std::size_t n = 0; n < img.size(); ++n) {
    ASSERT_NEAR(g.x[n], a.x(), 1e-9);
    ASSERT_NEAR(g.y[n], a.y(), 1e-9);
    ASSERT_NEAR(g.z[n], a.z(), 1e-9);
  }
}

TEST(Gradient, LinearRampExactOnAxisAlignedObliqueAndShearedGrids) {
  const Vec3 a(0.3, -1.7, 2.2);  // intensity per mm
  Mat4 A = Mat4::Identity();
  A.block<3, 3>(0, 0) = Vec3(0.7, 1.3, 2.5).asDiagonal();
  expect_ramp_gradient(A, a);
  const Mat3 R = Eigen::AngleAxisd(0.9, Vec3(1, -2, 0.5).normalized()).toRotationMatrix();
  A.block<3, 3>(0, 0) = R * Vec3(0.7, 1.3, 2.5).asDiagonal();
  A.block<3, 1>(0, 3) = Vec3(-40, 12, 7);
  expect_ramp_gradient(A, a);
  Mat3 S = Mat3::Identity();
  S(0, 1) = 0.4;
  S(2, 0) = -0.3;
  A.block<3, 3>(0, 0) = R * S * Vec3(0.7, 1.3, 2.5).asDiagonal();
  expect_ramp_gradient(A, a);
}

TEST(Gradient, FloatImageAndUnitAxis) {
  Image3<float> img({5, 1, 4}, {2, 1, 1}, 0.0f);
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i < 5; ++i) img(i, 0, k) = static_cast<float>(3 * 2 * i - k);
  const Gradient3<float> g = gradient(img);
  for (std::size_t n = 0; n < img.size(); ++n) {
    EXPECT_FLOAT_EQ(g.x[n], 3.0f);
    EXPECT_FLOAT_EQ(g.y[n], 0.0f);
    EXPECT_FLOAT_EQ(g.z[n], -1.0f);
  }
}

}  // namespace
}  // namespace proheart
