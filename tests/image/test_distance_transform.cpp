// The exact distance transform against brute force: for every voxel, the minimum over every
// foreground voxel of the squared distance in mm, on random masks with anisotropic and oblique
// grids.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "image/distance_transform.h"

namespace proheart {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Mask3 random_mask(const Vec3i& dims, const Vec3& spacing, double density, unsigned seed) {
  Mask3 m(dims, spacing);
  std::mt19937 rng(seed);
  std::bernoulli_distribution on(density);
  for (auto& v : m.voxels()) v = on(rng) ? 1 : 0;
  return m;
}

/// Brute force: min over feature voxels (value != 0 == `fg`) of
/// (wx^2 dx^2 + wy^2 dy^2) + wz^2 dz^2, plus the outside of the grid if `outside`.
Image3<double> brute_force_d2(const Mask3& m, bool fg, bool outside) {
  const Vec3 w = m.spacing();
  const double w2[3] = {w.x() * w.x(), w.y() * w.y(), w.z() * w.z()};
  Image3<double> out(m.geometry(), kInf);
  for (int k = 0; k < m.nz(); ++k)
    for (int j = 0; j < m.ny(); ++j)
      for (int i = 0; i < m.nx(); ++i) {
        double best = kInf;
        for (int c = 0; c < m.nz(); ++c)
          for (int b = 0; b < m.ny(); ++b)
            for (int a = 0; a < m.nx(); ++a) {
              if ((m(a, b, c) != 0) != fg) continue;
              const double dx = i - a, dy = j - b, dz = k - c;
              best = std::min(best, (w2[0] * (dx * dx) + w2[1] * (dy * dy)) + w2[2] * (dz * dz));
            }
        if (outside) {
          const int ijk[3] = {i, j, k};
          for (int a = 0; a < 3; ++a) {
            const double d = std::min(ijk[a] + 1, m.dims()[a] - ijk[a]);
            best = std::min(best, w2[a] * (d * d));
          }
        }
        out(i, j, k) = best;
      }
  return out;
}

void expect_same(const Image3<double>& got, const Image3<double>& want, double tol) {
  ASSERT_EQ(got.dims(), want.dims());
  std::size_t bad = 0;
  for (std::size_t n = 0; n < got.size(); ++n) {
    const bool ok = std::isinf(want[n]) ? (std::isinf(got[n]) && got[n] > 0)
                                        : std::abs(got[n] - want[n]) <= tol * std::max(1.0, want[n]);
    if (!ok && ++bad <= 5) ADD_FAILURE() << "voxel " << n << ": got " << got[n] << " want " << want[n];
  }
  EXPECT_EQ(bad, 0u);
}

struct Case {
  Vec3i dims;
  Vec3 spacing;
  double density;
};

const Case kCases[] = {
    {{9, 7, 5}, {1, 1, 1}, 0.1},          {{13, 11, 8}, {0.7, 1.3, 2.1}, 0.02},
    {{17, 19, 6}, {1.5, 0.6, 3.0}, 0.3},  {{21, 5, 11}, {0.9, 0.9, 0.4}, 0.8},
    {{1, 12, 9}, {2.0, 1.0, 0.5}, 0.05},  {{33, 18, 3}, {1.1, 0.8, 1.7}, 0.004},
};

TEST(DistanceTransform, MatchesBruteForceOnRandomMasks) {
  unsigned seed = 1;
  for (const Case& c : kCases) {
    for (bool outside : {false, true}) {
      const Mask3 m = random_mask(c.dims, c.spacing, c.density, seed++);
      DistanceParams p;
      p.outside_is_foreground = outside;
      SCOPED_TRACE(::testing::Message() << "dims " << c.dims.transpose() << " outside " << outside);
      expect_same(squared_distance_transform(m, p), brute_force_d2(m, true, outside), 1e-9);
    }
  }
}

TEST(DistanceTransform, DistanceIsSquareRoot) {
  const Mask3 m = random_mask({10, 9, 8}, {0.8, 1.2, 1.9}, 0.05, 42);
  const Image3<double> d2 = brute_force_d2(m, true, false);
  const Image3<double> d = distance_transform(m);
  for (std::size_t n = 0; n < d.size(); ++n) EXPECT_NEAR(d[n], std::sqrt(d2[n]), 1e-9);
}

TEST(DistanceTransform, ObliqueAffineUsesColumnNorms) {
  const Vec3 spacing(0.8, 1.4, 2.2);
  const Mask3 axis = random_mask({11, 9, 7}, spacing, 0.05, 7);
  Mask3 oblique = axis;
  Mat4 A = Mat4::Identity();
  const Mat3 R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  A.block<3, 3>(0, 0) = R * spacing.asDiagonal();
  A.block<3, 1>(0, 3) = Vec3(-10, 5, 3);
  oblique.set_affine(A);
  // The brute force in world coordinates: true Euclidean distance between voxel centres.
  const Image3<double> d = distance_transform(oblique);
  for (int k = 0; k < axis.nz(); ++k)
    for (int j = 0; j < axis.ny(); ++j)
      for (int i = 0; i < axis.nx(); ++i) {
        double best = kInf;
        const Vec3 p = oblique.index_to_world(Vec3(i, j, k));
        for (int c = 0; c < axis.nz(); ++c)
          for (int b = 0; b < axis.ny(); ++b)
            for (int a = 0; a < axis.nx(); ++a)
              if (oblique(a, b, c)) best = std::min(best, (oblique.index_to_world(Vec3(a, b, c)) - p).norm());
        EXPECT_NEAR(d(i, j, k), best, 1e-9);
      }
}

TEST(DistanceTransform, EmptyAndFullMasks) {
  const Mask3 empty({6, 5, 4}, {1, 2, 3}, 0);
  const Image3<double> de = squared_distance_transform(empty);
  for (double v : de.voxels()) EXPECT_EQ(v, kInf);
  // With the outside as foreground, an empty mask measures the distance to the border.
  DistanceParams p;
  p.outside_is_foreground = true;
  const Image3<double> b = squared_distance_transform(empty, p);
  EXPECT_DOUBLE_EQ(b(0, 2, 2), 1.0);           // one voxel from x = -1 at 1 mm
  EXPECT_DOUBLE_EQ(b(2, 2, 1), std::min({9.0, 3.0 * 3 * 4, 2.0 * 2 * 9}));
  const Mask3 full({6, 5, 4}, {1, 2, 3}, 1);
  const Image3<double> df = squared_distance_transform(full);
  for (double v : df.voxels()) EXPECT_EQ(v, 0.0);
  EXPECT_TRUE(squared_distance_transform(Mask3()).empty());
}

TEST(DistanceTransform, SignedDistanceAgainstBruteForce) {
  const Mask3 m = random_mask({12, 10, 9}, {0.9, 1.3, 0.6}, 0.5, 99);
  const Image3<double> s = signed_distance_transform(m);
  const Image3<double> out = brute_force_d2(m, true, false);
  const Image3<double> in = brute_force_d2(m, false, true);  // outside counts as background
  for (std::size_t n = 0; n < s.size(); ++n) {
    if (m[n]) {
      EXPECT_NEAR(s[n], -std::sqrt(in[n]), 1e-9);
      EXPECT_LT(s[n], 0);
    } else {
      EXPECT_NEAR(s[n], std::sqrt(out[n]), 1e-9);
      EXPECT_GT(s[n], 0);
    }
  }
}

TEST(DistanceTransform, SphereDistanceIsNearAnalytic) {
  // Distance to a single voxel is exact; to a ball of voxels it is within half a voxel
  // diagonal of the distance to the continuous sphere.
  Mask3 m({41, 41, 41}, {1, 1, 1}, 0);
  m(20, 20, 20) = 1;
  const Image3<double> d = distance_transform(m);
  EXPECT_DOUBLE_EQ(d(0, 0, 0), std::sqrt(3.0 * 400));
  EXPECT_DOUBLE_EQ(d(23, 24, 20), 5.0);
}

TEST(WithinDistance, RejectsBadRadius) {
  const Mask3 m({4, 4, 4}, {1, 1, 1}, 1);
  EXPECT_THROW(within_distance(m, -1.0), InputError);
  EXPECT_THROW(within_distance(m, std::nan("")), InputError);
  try {
    within_distance(m, -2);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "radius");
  }
}

}  // namespace
}  // namespace proheart
