#include "analysis/cavity_volume.h"

#include <algorithm>
#include <cstdint>
#include <unordered_map>

#include "core/error.h"

namespace proheart {
namespace {

std::uint64_t directed_edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}

}  // namespace

CavityTopology cavity_topology(const Triangles& F, const std::string& name) {
  PROHEART_REQUIRE(F.rows() > 0, "", name, "the surface has no triangles");
  // Directed edges: a manifold, consistently oriented surface uses each directed edge once.
  std::unordered_map<std::uint64_t, int> directed;
  directed.reserve(static_cast<std::size_t>(3 * F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      PROHEART_REQUIRE(a >= 0 && b >= 0, "", name, "negative vertex index in triangle " << f);
      PROHEART_REQUIRE(a != b, "", name, "degenerate triangle " << f << " (repeated vertex)");
      const int count = ++directed[directed_edge_key(a, b)];
      PROHEART_REQUIRE(count == 1, "", name,
                       "edge " << a << "-" << b << " runs the same way in two triangles "
                               << "(inconsistent orientation or a non-manifold edge)");
    }
  }
  // Boundary edges: directed edges whose reverse is absent. next[a] = b.
  std::unordered_map<int, int> next;
  for (const auto& [key, count] : directed) {
    (void)count;
    const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    if (!directed.count(directed_edge_key(b, a))) {
      const bool fresh = next.emplace(a, b).second;
      PROHEART_REQUIRE(fresh, "", name,
                       "vertex " << a << " starts two boundary edges (a non-manifold vertex on the "
                                 << "boundary); expected simple boundary loops");
    }
  }
  CavityTopology topo;
  topo.surface = F;
  // Chain the boundary edges into loops; start from the smallest vertex for determinism.
  std::vector<int> starts;
  starts.reserve(next.size());
  for (const auto& [a, b] : next) {
    (void)b;
    starts.push_back(a);
  }
  std::sort(starts.begin(), starts.end());
  std::unordered_map<int, bool> used;
  for (int s : starts) {
    if (used[s]) continue;
    std::vector<int> loop;
    int v = s;
    while (!used[v]) {
      used[v] = true;
      loop.push_back(v);
      auto it = next.find(v);
      PROHEART_REQUIRE(it != next.end(), "", name, "boundary is not a closed loop at vertex " << v);
      v = it->second;
    }
    PROHEART_REQUIRE(v == s, "", name, "boundary loop through vertex " << s << " does not close");
    PROHEART_REQUIRE(loop.size() >= 3, "", name, "boundary loop with fewer than 3 vertices");
    topo.loops.push_back(std::move(loop));
  }
  return topo;
}

TriMesh closed_cavity(const Points& P, const CavityTopology& cav) {
  const Triangles& F = cav.surface;
  std::vector<int> map(static_cast<std::size_t>(P.rows()), -1);
  int n = 0;
  std::vector<int> used;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = F(f, k);
      PROHEART_REQUIRE(v < P.rows(), "", "surface",
                       "vertex index " << v << " is out of range (" << P.rows() << " points)");
      if (map[static_cast<std::size_t>(v)] < 0) used.push_back(v);
      map[static_cast<std::size_t>(v)] = 0;
    }
  std::sort(used.begin(), used.end());
  for (int v : used) map[static_cast<std::size_t>(v)] = n++;
  Eigen::Index cap_faces = 0;
  for (const auto& loop : cav.loops) cap_faces += static_cast<Eigen::Index>(loop.size());
  TriMesh m;
  m.V.resize(n + static_cast<Eigen::Index>(cav.loops.size()), 3);
  for (int v : used) m.V.row(map[static_cast<std::size_t>(v)]) = P.row(v);
  m.F.resize(F.rows() + cap_faces, 3);
  Eigen::Index f = 0;
  // Endocardium points into the cavity: flip each triangle so the closed cavity points out.
  for (Eigen::Index t = 0; t < F.rows(); ++t, ++f)
    m.F.row(f) << map[static_cast<std::size_t>(F(t, 0))], map[static_cast<std::size_t>(F(t, 2))],
        map[static_cast<std::size_t>(F(t, 1))];
  // A boundary edge a->b runs that way in its (unflipped) endocardial triangle, so b->a in the
  // flipped one; the cap triangle (a, b, centre) runs it a->b, consistently oriented.
  for (std::size_t l = 0; l < cav.loops.size(); ++l) {
    const auto& loop = cav.loops[l];
    Vec3 c = Vec3::Zero();
    for (int v : loop) c += P.row(v).transpose();
    c /= static_cast<double>(loop.size());
    const int ci = n + static_cast<int>(l);
    m.V.row(ci) = c.transpose();
    for (std::size_t i = 0; i < loop.size(); ++i, ++f)
      m.F.row(f) << map[static_cast<std::size_t>(loop[i])],
          map[static_cast<std::size_t>(loop[(i + 1) % loop.size()])], ci;
  }
  return m;
}

