// Connected components on constructed masks with known counts for each connectivity, against a
// breadth-first flood fill on random masks, and hole filling of a hollow sphere.

#include <gtest/gtest.h>

#include <cstdlib>
#include <deque>
#include <map>
#include <random>

#include "image/components.h"

namespace proheart {
namespace {

void fill_box(Mask3& m, Vec3i lo, Vec3i hi_incl, std::uint8_t v = 1) {
  for (int k = lo.z(); k <= hi_incl.z(); ++k)
    for (int j = lo.y(); j <= hi_incl.y(); ++j)
      for (int i = lo.x(); i <= hi_incl.x(); ++i) m(i, j, k) = v;
}

TEST(Components, CubesTouchingAtAFaceAnEdgeOrACorner) {
  // Two 3x3x3 cubes: sharing a face, only an edge, only a corner.
  struct Case {
    Vec3i second_lo;
    int n6, n18, n26;
  };
  for (const Case& c : {Case{{4, 1, 1}, 1, 1, 1}, Case{{4, 4, 1}, 2, 1, 1}, Case{{4, 4, 4}, 2, 2, 1}}) {
    Mask3 m({9, 9, 9}, {1, 1, 1}, 0);
    fill_box(m, {1, 1, 1}, {3, 3, 3});
    fill_box(m, c.second_lo, c.second_lo + Vec3i(2, 2, 2));
    EXPECT_EQ(connected_components(m, 6).count, c.n6) << c.second_lo.transpose();
    EXPECT_EQ(connected_components(m, 18).count, c.n18) << c.second_lo.transpose();
    EXPECT_EQ(connected_components(m, 26).count, c.n26) << c.second_lo.transpose();
  }
}

TEST(Components, SizesOrderAndKeepLargest) {
  Mask3 m({12, 10, 8}, {1, 2, 3}, 0);
  fill_box(m, {0, 0, 0}, {1, 1, 1});        // 8 voxels, first in storage order
  fill_box(m, {5, 5, 4}, {9, 8, 6});        // 5*4*3 = 60 voxels
  m(11, 9, 7) = 1;                           // 1 voxel, last
  const Components c = connected_components(m, 6);
  ASSERT_EQ(c.count, 3);
  EXPECT_EQ(c.sizes[1], 8);
  EXPECT_EQ(c.sizes[2], 60);
  EXPECT_EQ(c.sizes[3], 1);
  EXPECT_EQ(c.sizes[0], static_cast<std::int64_t>(m.size()) - 69);
  EXPECT_EQ(c.labels(0, 0, 0), 1);
  EXPECT_EQ(c.labels(7, 6, 5), 2);
  EXPECT_EQ(c.labels(11, 9, 7), 3);
  const Mask3 big = keep_largest_component(m, 6);
  for (int k = 0; k < m.nz(); ++k)
    for (int j = 0; j < m.ny(); ++j)
      for (int i = 0; i < m.nx(); ++i) EXPECT_EQ(big(i, j, k), c.labels(i, j, k) == 2 ? 1 : 0);
  const Mask3 none = keep_largest_component(Mask3({3, 3, 3}, {1, 1, 1}, 0));
  for (auto v : none.voxels()) EXPECT_EQ(v, 0);
}

/// Independent labelling: breadth-first flood fill over the full neighbourhood.
std::vector<int> flood_labels(const Mask3& m, int conn, int& count) {
  std::vector<int> lab(m.size(), 0);
  count = 0;
  const int maxl1 = conn == 6 ? 1 : conn == 18 ? 2 : 3;
  for (int k = 0; k < m.nz(); ++k)
    for (int j = 0; j < m.ny(); ++j)
      for (int i = 0; i < m.nx(); ++i) {
        if (!m(i, j, k) || lab[m.index(i, j, k)]) continue;
        ++count;
        std::deque<Vec3i> q{Vec3i(i, j, k)};
        lab[m.index(i, j, k)] = count;
        while (!q.empty()) {
          const Vec3i p = q.front();
          q.pop_front();
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const int l1 = std::abs(dx) + std::abs(dy) + std::abs(dz);
                if (l1 == 0 || l1 > maxl1) continue;
                const Vec3i r = p + Vec3i(dx, dy, dz);
                if (!m.inside(r.x(), r.y(), r.z()) || !m(r.x(), r.y(), r.z())) continue;
                int& L = lab[m.index(r.x(), r.y(), r.z())];
                if (!L) {
                  L = count;
                  q.push_back(r);
                }
              }
        }
      }
  return lab;
}

TEST(Components, MatchFloodFillOnRandomMasks) {
  std::mt19937 rng(3);
  for (double density : {0.15, 0.3, 0.5}) {
    Mask3 m({23, 17, 13}, {1, 1, 1}, 0);
    std::bernoulli_distribution on(density);
    for (auto& v : m.voxels()) v = on(rng);
    for (int conn : {6, 18, 26}) {
      int count = 0;
      const std::vector<int> want = flood_labels(m, conn, count);
      const Components c = connected_components(m, conn);
      ASSERT_EQ(c.count, count) << "density " << density << " conn " << conn;
      // Same partition with the same numbering (both number by first voxel in storage order).
      for (std::size_t n = 0; n < m.size(); ++n) ASSERT_EQ(c.labels[n], want[n]);
      std::vector<std::int64_t> sizes(count + 1, 0);
      for (int l : want) ++sizes[l];
      EXPECT_EQ(c.sizes, sizes);
    }
  }
}

TEST(FillHoles, HollowSphereBecomesABall) {
  const int n = 25;
  Mask3 shell({n, n, n}, {1, 1, 1}, 0), ball({n, n, n}, {1, 1, 1}, 0);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double r = Vec3(i - 12, j - 12, k - 12).norm();
        shell(i, j, k) = r <= 9 && r > 6;
        ball(i, j, k) = r <= 9;
      }
  for (int conn : {6, 18, 26}) {
    const Mask3 f = fill_holes(shell, conn);
    for (std::size_t i = 0; i < f.size(); ++i) ASSERT_EQ(f[i], ball[i]) << "conn " << conn;
  }
  // A cut through the shell to the outside: the cavity is no longer a hole.
  Mask3 open = shell;
  fill_box(open, {12, 12, 12}, {12, 12, n - 1}, 0);
  const Mask3 f = fill_holes(open, 26);
  EXPECT_EQ(f(12, 12, 12), 0);
  EXPECT_EQ(f(12, 12, 8), 0);
}

