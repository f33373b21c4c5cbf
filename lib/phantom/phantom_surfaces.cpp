// Exact phantom surfaces: structured grids over the analytic ED surfaces (graphs q(theta, z)
// about the long axis), carried to time t by the exact forward map.

#include "phantom/phantom_surfaces.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <unordered_map>

#include "core/error.h"

namespace proheart {

namespace {


// A mesh under construction in LOCAL ED coordinates.
struct Builder {
  std::vector<Vec3> V;
  std::vector<Eigen::Vector3i> F;
  int add(double theta, double q, double z) {
    const double r = std::sqrt(std::max(0.0, q));
    V.emplace_back(r * std::cos(theta), r * std::sin(theta), z);
    return static_cast<int>(V.size()) - 1;
  }
  int add_point(const Vec3& p) {
    V.push_back(p);
    return static_cast<int>(V.size()) - 1;
  }
  void tri(int a, int b, int c) {
    if (a == b || b == c || a == c) return;
    F.emplace_back(a, b, c);
  }
  // Quad (ia, oa, ob, ib) counter-clockwise, as two triangles.
  void quad(int ia, int oa, int ob, int ib) {
    tri(ia, oa, ob);
    tri(ia, ob, ib);
  }
  TriMesh finish(const Phantom& ph, double t, bool flip) const {
    TriMesh m;
    m.V.resize(static_cast<Eigen::Index>(V.size()), 3);
    for (std::size_t i = 0; i < V.size(); ++i)
      m.V.row(static_cast<Eigen::Index>(i)) = ph.to_world(ph.forward_local(V[i], t)).transpose();
    m.F.resize(static_cast<Eigen::Index>(F.size()), 3);
    for (std::size_t i = 0; i < F.size(); ++i) {
      const auto& f = F[i];
      m.F.row(static_cast<Eigen::Index>(i)) =
          flip ? Eigen::RowVector3i(f[0], f[2], f[1]) : Eigen::RowVector3i(f[0], f[1], f[2]);
    }
    return m;
  }
};

// Rows of a surface of revolution-like graph z = -zc cos(u), u from 0 (pole) to the base:
// returns the z of rows 1..n (row n is exactly h).
std::vector<double> pole_rows(double zc, double h, double radius, double edge) {
  const double uh = std::acos(std::clamp(-h / zc, -1.0, 1.0));
  // Arc length of the meridian, approximately, to choose the row count.
  double len = 0;
  const int ns = 200;
  for (int i = 0; i < ns; ++i) {
    const double u0 = uh * i / ns, u1 = uh * (i + 1) / ns;
    len += std::hypot(radius * (std::sin(u1) - std::sin(u0)), zc * (std::cos(u1) - std::cos(u0)));
  }
  const int n = std::max(8, static_cast<int>(std::ceil(len / edge)));
  std::vector<double> z(n + 1);
  for (int i = 0; i <= n; ++i) z[i] = -zc * std::cos(uh * i / n);
  z[n] = h;
  return z;
}

}  // namespace

PhantomSurfaces phantom_surfaces(const Phantom& ph, double t, const PhantomMeshParams& mp) {
  PROHEART_REQUIRE(mp.edge_mm > 0 && std::isfinite(mp.edge_mm), "", "edge_mm",
                   "the surface edge length must be > 0, got " << mp.edge_mm);
  const PhantomParams& p = ph.params();
  const double a = p.lv_endo_radius_mm, c = p.lv_endo_half_length_mm;
  const double A = a + p.lv_wall_mm, C = c + p.lv_apex_wall_mm, h = p.base_height_mm;
  const double edge = mp.edge_mm;

  // Angles shared by every full-turn grid: uniform, plus the RV cavity tips at the base plane.
  const bool with_rv = !p.lv_only;
  const double w_top = with_rv ? ph.rv_half_angle(h) : 0.0;
  double r_max = A;
  for (int k = 0; k < 64; ++k) r_max = std::max(r_max, std::sqrt(ph.ray(2 * kPi * k / 64, h).q_outer));
  const int n_uni = std::max(48, static_cast<int>(std::ceil(2 * kPi * r_max / edge)));
  const double dth = 2 * kPi / n_uni;
  std::vector<double> Th;
  for (int k = 0; k < n_uni; ++k) {
    const double th = -kPi + dth * k;
    if (with_rv && std::abs(std::abs(th) - w_top) < 0.3 * dth) continue;  // no sliver beside a tip
    Th.push_back(th);
  }
  if (with_rv) {
    Th.push_back(-w_top);
    Th.push_back(w_top);
  }
  std::sort(Th.begin(), Th.end());
  const int M = static_cast<int>(Th.size());
  int tip_lo = -1, tip_hi = -1;
  for (int k = 0; with_rv && k < M; ++k) {
    if (Th[k] == -w_top) tip_lo = k;
    if (Th[k] == w_top) tip_hi = k;
  }
  PROHEART_ASSERT(!with_rv || (tip_lo >= 0 && tip_hi > tip_lo + 1), "RV crescent too narrow at the base");

  PhantomSurfaces out;
  // ---- LV endocardium: pole at (0, 0, -c); rows up to the base plane. Built cavity-outward.
  std::vector<int> endo_top(M);
  {
    Builder b;
    const auto zr = pole_rows(c, h, a, edge);
    const int apex = b.add_point(Vec3(0, 0, -c));
    std::vector<int> prev, cur(M);
    for (std::size_t i = 1; i < zr.size(); ++i) {
      for (int k = 0; k < M; ++k) cur[k] = b.add(Th[k], ph.ray(Th[k], zr[i]).q_lv_endo, zr[i]);
      for (int k = 0; k < M; ++k) {
        const int k1 = (k + 1) % M;
        if (i == 1) b.tri(apex, cur[k1], cur[k]);
        else b.quad(prev[k], prev[k1], cur[k1], cur[k]);
      }
      prev = cur;
    }
    endo_top = cur;
    out.lv_endo = b.finish(ph, t, /*flip=*/true);
    // LV cap: the same top-row points plus the axis point, normal +z.
    Builder cap;
    cap.V = b.V;  // same vertex list so the rim is bitwise equal
    const int centre = cap.add_point(Vec3(0, 0, h));
    for (int k = 0; k < M; ++k) cap.tri(centre, endo_top[k], endo_top[(k + 1) % M]);
    out.lv_cap = cap.finish(ph, t, false);
  }
  // ---- Epicardium (outer boundary of the myocardium): pole at (0, 0, -C).
  std::vector<int> epi_top(M);
  {
    Builder b;
    const auto zr = pole_rows(C, h, A, edge);
    const int apex = b.add_point(Vec3(0, 0, -C));
    std::vector<int> prev, cur(M);
    for (std::size_t i = 1; i < zr.size(); ++i) {
      for (int k = 0; k < M; ++k) cur[k] = b.add(Th[k], ph.ray(Th[k], zr[i]).q_outer, zr[i]);
      for (int k = 0; k < M; ++k) {
        const int k1 = (k + 1) % M;
        if (i == 1) b.tri(apex, cur[k1], cur[k]);
        else b.quad(prev[k], prev[k1], cur[k1], cur[k]);
      }
      prev = cur;
    }
    epi_top = cur;
    out.epi = b.finish(ph, t, false);
  }
  // ---- RV endocardium: rows from the crescent bottom to the base; each row a closed loop
  // tip(-w) -> outer sheet -> tip(+w) -> inner sheet (septum, on the LV epicardium) -> back.
  // Built cavity-outward.
  const int P = tip_hi - tip_lo + 1;  // angles per row, tips included
  std::vector<int> rv_inner_top(P), rv_outer_top(P);
  if (with_rv) {
    Builder b;
    const double zb = ph.rv_bottom_z();
    const double L = h - zb;
    // Row z: zb + L s^2 (dense near the bottom, where the crescent closes).
    const int nrows = std::max(8, static_cast<int>(std::ceil(2 * L / edge)));
    const int bottom = b.add(0, ph.ray(0, zb).q_lv_epi, zb);
    std::vector<int> prev, loop(2 * (P - 1));
    for (int j = 1; j <= nrows; ++j) {
      const double s = static_cast<double>(j) / nrows;
      const double z = j == nrows ? h : zb + L * s * s;
      const double w = j == nrows ? w_top : ph.rv_half_angle(z);
      std::vector<int> inner(P), outer(P);
      for (int m = 0; m < P; ++m) {
        const double th = j == nrows ? Th[tip_lo + m] : Th[tip_lo + m] / w_top * w;
        const RayIntervals r = ph.ray(th, z);
        if (m == 0 || m == P - 1) {
          inner[m] = outer[m] = b.add(th, r.q_lv_epi, z);
        } else {
          inner[m] = b.add(th, r.q_rv_in, z);
          outer[m] = b.add(th, r.q_rv_out, z);
        }
      }
      int idx = 0;
      for (int m = 0; m < P - 1; ++m) loop[idx++] = outer[m];
      for (int m = P - 1; m > 0; --m) loop[idx++] = inner[m];
      const int nl = static_cast<int>(loop.size());
      for (int m = 0; m < nl; ++m) {
        const int m1 = (m + 1) % nl;
        if (j == 1) b.tri(bottom, loop[m1], loop[m]);
        else b.quad(prev[m], prev[m1], loop[m1], loop[m]);
      }
      prev = loop;
      if (j == nrows) {
        rv_inner_top = inner;
        rv_outer_top = outer;
      }
    }
    out.rv_endo = b.finish(ph, t, /*flip=*/true);
    Builder cap;
    cap.V = b.V;
    for (int m = 0; m + 1 < P; ++m) {
      cap.tri(rv_inner_top[m], rv_outer_top[m], rv_outer_top[m + 1]);
      cap.tri(rv_inner_top[m], rv_outer_top[m + 1], rv_inner_top[m + 1]);
    }
    out.rv_cap = cap.finish(ph, t, false);
  }
  // ---- Base: the myocardium's cut in the plane z = h, normal +z. Vertices recomputed with the
  // same inputs as the other meshes' top rows, so they coincide bitwise.
  {
    Builder b;
    std::vector<int> en(M), ou(M), rin(M, -1), rout(M, -1);
    for (int k = 0; k < M; ++k) {
      const RayIntervals r = ph.ray(Th[k], h);
      en[k] = b.add(Th[k], r.q_lv_endo, h);
      ou[k] = b.add(Th[k], r.q_outer, h);
      if (k == tip_lo || k == tip_hi) {
        rin[k] = rout[k] = b.add(Th[k], r.q_lv_epi, h);
      } else if (k > tip_lo && k < tip_hi) {
        rin[k] = b.add(Th[k], r.q_rv_in, h);
        rout[k] = b.add(Th[k], r.q_rv_out, h);
      }
    }
    for (int k = 0; k < M; ++k) {
      const int k1 = (k + 1) % M;
      const bool ta = rin[k] >= 0, tb = rin[k1] >= 0;
      if (!ta && !tb) {
        b.quad(en[k], ou[k], ou[k1], en[k1]);
      } else if (!ta && tb) {  // none -> tip
        b.tri(en[k], ou[k], rin[k1]);
        b.tri(ou[k], ou[k1], rin[k1]);
        b.tri(en[k], rin[k1], en[k1]);
      } else if (ta && !tb) {  // tip -> none
        b.tri(en[k], rin[k], en[k1]);
        b.tri(rin[k], ou[k], ou[k1]);
        b.tri(rin[k], ou[k1], en[k1]);
      } else {  // both on the crescent (tips have rin == rout)
        b.quad(en[k], rin[k], rin[k1], en[k1]);
        b.quad(rout[k], ou[k], ou[k1], rout[k1]);
      }
    }
    out.base = b.finish(ph, t, false);
  }
  (void)endo_top;
  (void)epi_top;
  return out;
}

TriMesh flipped(const TriMesh& m) {
  TriMesh r = m;
  r.F.col(1).swap(r.F.col(2));
  return r;
}

TriMesh concatenate(const std::vector<const TriMesh*>& parts) {
  Eigen::Index nv = 0, nf = 0;
  for (const auto* p : parts) {
    nv += p->V.rows();
    nf += p->F.rows();
  }
  TriMesh r;
  r.V.resize(nv, 3);
  r.F.resize(nf, 3);
  Eigen::Index ov = 0, of = 0;
  for (const auto* p : parts) {
    r.V.middleRows(ov, p->V.rows()) = p->V;
    r.F.middleRows(of, p->F.rows()) = p->F.array() + static_cast<int>(ov);
    ov += p->V.rows();
    of += p->F.rows();
  }
  return r;
}

TriMesh merge_identical_vertices(const TriMesh& m) {
  struct Key {
    double x, y, z;
    bool operator==(const Key& o) const {
      return std::memcmp(this, &o, sizeof(Key)) == 0;
    }
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {
      std::uint64_t a, b, c;
      std::memcpy(&a, &k.x, 8);
      std::memcpy(&b, &k.y, 8);
      std::memcpy(&c, &k.z, 8);
      return static_cast<std::size_t>(a * 0x9E3779B97F4A7C15ull ^ (b + 0x632BE59BD9B4E019ull) * 31 ^ c * 131);
    }
  };
  std::unordered_map<Key, int, Hash> map;
  std::vector<int> remap(static_cast<std::size_t>(m.V.rows()));
  std::vector<Vec3> V;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const Key k{m.V(i, 0), m.V(i, 1), m.V(i, 2)};
    auto [it, inserted] = map.emplace(k, static_cast<int>(V.size()));
    if (inserted) V.emplace_back(k.x, k.y, k.z);
    remap[static_cast<std::size_t>(i)] = it->second;
  }
  TriMesh r;
  r.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  for (std::size_t i = 0; i < V.size(); ++i) r.V.row(static_cast<Eigen::Index>(i)) = V[i].transpose();
  r.F = m.F;
  for (Eigen::Index i = 0; i < r.F.size(); ++i) r.F.data()[i] = remap[static_cast<std::size_t>(r.F.data()[i])];
  return r;
}

TriMesh phantom_cavity_surface(const PhantomSurfaces& s, bool rv) {
  const TriMesh endo = flipped(rv ? s.rv_endo : s.lv_endo);
  return merge_identical_vertices(concatenate({&endo, rv ? &s.rv_cap : &s.lv_cap}));
}

TriMesh phantom_myocardium_surface(const PhantomSurfaces& s) {
  return merge_identical_vertices(concatenate({&s.lv_endo, &s.rv_endo, &s.epi, &s.base}));
}

PhantomBoundaryDistance::PhantomBoundaryDistance(const Phantom& ph, double t_ms, double edge_mm)
    : dist_([&] {
        PhantomMeshParams mp;
        mp.edge_mm = edge_mm;
        const PhantomSurfaces s = phantom_surfaces(ph, t_ms, mp);
        return concatenate({&s.lv_endo, &s.rv_endo, &s.epi, &s.base});
      }()) {}

}  // namespace proheart
