#pragma once
// Analytic closed surfaces for the meshing tests: subdivided icosahedra projected on spheres
// and ellipsoids, and checks of closedness and manifoldness written independently of CGAL.

#include <array>
#include <cmath>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include "surface/tri_mesh.h"

namespace proheart::test {

/// Icosphere with `level` subdivisions (20 * 4^level faces), vertices on the ellipsoid with
/// semi-axes `radii` (mm) about `centre`, outward oriented. `inward` flips the orientation.
inline TriMesh ellipsoid(int level, const Vec3& radii, const Vec3& centre = Vec3::Zero(), bool inward = false) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8}, {3, 8, 9},
                                       {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> g;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f = std::move(g);
  }
  TriMesh m;
  m.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i)
    m.V.row(static_cast<Eigen::Index>(i)) = (v[i].cwiseProduct(radii) + centre).transpose();
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (inward) std::swap(f[i][1], f[i][2]);
    m.F.row(static_cast<Eigen::Index>(i)) << f[i][0], f[i][1], f[i][2];
  }
  return m;
}

inline TriMesh sphere(int level, double r, const Vec3& centre = Vec3::Zero(), bool inward = false) {
  return ellipsoid(level, Vec3::Constant(r), centre, inward);
}

/// Disjoint union of two surfaces (vertices of b renumbered after a's).
inline TriMesh join(const TriMesh& a, const TriMesh& b) {
  TriMesh m;
  m.V.resize(a.V.rows() + b.V.rows(), 3);
  m.V << a.V, b.V;
  m.F.resize(a.F.rows() + b.F.rows(), 3);
  m.F << a.F, (b.F.array() + static_cast<int>(a.V.rows())).matrix();
  return m;
}

/// Signed enclosed volume (mm^3) of a closed triangle surface: sum of v0.(v1 x v2)/6.
inline double signed_volume(const Points& V, const Triangles& F) {
  double s = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    s += Vec3(V.row(F(f, 0))).dot(Vec3(V.row(F(f, 1))).cross(Vec3(V.row(F(f, 2))))) / 6.0;
  return s;
}

/// Closed, oriented 2-manifold check: every directed edge once and its reverse once, and the
/// faces around each vertex form a single fan. Also returns the Euler characteristic V - E + F
/// over the vertices used.
struct TopologyCheck {
  bool closed_oriented_manifold = false;
  int euler = 0;
};
inline TopologyCheck check_closed_manifold(const Triangles& F) {
  TopologyCheck r;
  std::map<std::pair<int, int>, int> directed;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) ++directed[{F(f, c), F(f, (c + 1) % 3)}];
  bool ok = true;
  for (const auto& [e, n] : directed)
    if (n != 1 || !directed.count({e.second, e.first}) || directed.at({e.second, e.first}) != 1) ok = false;
  // Vertex fans: around v, the map "next" from each face's edge (v, a) -> (v, b) must be one cycle.
  std::map<int, std::map<int, int>> fan;  // v -> (a -> b) for face (v, a, b) in cyclic order
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) fan[F(f, c)][F(f, (c + 1) % 3)] = F(f, (c + 2) % 3);
  for (const auto& [v, next] : fan) {
    int start = next.begin()->first, a = start;
    std::size_t steps = 0;
    do {
      auto it = next.find(a);
      if (it == next.end()) { ok = false; break; }
      a = it->second;
      ++steps;
    } while (a != start && steps <= next.size());
    if (steps != next.size()) ok = false;
  }
  r.closed_oriented_manifold = ok;
  const int E = static_cast<int>(directed.size()) / 2;
  r.euler = static_cast<int>(fan.size()) - E + static_cast<int>(F.rows());
  return r;
}

}  // namespace proheart::test
