// Ball morphology against its definitions, evaluated by brute force over the ball's offsets on
// small random masks with anisotropic voxels; every voxel must agree exactly.

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "image/morphology.h"

namespace proheart {
namespace {

Mask3 random_mask(const Vec3i& dims, const Vec3& spacing, double density, unsigned seed) {
  Mask3 m(dims, spacing);
  std::mt19937 rng(seed);
  std::bernoulli_distribution on(density);
  for (auto& v : m.voxels()) v = on(rng) ? 1 : 0;
  return m;
}

/// Offsets in the ball: (wx^2 dx^2 + wy^2 dy^2) + wz^2 dz^2 <= r^2.
std::vector<Vec3i> ball(const Vec3& w, double r) {
  std::vector<Vec3i> out;
  const Vec3i R = (Vec3(r, r, r).array() / w.array()).ceil().cast<int>() + 1;
  for (int dz = -R.z(); dz <= R.z(); ++dz)
    for (int dy = -R.y(); dy <= R.y(); ++dy)
      for (int dx = -R.x(); dx <= R.x(); ++dx) {
        const double x = dx, y = dy, z = dz;
        if ((w.x() * w.x() * (x * x) + w.y() * w.y() * (y * y)) + w.z() * w.z() * (z * z) <= r * r)
          out.emplace_back(dx, dy, dz);
      }
  return out;
}

/// Mask value on the infinite grid: 0 outside.
int at(const Mask3& m, const Vec3i& p) { return m.inside(p.x(), p.y(), p.z()) && m(p.x(), p.y(), p.z()) ? 1 : 0; }

Mask3 brute_dilate(const Mask3& m, const std::vector<Vec3i>& B) {
  Mask3 out(m.geometry(), 0);
  for (int k = 0; k < m.nz(); ++k)
    for (int j = 0; j < m.ny(); ++j)
      for (int i = 0; i < m.nx(); ++i)
        for (const Vec3i& o : B)
          if (at(m, Vec3i(i, j, k) + o)) {
            out(i, j, k) = 1;
            break;
          }
  return out;
}

Mask3 brute_erode(const Mask3& m, const std::vector<Vec3i>& B) {
  Mask3 out(m.geometry(), 0);
  for (int k = 0; k < m.nz(); ++k)
    for (int j = 0; j < m.ny(); ++j)
      for (int i = 0; i < m.nx(); ++i) {
        bool all = true;
        for (const Vec3i& o : B) all = all && at(m, Vec3i(i, j, k) + o);
        out(i, j, k) = all ? 1 : 0;
      }
  return out;
}

/// Closing on the infinite grid: x stays iff every y in ball(x) (inside the grid or not) has
/// some mask voxel in ball(y).
Mask3 brute_close(const Mask3& m, const std::vector<Vec3i>& B) {
  Mask3 out(m.geometry(), 0);
  for (int k = 0; k < m.nz(); ++k)
    for (int j = 0; j < m.ny(); ++j)
      for (int i = 0; i < m.nx(); ++i) {
        bool all = true;
        for (const Vec3i& o : B) {
          bool any = false;
          for (const Vec3i& q : B) any = any || at(m, Vec3i(i, j, k) + o + q);
          all = all && any;
          if (!all) break;
        }
        out(i, j, k) = all ? 1 : 0;
      }
  return out;
}

void expect_equal(const Mask3& got, const Mask3& want) {
  ASSERT_EQ(got.dims(), want.dims());
  std::size_t bad = 0;
  for (std::size_t n = 0; n < got.size(); ++n) bad += got[n] != want[n];
  EXPECT_EQ(bad, 0u) << "voxels differ out of " << got.size();
}

struct Case {
  Vec3i dims;
  Vec3 spacing;
  double density;
};

const Case kCases[] = {
    {{11, 9, 7}, {1, 1, 1}, 0.2},
    {{13, 10, 9}, {0.7, 1.0, 1.6}, 0.1},
    {{9, 14, 12}, {1.2, 0.5, 0.9}, 0.6},
    {{19, 17, 5}, {0.6, 0.8, 2.5}, 0.85},
    {{10, 9, 17}, {1.0, 0.9, 0.4}, 0.5},  // fine z: the z pass takes the lower envelope
};
const double kRadii[] = {0.5, 1.0, 1.3, 2.0, 2.9, 4.2};

TEST(Morphology, DilateAndErodeMatchBruteForce) {
  unsigned seed = 11;
  for (const Case& c : kCases) {
    const Mask3 m = random_mask(c.dims, c.spacing, c.density, seed++);
    for (double r : kRadii) {
      SCOPED_TRACE(::testing::Message() << "dims " << c.dims.transpose() << " r " << r);
      const auto B = ball(c.spacing, r);
      expect_equal(dilate(m, r), brute_dilate(m, B));
      expect_equal(erode(m, r), brute_erode(m, B));
    }
  }
}

TEST(Morphology, OpenAndCloseMatchBruteForce) {
  unsigned seed = 23;
  for (const Case& c : kCases) {
    const Mask3 m = random_mask(c.dims, c.spacing, c.density, seed++);
    for (double r : {0.9, 1.6, 2.5}) {
      SCOPED_TRACE(::testing::Message() << "dims " << c.dims.transpose() << " r " << r);
      const auto B = ball(c.spacing, r);
      expect_equal(opening(m, r), brute_dilate(brute_erode(m, B), B));
      expect_equal(closing(m, r), brute_close(m, B));
    }
  }
}

TEST(Morphology, OrderingAndBorder) {
  const Mask3 m = random_mask({20, 18, 16}, {0.9, 1.1, 1.4}, 0.7, 5);
  const Mask3 e = erode(m, 1.5), d = dilate(m, 1.5), o = opening(m, 1.5), c = closing(m, 1.5);
  for (std::size_t n = 0; n < m.size(); ++n) {
    const int v = m[n] != 0;
    EXPECT_LE(e[n], v);
    EXPECT_GE(d[n], v);
    EXPECT_LE(o[n], v);
    EXPECT_GE(c[n], v);
  }
  // A full mask touches the border everywhere: erosion removes the voxels within r of it.
  const Mask3 full({10, 10, 10}, {1, 1, 1}, 1);
  const Mask3 ef = erode(full, 2.0);
  EXPECT_EQ(ef(0, 5, 5), 0);
  EXPECT_EQ(ef(1, 5, 5), 0);
  EXPECT_EQ(ef(2, 5, 5), 1);
  EXPECT_EQ(ef(7, 5, 5), 1);
  EXPECT_EQ(ef(8, 5, 5), 0);
  // Closing a full mask keeps it full.
  const Mask3 cf = closing(full, 3.0);
  for (auto v : cf.voxels()) EXPECT_EQ(v, 1);
}

TEST(Morphology, RadiusZeroIsIdentityAndNonBinaryInput) {
  Mask3 m = random_mask({6, 7, 8}, {1, 1, 1}, 0.4, 3);
  for (auto& v : m.voxels()) v = v ? 255 : 0;
  for (MorphologyOp op : {MorphologyOp::erode, MorphologyOp::dilate, MorphologyOp::open, MorphologyOp::close}) {
    const Mask3 r = morphology(m, op, 0.0);
    for (std::size_t n = 0; n < m.size(); ++n) EXPECT_EQ(r[n], m[n] ? 1 : 0);
  }
  const auto B = ball(Vec3(1, 1, 1), 1.5);
  Mask3 m01 = m;
  for (auto& v : m01.voxels()) v = v ? 1 : 0;
  expect_equal(dilate(m, 1.5), brute_dilate(m01, B));
}

TEST(Morphology, BallRadiusInVoxels) {
  const ImageGeometry g = ImageGeometry::axis_aligned({10, 10, 10}, {0.5, 1.0, 3.0});
  EXPECT_EQ(ball_radius_voxels(g, 3.0), Vec3i(6, 3, 1));
  EXPECT_EQ(ball_radius_voxels(g, 2.9), Vec3i(5, 2, 0));
}

TEST(Morphology, BadArguments) {
  const Mask3 m({4, 4, 4}, {1, 1, 1}, 1);
  EXPECT_THROW(erode(m, -1), InputError);
  EXPECT_THROW(closing(m, std::numeric_limits<double>::infinity()), InputError);
  try {
    parse_morphology_op("thin");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "op");
    EXPECT_NE(std::string(e.what()).find("thin"), std::string::npos);
  }
  EXPECT_EQ(parse_morphology_op("close"), MorphologyOp::close);
}

}  // namespace
}  // namespace proheart
