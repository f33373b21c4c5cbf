#pragma once
// Test geometry built here from analytic shapes (independent of the library under test):
// icospheres, truncated spheroidal cavity surfaces, and a structured tet mesh of a truncated
// prolate-spheroidal LV shell with its boundary surfaces and AHA-like labels.

#include <array>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "analysis/motion_analysis.h"
#include "core/types.h"
#include "surface/tri_mesh.h"

namespace proheart::test {

/// Icosphere of radius r centred at 0, `level` midpoint subdivisions, outward oriented.
inline TriMesh icosphere(int level, double r) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> V = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> F = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& v : V) v.normalize();
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      V.push_back((V[a] + V[b]).normalized());
      return mid[key] = static_cast<int>(V.size()) - 1;
    };
    std::vector<std::array<int, 3>> G;
    for (const auto& f : F) {
      const int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      G.push_back({f[0], a, c});
      G.push_back({f[1], b, a});
      G.push_back({f[2], c, b});
      G.push_back({a, b, c});
    }
    F = G;
  }
  TriMesh m;
  m.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  for (std::size_t i = 0; i < V.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = r * V[i].transpose();
  m.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (std::size_t i = 0; i < F.size(); ++i)
    m.F.row(static_cast<Eigen::Index>(i)) << F[i][0], F[i][1], F[i][2];
  return m;
}

/// Exact volume of the spheroid x^2/a^2 + y^2/a^2 + z^2/c^2 <= 1 below the plane z = h.
inline double truncated_spheroid_volume(double a, double c, double h) {
  return M_PI * a * a * ((h + c) - (h * h * h + c * c * c) / (3 * c * c));
}

/// Structured truncated prolate-spheroidal shell: apex at (0,0,-c), base plane z = z_cut.
/// Layer lambda in [0,1] has semi-axes a(l) = a_in + l (a_out - a_in), c(l) likewise; a point is
/// (a sin v cos th, a sin v sin th, -c cos v), v in [0, v_cut(l)] with -c cos v_cut = z_cut.
struct ShellSpec {
  double a_in = 20, c_in = 40, a_out = 28, c_out = 48, z_cut = 8;
  int n_theta = 24, n_v = 12, n_layers = 3;
};

struct SyntheticLV {
  TetMesh mesh;
  std::map<std::string, Triangles> surfaces;  // lv_endo, epi, base: outward from the myocardium
  std::vector<int> aha;
};