TEST(FillHoles, BackgroundConnectivityIsComplementary) {
  // A cavity voxel whose only way out is through a corner: with foreground 26 the background
  // is 6-connected, so the corner does not connect and the cavity is a hole; with foreground 6
  // the background is 26-connected and it leaks out.
  Mask3 m({7, 7, 7}, {1, 1, 1}, 0);
  fill_box(m, {1, 1, 1}, {5, 5, 5});
  m(3, 3, 3) = 0;  // the cavity
  // Remove the cube's corner (4,4,4) and replace the wall so only the corner diagonal is open:
  // cavity (3,3,3) -> (4,4,4) -> (5,5,5) -> outside, all diagonal steps.
  m(4, 4, 4) = 0;
  m(5, 5, 5) = 0;
  const Mask3 f26 = fill_holes(m, 26);
  EXPECT_EQ(f26(3, 3, 3), 1);
  EXPECT_EQ(f26(4, 4, 4), 1);
  // (5,5,5) touches the outside through its faces (6,5,5): not a hole.
  EXPECT_EQ(f26(5, 5, 5), 0);
  const Mask3 f6 = fill_holes(m, 6);
  EXPECT_EQ(f6(3, 3, 3), 0);
  EXPECT_EQ(f6(4, 4, 4), 0);
  EXPECT_EQ(complementary_connectivity(6), 26);
  EXPECT_EQ(complementary_connectivity(18), 6);
  EXPECT_EQ(complementary_connectivity(26), 6);
}

TEST(Components, RejectsBadConnectivity) {
  const Mask3 m({3, 3, 3}, {1, 1, 1}, 1);
  try {
    connected_components(m, 8);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "connectivity");
  }
  EXPECT_THROW(fill_holes(m, 4), InputError);
}

}  // namespace
}  // namespace proheart