double signed_volume(const Points& V, const Triangles& F) {
  if (V.rows() == 0) return 0.0;
  const Vec3 o = V.colwise().mean().transpose();
  double six = 0.0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vec3 a = V.row(F(f, 0)).transpose() - o;
    const Vec3 b = V.row(F(f, 1)).transpose() - o;
    const Vec3 c = V.row(F(f, 2)).transpose() - o;
    six += a.dot(b.cross(c));
  }
  return six / 6.0;
}

double cavity_volume(const Points& P, const CavityTopology& cavity) {
  const TriMesh m = closed_cavity(P, cavity);
  return signed_volume(m.V, m.F);
}

Points cavity_volume_gradient(const Points& P, const CavityTopology& cav, double* volume) {
  Points G = Points::Zero(P.rows(), 3);
  const Triangles& F = cav.surface;
  if (F.rows() == 0) {
    if (volume) *volume = 0;
    return G;
  }
  const Vec3 o = P.row(F(0, 0)).transpose();  // any origin: the surface is closed by its caps
  double six = 0;
  auto tri = [&](const Vec3& a, const Vec3& b, const Vec3& c, Vec3& ga, Vec3& gb, Vec3& gc) {
    six += a.dot(b.cross(c));
    ga += b.cross(c) / 6.0;
    gb += c.cross(a) / 6.0;
    gc += a.cross(b) / 6.0;
  };
  Vec3 ga, gb, gc;
  for (Eigen::Index t = 0; t < F.rows(); ++t) {
    for (int k = 0; k < 3; ++k)
      PROHEART_REQUIRE(F(t, k) >= 0 && F(t, k) < P.rows(), "", "surface",
                       "vertex index " << F(t, k) << " is out of range (" << P.rows() << " points)");
    // Endocardium points into the cavity: (a, c, b) points out of it.
    const int ia = F(t, 0), ib = F(t, 2), ic = F(t, 1);
    ga.setZero(), gb.setZero(), gc.setZero();
    tri(P.row(ia).transpose() - o, P.row(ib).transpose() - o, P.row(ic).transpose() - o, ga, gb, gc);
    G.row(ia) += ga.transpose();
    G.row(ib) += gb.transpose();
    G.row(ic) += gc.transpose();
  }
  for (const auto& loop : cav.loops) {
    Vec3 c = Vec3::Zero();
    for (int v : loop) c += P.row(v).transpose();
    c /= static_cast<double>(loop.size());
    Vec3 gcap = Vec3::Zero();
    for (std::size_t i = 0; i < loop.size(); ++i) {
      const int ia = loop[i], ib = loop[(i + 1) % loop.size()];
      ga.setZero(), gb.setZero();
      tri(P.row(ia).transpose() - o, P.row(ib).transpose() - o, c - o, ga, gb, gcap);
      G.row(ia) += ga.transpose();
      G.row(ib) += gb.transpose();
    }
    gcap /= static_cast<double>(loop.size());
    for (int v : loop) G.row(v) += gcap.transpose();
  }
  if (volume) *volume = six / 6.0;
  return G;
}

SolidMoments solid_moments(const Points& V, const Triangles& F) {
  PROHEART_REQUIRE(V.rows() > 0 && F.rows() > 0, "", "surface", "empty surface");
  const Vec3 o = V.colwise().mean().transpose();
  double vol = 0.0;
  Vec3 first = Vec3::Zero();
  Mat3 second = Mat3::Zero();
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vec3 a = V.row(F(f, 0)).transpose() - o;
    const Vec3 b = V.row(F(f, 1)).transpose() - o;
    const Vec3 c = V.row(F(f, 2)).transpose() - o;
    const double v = a.dot(b.cross(c)) / 6.0;  // tet (0, a, b, c)
    const Vec3 s = a + b + c;
    vol += v;
    first += v * s / 4.0;
    second += v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  PROHEART_REQUIRE(vol > 0.0, "", "surface",
                   "the closed surface encloses a non-positive volume (" << vol
                       << " mm^3): open or inward-oriented");
  SolidMoments m;
  m.volume = vol;
  const Vec3 c = first / vol;
  m.centroid = o + c;
  m.covariance = second / vol - c * c.transpose();
  return m;
}

}  // namespace proheart
