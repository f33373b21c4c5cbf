// The manifold repair of a tet mesh's boundary (lib/tetmesh/manifold.h) on meshes whose pinches
// are known by construction: a block and a cube touching along an edge, or at a corner only.
// Truth: the counts of non-manifold edges and vertices, computed independently here from the
// boundary triangles, and the block (the larger part) kept whole.

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "tetmesh/manifold.h"
#include "tetmesh/structured.h"

namespace proheart {
namespace {

/// Two structured boxes joined into one mesh, coincident points merged (exact coordinates).
TetMesh join(const TetMesh& a, const TetMesh& b) {
  std::map<std::array<double, 3>, int> index;
  std::vector<Vec3> pts;
  TetMesh out;
  out.tets.resize(a.tet_count() + b.tet_count(), 4);
  Eigen::Index row = 0;
  for (const TetMesh* m : {&a, &b})
    for (Eigen::Index t = 0; t < m->tet_count(); ++t, ++row)
      for (int c = 0; c < 4; ++c) {
        const Vec3 p = m->points.row(m->tets(t, c));
        auto [it, inserted] = index.try_emplace({p.x(), p.y(), p.z()}, static_cast<int>(pts.size()));
        if (inserted) pts.push_back(p);
        out.tets(row, c) = it->second;
      }
  out.points.resize(static_cast<Eigen::Index>(pts.size()), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) out.points.row(static_cast<Eigen::Index>(i)) = pts[i];
  return out;
}

/// Independent count: boundary edges held by more than two boundary triangles.
int non_manifold_edges(const TetMesh& m) {
  std::map<std::array<int, 3>, int> faces;
  for (Eigen::Index t = 0; t < m.tet_count(); ++t)
    for (int skip = 0; skip < 4; ++skip) {
      std::array<int, 3> f{};
      int k = 0;
      for (int c = 0; c < 4; ++c)
        if (c != skip) f[static_cast<std::size_t>(k++)] = m.tets(t, c);
      std::sort(f.begin(), f.end());
      ++faces[f];
    }
  std::map<std::pair<int, int>, int> edges;
  for (const auto& [f, n] : faces)
    if (n == 1) {
      ++edges[{f[0], f[1]}];
      ++edges[{f[1], f[2]}];
      ++edges[{f[0], f[2]}];
    }
  int bad = 0;
  for (const auto& [e, n] : edges) bad += n > 2;
  return bad;
}

TetMesh subset(const TetMesh& m, const std::vector<Eigen::Index>& keep) {
  TetMesh out;
  out.points = m.points;
  out.tets.resize(static_cast<Eigen::Index>(keep.size()), 4);
  for (std::size_t i = 0; i < keep.size(); ++i) out.tets.row(static_cast<Eigen::Index>(i)) = m.tets.row(keep[i]);
  return out;
}

TEST(ManifoldBoundary, ABoxIsLeftAlone) {
  const TetMesh box = structured_box(Vec3::Zero(), Vec3(3, 2, 2), 1);
  ManifoldRepair r;
  EXPECT_EQ(manifold_boundary_tets(box, &r).size(), static_cast<std::size_t>(box.tet_count()));
  EXPECT_EQ(r.removed_tets, 0u);
  EXPECT_EQ(r.edges + r.vertices, 0u);
}

TEST(ManifoldBoundary, BlocksTouchingAlongAnEdge) {
  // A 2x2x2 block [0,2]^3 and a unit cube [2,3]x[2,3]x[0,1]: they share the edge x = y = 2,
  // z in [0, 1], and nothing else.
  const TetMesh block = structured_box(Vec3::Zero(), Vec3(2, 2, 2), 1);
  const TetMesh cube = structured_box(Vec3(2, 2, 0), Vec3(1, 1, 1), 1);
  const TetMesh m = join(block, cube);
  ASSERT_EQ(non_manifold_edges(m), 1);
  const ManifoldRepair before = count_non_manifold_boundary(m);
  EXPECT_EQ(before.edges, 1u);
  ManifoldRepair r;
  const auto keep = manifold_boundary_tets(m, &r);
  const TetMesh fixed = subset(m, keep);
  EXPECT_EQ(non_manifold_edges(fixed), 0);
  const ManifoldRepair after = count_non_manifold_boundary(fixed);
  EXPECT_EQ(after.edges + after.vertices, 0u);
  // The block's 48 tets (the first ones) are all kept: only the cube's tets at the edge go.
  ASSERT_GE(keep.size(), 48u);
  for (Eigen::Index t = 0; t < 48; ++t) EXPECT_EQ(keep[static_cast<std::size_t>(t)], t);
  EXPECT_GT(r.removed_tets, 0u);
  EXPECT_LE(r.removed_tets, 6u);
}

TEST(ManifoldBoundary, BlocksTouchingAtACorner) {
  // The unit cube [2,3]^3 touches the block [0,2]^3 at the point (2, 2, 2) only.
  const TetMesh block = structured_box(Vec3::Zero(), Vec3(2, 2, 2), 1);
  const TetMesh cube = structured_box(Vec3(2, 2, 2), Vec3(1, 1, 1), 1);
  const TetMesh m = join(block, cube);
  ASSERT_EQ(non_manifold_edges(m), 0);
  EXPECT_EQ(count_non_manifold_boundary(m).vertices, 1u);
  ManifoldRepair r;
  const auto keep = manifold_boundary_tets(m, &r);
  const TetMesh fixed = subset(m, keep);
  EXPECT_EQ(count_non_manifold_boundary(fixed).vertices, 0u);
  ASSERT_GE(keep.size(), 48u);
  for (Eigen::Index t = 0; t < 48; ++t) EXPECT_EQ(keep[static_cast<std::size_t>(t)], t);
  EXPECT_GT(r.removed_tets, 0u);
}

}  // namespace
}  // namespace proheart
