#include "surface/surface_measures.h"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <sstream>
#include <vector>

#include "core/error.h"

namespace proheart {
namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace

double surface_area(const TriMesh& m) {
  double a = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Vec3 p0 = m.V.row(m.F(f, 0)), p1 = m.V.row(m.F(f, 1)), p2 = m.V.row(m.F(f, 2));
    a += (p1 - p0).cross(p2 - p0).norm();
  }
  return 0.5 * a;
}

double signed_volume(const TriMesh& m) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Vec3 p0 = m.V.row(m.F(f, 0)), p1 = m.V.row(m.F(f, 1)), p2 = m.V.row(m.F(f, 2));
    v += p0.dot(p1.cross(p2));
  }
  return v / 6.0;
}

std::string TopologyReport::summary() const {
  std::ostringstream s;
  s << (closed ? "closed" : "open") << ", " << (manifold ? "manifold" : "non-manifold") << ", "
    << (oriented ? "oriented" : "not oriented") << ", " << components << " component(s), Euler " << euler;
  if (genus >= 0) s << ", genus " << genus;
  if (boundary_edges) s << ", " << boundary_edges << " boundary edges";
  if (nonmanifold_edges) s << ", " << nonmanifold_edges << " non-manifold edges";
  if (nonmanifold_vertices) s << ", " << nonmanifold_vertices << " non-manifold vertices";
  if (misoriented_edges) s << ", " << misoriented_edges << " misoriented edges";
  if (degenerate_faces) s << ", " << degenerate_faces << " degenerate faces";
  return s.str();
}

TopologyReport check_topology(const TriMesh& m) {
  TopologyReport r;
  const Eigen::Index nv = m.V.rows(), nf = m.F.rows();
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c)
      PROHEART_REQUIRE(m.F(f, c) >= 0 && m.F(f, c) < nv, "", "face " + std::to_string(f),
                       "vertex index " << m.F(f, c) << " out of range [0, " << nv << ")");
  // Half-edges keyed by (min, max) with the direction in the lowest bit.
  std::vector<std::uint64_t> he;
  he.reserve(3 * nf);
  std::vector<char> used(nv, 0);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const int a = m.F(f, 0), b = m.F(f, 1), c = m.F(f, 2);
    if (a == b || b == c || a == c) ++r.degenerate_faces;
    used[a] = used[b] = used[c] = 1;
    const int e[3][2] = {{a, b}, {b, c}, {c, a}};
    for (const auto& x : e) {
      const std::uint64_t lo = std::min(x[0], x[1]), hi = std::max(x[0], x[1]);
      he.push_back((lo << 33) | (hi << 1) | (x[0] > x[1] ? 1u : 0u));
    }
  }
  std::sort(he.begin(), he.end());
  long nedges = 0;
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i;
    while (j < he.size() && (he[j] >> 1) == (he[i] >> 1)) ++j;
    const std::size_t n = j - i;
    ++nedges;
    if (n == 1) ++r.boundary_edges;
    if (n > 2) ++r.nonmanifold_edges;
    if (n == 2 && (he[i] & 1) == (he[i + 1] & 1)) ++r.misoriented_edges;
    i = j;
  }
  // Vertex fans: at each vertex, the link edges (opposite edges of its faces) must be connected.
  std::vector<int> start(nv + 1, 0);
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) ++start[m.F(f, c) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<int> fill(start.begin(), start.end() - 1);
  std::vector<int> link(2 * static_cast<std::size_t>(start[nv]));
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) {
      const int v = m.F(f, c);
      const int slot = fill[v]++;
      link[2 * slot] = m.F(f, (c + 1) % 3);
      link[2 * slot + 1] = m.F(f, (c + 2) % 3);
    }
  std::vector<int> local;
  for (Eigen::Index v = 0; v < nv; ++v) {
    const int b = start[v], e = start[v + 1];
    if (e - b <= 1) continue;
    local.assign(link.begin() + 2 * b, link.begin() + 2 * e);
    std::vector<int> ids(local);
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    UnionFind uf(ids.size());
    auto id = [&](int x) { return static_cast<int>(std::lower_bound(ids.begin(), ids.end(), x) - ids.begin()); };
    for (int s = 0; s < e - b; ++s) uf.unite(id(local[2 * s]), id(local[2 * s + 1]));
    int roots = 0;
    for (std::size_t i = 0; i < ids.size(); ++i) roots += uf.find(static_cast<int>(i)) == static_cast<int>(i);
    if (roots > 1) ++r.nonmanifold_vertices;
  }
  // Components.
  UnionFind uf(nv);
  for (Eigen::Index f = 0; f < nf; ++f) {
    uf.unite(m.F(f, 0), m.F(f, 1));
    uf.unite(m.F(f, 0), m.F(f, 2));
  }
  long nused = 0;
  for (Eigen::Index v = 0; v < nv; ++v) {
    if (!used[v]) {
      ++r.unreferenced_vertices;
      continue;
    }
    ++nused;
    if (uf.find(static_cast<int>(v)) == v) ++r.components;
  }
  r.vertices = nused;
  r.edges = nedges;
  r.faces = nf;
  r.euler = static_cast<int>(nused - nedges + nf);
  r.closed = r.boundary_edges == 0 && r.nonmanifold_edges == 0;
  r.manifold = r.nonmanifold_edges == 0 && r.nonmanifold_vertices == 0 && r.degenerate_faces == 0;
  r.oriented = r.misoriented_edges == 0 && r.nonmanifold_edges == 0;
  if (r.watertight()) r.genus = (2 * r.components - r.euler) / 2;
  return r;
}

}  // namespace proheart
