#include "tetmesh/manifold.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <tuple>
#include <unordered_map>

namespace proheart {
namespace {

using Face = std::array<int, 3>;  // sorted vertex indices

struct FaceHash {
  std::size_t operator()(const Face& f) const {
    std::size_t h = static_cast<std::size_t>(f[0]) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<std::size_t>(f[1]) + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    h ^= static_cast<std::size_t>(f[2]) + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    return h;
  }
};

Face sorted_face(int a, int b, int c) {
  Face f{a, b, c};
  std::sort(f.begin(), f.end());
  return f;
}

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int i) {
    while (parent[static_cast<std::size_t>(i)] != i) i = parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    return i;
  }
  void join(int a, int b) { parent[static_cast<std::size_t>(find(a))] = find(b); }
};

double tet_volume(const TetMesh& m, Eigen::Index t) {
  const Vec3 p0 = m.points.row(m.tets(t, 0)), p1 = m.points.row(m.tets(t, 1)), p2 = m.points.row(m.tets(t, 2)),
             p3 = m.points.row(m.tets(t, 3));
  return std::abs((p1 - p0).dot((p2 - p0).cross(p3 - p0))) / 6;
}

bool has_vertex(const TetMesh& m, Eigen::Index t, int v) {
  for (int c = 0; c < 4; ++c)
    if (m.tets(t, c) == v) return true;
  return false;
}

/// Number of vertices two tets share.
int shared_vertices(const TetMesh& m, Eigen::Index s, Eigen::Index t) {
  int n = 0;
  for (int i = 0; i < 4; ++i)
    if (has_vertex(m, t, m.tets(s, i))) ++n;
  return n;
}