inline SyntheticLV make_shell(const ShellSpec& s) {
  const int nl = s.n_layers, nv = s.n_v, nt = s.n_theta;
  auto pole = [&](int i) { return i; };
  auto ring = [&](int i, int j, int k) { return (nl + 1) + (i * nv + (j - 1)) * nt + ((k % nt) + nt) % nt; };
  const int N = (nl + 1) + (nl + 1) * nv * nt;
  SyntheticLV lv;
  lv.mesh.points.resize(N, 3);
  for (int i = 0; i <= nl; ++i) {
    const double l = static_cast<double>(i) / nl;
    const double a = s.a_in + l * (s.a_out - s.a_in), c = s.c_in + l * (s.c_out - s.c_in);
    const double vcut = std::acos(-s.z_cut / c);
    lv.mesh.points.row(pole(i)) << 0, 0, -c;
    for (int j = 1; j <= nv; ++j) {
      const double v = vcut * j / nv;
      for (int k = 0; k < nt; ++k) {
        const double th = 2 * M_PI * k / nt;
        lv.mesh.points.row(ring(i, j, k)) << a * std::sin(v) * std::cos(th), a * std::sin(v) * std::sin(th),
            (j == nv ? s.z_cut : -c * std::cos(v));
      }
    }
  }
  std::vector<std::array<int, 4>> T;
  auto add = [&](std::array<int, 4> t) {
    auto P = [&](int q) { return Vec3(lv.mesh.points.row(t[static_cast<std::size_t>(q)]).transpose()); };
    Mat3 D;
    D << P(1) - P(0), P(2) - P(0), P(3) - P(0);
    if (D.determinant() < 0) std::swap(t[2], t[3]);
    T.push_back(t);
  };
  // Hexes (Kuhn split, 6 tets along the local main diagonal); the last theta column mirrored so
  // that face diagonals agree across the periodic seam and with the apical prisms.
  for (int i = 0; i < nl; ++i)
    for (int j = 1; j < nv; ++j)
      for (int k = 0; k < nt; ++k) {
        const bool mirror = k == nt - 1;
        auto corner = [&](int di, int dj, int dk) {
          const int kk = mirror ? (dk ? k : k + 1) : k + dk;
          return ring(i + di, j + dj, kk);
        };
        const std::array<std::array<int, 3>, 6> perms = {
            {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
        for (const auto& pm : perms) {
          std::array<int, 3> d{0, 0, 0};
          std::array<int, 4> t;
          t[0] = corner(0, 0, 0);
          for (int q = 0; q < 3; ++q) {
            d[static_cast<std::size_t>(pm[static_cast<std::size_t>(q)])] = 1;
            t[static_cast<std::size_t>(q + 1)] = corner(d[0], d[1], d[2]);
          }
          add(t);
        }
      }
  // Apical prisms (pole line x first ring), split by the minimum-index rule (Dompierre et al.).
  const std::array<std::array<int, 6>, 6> sym = {{{0, 1, 2, 3, 4, 5}, {1, 2, 0, 4, 5, 3}, {2, 0, 1, 5, 3, 4},
                                                 {3, 5, 4, 0, 2, 1}, {4, 3, 5, 1, 0, 2}, {5, 4, 3, 2, 1, 0}}};
  for (int i = 0; i < nl; ++i)
    for (int k = 0; k < nt; ++k) {
      const std::array<int, 6> pr = {pole(i), ring(i, 1, k), ring(i, 1, k + 1), pole(i + 1), ring(i + 1, 1, k),
                                     ring(i + 1, 1, k + 1)};
      int m = 0;
      for (int q = 1; q < 6; ++q)
        if (pr[static_cast<std::size_t>(q)] < pr[static_cast<std::size_t>(m)]) m = q;
      std::array<int, 6> v;
      for (int q = 0; q < 6; ++q) v[static_cast<std::size_t>(q)] = pr[static_cast<std::size_t>(sym[static_cast<std::size_t>(m)][static_cast<std::size_t>(q)])];
      if (std::min(v[1], v[5]) < std::min(v[2], v[4])) {
        add({v[0], v[1], v[2], v[5]});
        add({v[0], v[1], v[5], v[4]});
      } else {
        add({v[0], v[1], v[2], v[4]});
        add({v[0], v[4], v[2], v[5]});
      }
      add({v[0], v[4], v[5], v[3]});
    }
  lv.mesh.tets.resize(static_cast<Eigen::Index>(T.size()), 4);
  for (std::size_t t = 0; t < T.size(); ++t)
    for (int q = 0; q < 4; ++q) lv.mesh.tets(static_cast<Eigen::Index>(t), q) = T[t][static_cast<std::size_t>(q)];
  // Boundary faces (outward from each positive tet), classified by layer / base ring.
  std::map<std::array<int, 3>, std::array<int, 3>> faces;  // sorted -> oriented
  std::map<std::array<int, 3>, int> count;
  for (const auto& t : T) {
    const std::array<std::array<int, 3>, 4> fs = {
        {{t[1], t[2], t[3]}, {t[0], t[3], t[2]}, {t[0], t[1], t[3]}, {t[0], t[2], t[1]}}};
    for (const auto& f : fs) {
      auto key = f;
      std::sort(key.begin(), key.end());
      faces[key] = f;
      ++count[key];
    }
  }
  auto layer = [&](int v) { return v <= nl ? v : (v - (nl + 1)) / (nv * nt); };
  auto jring = [&](int v) { return v <= nl ? 0 : ((v - (nl + 1)) / nt) % nv + 1; };
  std::map<std::string, std::vector<std::array<int, 3>>> S;
  for (const auto& [key, c] : count) {
    if (c != 1) continue;
    const auto& f = faces[key];
    if (layer(f[0]) == 0 && layer(f[1]) == 0 && layer(f[2]) == 0) S["lv_endo"].push_back(f);
    else if (layer(f[0]) == nl && layer(f[1]) == nl && layer(f[2]) == nl) S["epi"].push_back(f);
    else if (jring(f[0]) == nv && jring(f[1]) == nv && jring(f[2]) == nv) S["base"].push_back(f);
  }
  for (auto& [name, fs] : S) {
    Triangles F(static_cast<Eigen::Index>(fs.size()), 3);
    for (std::size_t f = 0; f < fs.size(); ++f) F.row(static_cast<Eigen::Index>(f)) << fs[f][0], fs[f][1], fs[f][2];
    lv.surfaces[name] = F;
  }
  // AHA-like labels from the tet centroid: thirds of the height, 6/6/4 sectors, 17 near the apex.
  const double L = s.z_cut + s.c_in;
  for (const auto& t : T) {
    Vec3 c = Vec3::Zero();
    for (int q : t) c += lv.mesh.points.row(q).transpose() / 4.0;
    const double xi = (s.z_cut - c.z()) / L;
    double th = std::atan2(c.y(), c.x());
    if (th < 0) th += 2 * M_PI;
    int seg;
    if (xi > 0.95) seg = 17;
    else if (xi < 1.0 / 3) seg = 1 + std::min(5, static_cast<int>(6 * th / (2 * M_PI)));
    else if (xi < 2.0 / 3) seg = 7 + std::min(5, static_cast<int>(6 * th / (2 * M_PI)));
    else seg = 13 + std::min(3, static_cast<int>(4 * th / (2 * M_PI)));
    lv.aha.push_back(seg);
  }
  return lv;
}

/// Rotation by `deg` degrees about the axis through 0 along unit `d`, right-handed.
inline Mat3 rotation(const Vec3& d, double deg) {
  return Eigen::AngleAxisd(deg * M_PI / 180.0, d.normalized()).toRotationMatrix();
}

}  // namespace proheart::test
