#include "tetmesh/refine.h"

#include <algorithm>
#include <array>
#include <limits>

#include "core/error.h"

namespace proheart {
namespace {

// Local nodes of a tet being split: 0..3 its vertices, 4..9 the midpoints of its edges in the
// order of kEdge (4 = m01, 5 = m02, 6 = m03, 7 = m12, 8 = m13, 9 = m23).
constexpr int kEdge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
// The inner octahedron's diagonals (opposite midpoints): m01-m23, m02-m13, m03-m12.
constexpr int kDiagonal[3][2] = {{4, 9}, {5, 8}, {6, 7}};

using Children = std::array<std::array<int, 4>, 8>;

// The 8 children in local nodes, for each choice of the octahedron's diagonal, each oriented
// positively. Orientation is decided once on the reference tet (0, e_x, e_y, e_z): a tet's map
// from the reference is affine with a positive determinant and sends midpoints to midpoints, so
// a child positive there is positive in every positively oriented parent (no rounding involved).
std::array<Children, 3> make_children() {
  std::array<Vec3, 10> ref;
  ref[0] = Vec3::Zero();
  ref[1] = Vec3::UnitX();
  ref[2] = Vec3::UnitY();
  ref[3] = Vec3::UnitZ();
  for (int e = 0; e < 6; ++e) ref[4 + e] = 0.5 * (ref[kEdge[e][0]] + ref[kEdge[e][1]]);
  auto orient = [&](std::array<int, 4> t) {
    const double det = (ref[t[1]] - ref[t[0]]).dot((ref[t[2]] - ref[t[0]]).cross(ref[t[3]] - ref[t[0]]));
    if (det < 0) std::swap(t[2], t[3]);
    return t;
  };
  std::array<Children, 3> out;
  for (int d = 0; d < 3; ++d) {
    Children& c = out[d];
    c[0] = orient({0, 4, 5, 6});
    c[1] = orient({4, 1, 7, 8});
    c[2] = orient({5, 7, 2, 9});
    c[3] = orient({6, 8, 9, 3});
    // The other two diagonals' ends, taken alternately, go round this diagonal.
    const int p = (d + 1) % 3, q = (d + 2) % 3;
    const int ring[4] = {kDiagonal[p][0], kDiagonal[q][0], kDiagonal[p][1], kDiagonal[q][1]};
    for (int k = 0; k < 4; ++k) c[4 + k] = orient({kDiagonal[d][0], kDiagonal[d][1], ring[k], ring[(k + 1) % 4]});
  }
  return out;
}

constexpr Eigen::Index kMaxIndex = std::numeric_limits<int>::max();

}  // namespace

int RefinedMesh::midpoint(int a, int b) const {
  const std::uint64_t key = edge_key(a, b);
  const auto it = std::lower_bound(edges.begin(), edges.end(), key);
  if (it == edges.end() || *it != key) return -1;
  return static_cast<int>(parent_points + (it - edges.begin()));
}

RefinedMesh refine_uniform(const TetMesh& mesh) {
  static const std::array<Children, 3> kChildren = make_children();
  const Eigen::Index n = mesh.point_count(), m = mesh.tet_count();
  PROHEART_REQUIRE(8 * m <= kMaxIndex, "", "tets",
                   m << " tets would give " << 8 * m << " children, more than int32 indices hold (" << kMaxIndex << ")");
  for (Eigen::Index t = 0; t < m; ++t)
    for (int k = 0; k < 4; ++k)
      PROHEART_REQUIRE(mesh.tets(t, k) >= 0 && mesh.tets(t, k) < n, "", "tets",
                       "tet " << t << " refers to point " << mesh.tets(t, k) << ", out of range [0, " << n << ")");

  // Every tet's 6 edges as (sorted vertex pair, slot 6t + local edge), sorted by pair: equal
  // pairs are one edge, numbered in sorted order.
  struct Slot {
    std::uint64_t key;
    std::uint32_t slot;
  };
  const std::size_t slots = 6 * static_cast<std::size_t>(m);
  std::vector<Slot> all(slots);
  for (Eigen::Index t = 0; t < m; ++t)
    for (int e = 0; e < 6; ++e) {
      const std::size_t s = 6 * static_cast<std::size_t>(t) + e;
      all[s] = {edge_key(mesh.tets(t, kEdge[e][0]), mesh.tets(t, kEdge[e][1])), static_cast<std::uint32_t>(s)};
    }
  std::sort(all.begin(), all.end(), [](const Slot& x, const Slot& y) { return x.key < y.key; });
  RefinedMesh r;
  r.parent_points = n;
  std::vector<int> edge_of(slots);
  for (std::size_t i = 0; i < slots; ++i) {
    if (i == 0 || all[i].key != all[i - 1].key) r.edges.push_back(all[i].key);
    edge_of[all[i].slot] = static_cast<int>(r.edges.size() - 1);
  }
  std::vector<Slot>().swap(all);
  const auto e_count = static_cast<Eigen::Index>(r.edges.size());
  PROHEART_REQUIRE(n + e_count <= kMaxIndex, "", "points",
                   n << " points and " << e_count << " edges would give " << n + e_count
                     << " points, more than int32 indices hold (" << kMaxIndex << ")");

  r.mesh.points.resize(n + e_count, 3);
  r.mesh.points.topRows(n) = mesh.points;
  for (Eigen::Index e = 0; e < e_count; ++e) {
    const auto key = r.edges[static_cast<std::size_t>(e)];
    const auto a = static_cast<Eigen::Index>(key >> 32), b = static_cast<Eigen::Index>(key & 0xffffffffu);
    r.mesh.points.row(n + e) = 0.5 * (mesh.points.row(a) + mesh.points.row(b));
  }

  r.mesh.tets.resize(8 * m, 4);
  r.parent.resize(static_cast<std::size_t>(8 * m));
  for (Eigen::Index t = 0; t < m; ++t) {
    std::array<int, 10> node;
    for (int k = 0; k < 4; ++k) node[k] = mesh.tets(t, k);
    for (int e = 0; e < 6; ++e) node[4 + e] = static_cast<int>(n) + edge_of[6 * static_cast<std::size_t>(t) + e];
    int best = 0;
    double best_len = std::numeric_limits<double>::infinity();
    for (int d = 0; d < 3; ++d) {
      const double len = (r.mesh.points.row(node[kDiagonal[d][0]]) - r.mesh.points.row(node[kDiagonal[d][1]])).squaredNorm();
      if (len < best_len) best = d, best_len = len;
    }
    for (int c = 0; c < 8; ++c) {
      const Eigen::Index row = 8 * t + c;
      for (int k = 0; k < 4; ++k) r.mesh.tets(row, k) = node[kChildren[best][c][k]];
      r.parent[static_cast<std::size_t>(row)] = static_cast<int>(t);
    }
  }
  return r;
}

Triangles refine_triangles(const Triangles& triangles, const RefinedMesh& refined, const std::string& field) {
  Triangles out(4 * triangles.rows(), 3);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const int a = triangles(f, 0), b = triangles(f, 1), c = triangles(f, 2);
    const int ab = refined.midpoint(a, b), bc = refined.midpoint(b, c), ca = refined.midpoint(c, a);
    PROHEART_REQUIRE(ab >= 0 && bc >= 0 && ca >= 0, "", field,
                     "triangle " << f << " (" << a << ", " << b << ", " << c << ") has an edge that is no edge of a tet");
    out.row(4 * f) << a, ab, ca;
    out.row(4 * f + 1) << ab, b, bc;
    out.row(4 * f + 2) << ca, bc, c;
    out.row(4 * f + 3) << ab, bc, ca;
  }
  return out;
}

}  // namespace proheart