/// One pass over the live tets: finds the non-manifold boundary edges and vertices and, unless
/// `count_only`, marks for removal all but the largest fan / group at each. Returns the number
/// of tets marked.
std::size_t pass(const TetMesh& m, std::vector<char>& live, bool count_only, ManifoldRepair& r) {
  const auto N = static_cast<std::size_t>(m.points.rows());
  // Faces of the live tets and how many tets hold each; boundary faces are held once.
  // Per face: how many live tets hold it and the first of them; the tets' face-connected
  // components (a pinch between two parts that meet nowhere else costs the smaller part).
  std::unordered_map<Face, std::pair<int, Eigen::Index>, FaceHash> face_count;
  face_count.reserve(static_cast<std::size_t>(m.tets.rows()) * 3);
  std::vector<std::vector<Eigen::Index>> star(N);  // live tets around each vertex
  UnionFind component(live.size());
  for (Eigen::Index t = 0; t < m.tets.rows(); ++t) {
    if (!live[static_cast<std::size_t>(t)]) continue;
    const int v[4] = {m.tets(t, 0), m.tets(t, 1), m.tets(t, 2), m.tets(t, 3)};
    for (int skip = 0; skip < 4; ++skip) {
      int f[3], k = 0;
      for (int c = 0; c < 4; ++c)
        if (c != skip) f[k++] = v[c];
      auto [it, inserted] = face_count.try_emplace(sorted_face(f[0], f[1], f[2]), 0, t);
      if (++it->second.first == 2) component.join(static_cast<int>(t), static_cast<int>(it->second.second));
    }
    for (int c = 0; c < 4; ++c) star[static_cast<std::size_t>(v[c])].push_back(t);
  }
  std::vector<int> component_size(live.size(), 0);
  for (std::size_t t = 0; t < live.size(); ++t)
    if (live[t]) ++component_size[static_cast<std::size_t>(component.find(static_cast<int>(t)))];
  std::unordered_map<std::uint64_t, int> edge_count;
  std::vector<std::vector<Face>> faces_at(N);  // boundary faces around each vertex
  for (const auto& [f, held] : face_count) {
    if (held.first != 1) continue;
    ++edge_count[edge_key(f[0], f[1])];
    ++edge_count[edge_key(f[1], f[2])];
    ++edge_count[edge_key(f[0], f[2])];
    for (int v : f) faces_at[static_cast<std::size_t>(v)].push_back(f);
  }

  std::size_t marked = 0;
  // Keeps the largest of the groups of `tets` under `uf`: the one in the largest component,
  // then the one with the most tets, then the largest volume.
  auto keep_largest = [&](const std::vector<Eigen::Index>& tets, UnionFind& uf) {
    std::unordered_map<int, std::tuple<int, int, double>> size;
    for (std::size_t i = 0; i < tets.size(); ++i) {
      auto& [comp, count, volume] = size[uf.find(static_cast<int>(i))];
      comp = std::max(comp, component_size[static_cast<std::size_t>(component.find(static_cast<int>(tets[i])))]);
      ++count;
      volume += tet_volume(m, tets[i]);
    }
    if (size.size() < 2) return false;
    const int best = std::max_element(size.begin(), size.end(), [](const auto& a, const auto& b) {
                       return a.second < b.second;
                     })->first;
    if (!count_only)
      for (std::size_t i = 0; i < tets.size(); ++i)
        if (uf.find(static_cast<int>(i)) != best && live[static_cast<std::size_t>(tets[i])]) {
          live[static_cast<std::size_t>(tets[i])] = 0;
          ++marked;
        }
    return true;
  };

  // Non-manifold edges: more than two boundary faces. Fans join through faces holding the edge.
  for (const auto& [key, n] : edge_count) {
    if (n <= 2) continue;
    ++r.edges;
    const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    std::vector<Eigen::Index> around;
    for (Eigen::Index t : star[static_cast<std::size_t>(a)])
      if (live[static_cast<std::size_t>(t)] && has_vertex(m, t, b)) around.push_back(t);
    UnionFind uf(around.size());
    for (std::size_t i = 0; i < around.size(); ++i)
      for (std::size_t j = i + 1; j < around.size(); ++j)
        if (shared_vertices(m, around[i], around[j]) == 3) uf.join(static_cast<int>(i), static_cast<int>(j));
    keep_largest(around, uf);
  }

  // Non-manifold vertices: the boundary faces around the vertex form more than one fan (joined
  // through the edges at the vertex). Groups of tets join through faces holding the vertex.
  for (std::size_t v = 0; v < N; ++v) {
    const auto& fs = faces_at[v];
    if (fs.size() < 3) continue;
    std::unordered_map<int, int> id;  // the other vertices of the faces -> union-find index
    for (const Face& f : fs)
      for (int w : f)
        if (w != static_cast<int>(v)) id.try_emplace(w, static_cast<int>(id.size()));
    UnionFind link(id.size());
    for (const Face& f : fs) {
      int w[2], k = 0;
      for (int x : f)
        if (x != static_cast<int>(v)) w[k++] = x;
      link.join(id[w[0]], id[w[1]]);
    }
    int components = 0;
    for (const auto& [w, i] : id)
      if (link.find(i) == i) ++components;
    if (components < 2) continue;
    ++r.vertices;
    std::vector<Eigen::Index> around;
    for (Eigen::Index t : star[v])
      if (live[static_cast<std::size_t>(t)]) around.push_back(t);
    UnionFind uf(around.size());
    for (std::size_t i = 0; i < around.size(); ++i)
      for (std::size_t j = i + 1; j < around.size(); ++j)
        if (shared_vertices(m, around[i], around[j]) == 3) uf.join(static_cast<int>(i), static_cast<int>(j));
    keep_largest(around, uf);  // one group whose link is not a disc: left as it is (counted)
  }
  return marked;
}

}  // namespace

std::vector<Eigen::Index> manifold_boundary_tets(const TetMesh& mesh, ManifoldRepair* report) {
  std::vector<char> live(static_cast<std::size_t>(mesh.tets.rows()), 1);
  ManifoldRepair r;
  for (r.passes = 1; r.passes <= 20; ++r.passes) {
    const std::size_t marked = pass(mesh, live, false, r);
    r.removed_tets += marked;
    if (marked == 0) break;
  }
  std::vector<Eigen::Index> keep;
  keep.reserve(live.size());
  for (std::size_t t = 0; t < live.size(); ++t)
    if (live[t]) keep.push_back(static_cast<Eigen::Index>(t));
  if (report) *report = r;
  return keep;
}

ManifoldRepair count_non_manifold_boundary(const TetMesh& mesh) {
  std::vector<char> live(static_cast<std::size_t>(mesh.tets.rows()), 1);
  ManifoldRepair r;
  r.passes = 1;
  pass(mesh, live, true, r);
  return r;
}

}  // namespace proheart
