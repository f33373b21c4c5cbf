#include "ep/eikonal.h"

#include <cmath>
#include <limits>
#include <algorithm>
#include <queue>

#include "core/error.h"
#include "core/log.h"

namespace proheart {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Symmetric 3x3 metric stored as xx, xy, xz, yy, yz, zz.
struct Metric {
  double m[6];
  double dot(const double* a, const double* b) const {
    return a[0] * (m[0] * b[0] + m[1] * b[1] + m[2] * b[2]) + a[1] * (m[1] * b[0] + m[3] * b[1] + m[4] * b[2]) +
           a[2] * (m[2] * b[0] + m[4] * b[1] + m[5] * b[2]);
  }
};

// Local solver of one tet for target x from the known vertices p0 (the node just finalised or
// improved), p1, p2 (either may be missing): the minimum over y in the simplex they span of
// T(y) + |x - y|_M, with T linear on it and |v|_M = sqrt(v^T M v), M = V^-1 the tet's metric.
// With y = p0 + E lambda, E = [p1 - p0, p2 - p0], a = x - p0, G = E^T M E, b = E^T M a,
// d = (T1 - T0, T2 - T0), stationarity gives lambda = G^-1 (b - q d) with
// q = |x - y|_M = sqrt((a^T M a - b^T G^-1 b) / (1 - d^T G^-1 d)). The objective is convex in
// lambda, so an interior stationary point of the face is its minimum; otherwise the minimum is
// on an edge (same formula, one column), or at a vertex. Only the sub-simplices containing p0
// are tried here: the others were tried when their own vertices were last improved.
struct LocalSolve {
  const Metric& M;
  double a[3], e1[3], e2[3];
  double aa = 0;

  double vertex(double T0) const { return T0 + std::sqrt(aa); }

  // Edge p0 -> p0 + e: lambda in [0, 1]; +inf if the stationary point is outside.
  double edge(const double* e, double T0, double T1) const {
    const double G = M.dot(e, e), b = M.dot(e, a), d = T1 - T0;
    if (!(G > 0)) return kInf;
    const double v2 = d * d / G;
    if (!(v2 < 1.0)) return kInf;
    const double q = std::sqrt(std::max(0.0, aa - b * b / G) / (1.0 - v2));
    const double lam = (b - q * d) / G;
    if (lam < 0.0 || lam > 1.0) return kInf;
    return T0 + d * lam + q;
  }

  // Face: +inf if the stationary point is outside the triangle.
  double face(double T0, double T1, double T2) const {
    const double G11 = M.dot(e1, e1), G12 = M.dot(e1, e2), G22 = M.dot(e2, e2);
    const double b1 = M.dot(e1, a), b2 = M.dot(e2, a);
    const double det = G11 * G22 - G12 * G12;
    if (!(det > 1e-14 * G11 * G22)) return kInf;
    const double d1 = T1 - T0, d2 = T2 - T0;
    const double gb1 = (G22 * b1 - G12 * b2) / det, gb2 = (G11 * b2 - G12 * b1) / det;
    const double gd1 = (G22 * d1 - G12 * d2) / det, gd2 = (G11 * d2 - G12 * d1) / det;
    const double v2 = d1 * gd1 + d2 * gd2;
    if (!(v2 < 1.0)) return kInf;  // the front would cross the face faster than the local speed
    const double q = std::sqrt(std::max(0.0, aa - (b1 * gb1 + b2 * gb2)) / (1.0 - v2));
    const double l1 = gb1 - q * gd1, l2 = gb2 - q * gd2;
    if (l1 < 0.0 || l2 < 0.0 || l1 + l2 > 1.0) return kInf;
    return T0 + d1 * l1 + d2 * l2 + q;
  }
};

}  // namespace

EikonalResult eikonal_activation(const TetMesh& mesh, const EikonalParams& p, const std::string& src) {
  Stopwatch watch;
  const Eigen::Index n = mesh.point_count(), m = mesh.tet_count();
  PROHEART_REQUIRE(std::isfinite(p.cv_mm_per_ms) && p.cv_mm_per_ms > 0, src, "cv_mm_per_ms",
                   "must be > 0, got " << p.cv_mm_per_ms);
  PROHEART_REQUIRE(p.fibres.rows() == 0 || (p.r > 0 && p.r <= 1), src, "r",
                   "must be in (0, 1], got " << p.r);
  PROHEART_REQUIRE(p.fibres.rows() == 0 || p.fibres.rows() == m, src, "fibres",
                   "expected " << m << " rows, got " << p.fibres.rows());
  PROHEART_REQUIRE(p.tet_scale.empty() || static_cast<Eigen::Index>(p.tet_scale.size()) == m, src,
                   "tet_scale", "expected " << m << " values");
  PROHEART_REQUIRE(!p.sources.empty(), src, "sources", "no activation source");
  PROHEART_REQUIRE(std::isfinite(p.curvature_mm2_per_ms) && p.curvature_mm2_per_ms >= 0, src, "curvature_mm2_per_ms",
                   "must be finite and >= 0, got " << p.curvature_mm2_per_ms);
  // Flat copies: tets (4 ints), points (3 doubles), per-tet metric M = V^-1 (ms^2/mm^2); a zero
  // scale marks a blocked tet (never used by the local solver).
  std::vector<int> tet(static_cast<std::size_t>(4 * m));
  std::vector<double> pts(static_cast<std::size_t>(3 * n));
  for (Eigen::Index i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) pts[static_cast<std::size_t>(3 * i + c)] = mesh.points(i, c);
  std::vector<Metric> metric(static_cast<std::size_t>(m));
  std::vector<char> blocked(static_cast<std::size_t>(m), 0);
  std::vector<Mat3> vel(static_cast<std::size_t>(m), Mat3::Zero());  // V (mm^2/ms^2)
  for (Eigen::Index t = 0; t < m; ++t) {
    for (int a = 0; a < 4; ++a) {
      const int v = mesh.tets(t, a);
      PROHEART_REQUIRE(v >= 0 && v < n, src, "tets[" + std::to_string(t) + "]", "vertex out of range");
      tet[static_cast<std::size_t>(4 * t + a)] = v;
    }
    const double s = p.tet_scale.empty() ? 1.0 : p.tet_scale[static_cast<std::size_t>(t)];
    PROHEART_REQUIRE(std::isfinite(s) && s >= 0, src, "tet_scale[" + std::to_string(t) + "]",
                     "must be finite and >= 0, got " << s);
    if (s == 0) {
      blocked[static_cast<std::size_t>(t)] = 1;
      continue;
    }
    const double c2 = p.cv_mm_per_ms * p.cv_mm_per_ms * s;
    if (p.fibres.rows() == 0) {
      vel[t] = Mat3::Identity() * c2;
    } else {
      const Vec3 f = p.fibres.row(t).transpose();
      const double len = f.norm();
      PROHEART_REQUIRE(std::isfinite(len) && std::abs(len - 1.0) <= 1e-3, src,
                       "fibres[" + std::to_string(t) + "]",
                       "fibre of tet " << t << " must be a finite unit vector, |f| = " << len);
      const Mat3 ff = f * f.transpose() / f.squaredNorm();
      vel[t] = (p.r * Mat3::Identity() + (1 - p.r) * ff) * c2;
    }
  }
  for (Eigen::Index t = 0; t < m; ++t) {
    if (blocked[t]) continue;
    const Mat3 Mt = vel[t].inverse();
    Metric& mt = metric[static_cast<std::size_t>(t)];
    mt.m[0] = Mt(0, 0), mt.m[1] = Mt(0, 1), mt.m[2] = Mt(0, 2), mt.m[3] = Mt(1, 1), mt.m[4] = Mt(1, 2),
    mt.m[5] = Mt(2, 2);
  }
  // Node -> unblocked tets (CSR).
  std::vector<int> start(static_cast<std::size_t>(n) + 1, 0);
  for (Eigen::Index t = 0; t < m; ++t)
    if (!blocked[static_cast<std::size_t>(t)])
      for (int a = 0; a < 4; ++a) ++start[static_cast<std::size_t>(tet[static_cast<std::size_t>(4 * t + a)]) + 1];
  for (Eigen::Index i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<int> adj(static_cast<std::size_t>(start[n]));
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (Eigen::Index t = 0; t < m; ++t)
      if (!blocked[static_cast<std::size_t>(t)])
        for (int a = 0; a < 4; ++a) adj[static_cast<std::size_t>(fill[tet[static_cast<std::size_t>(4 * t + a)]]++)] = static_cast<int>(t);
  }

  EikonalResult R;
  std::vector<double> T(static_cast<std::size_t>(n), kInf);
  // Binary heap of (time, node) with lazy deletion: an improved node is pushed again and its
  // stale entries are skipped when popped.
  using Item = std::pair<double, int>;
  std::vector<Item> storage;
  storage.reserve(static_cast<std::size_t>(4 * n));
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap(std::greater<Item>(), std::move(storage));
  for (std::size_t s = 0; s < p.sources.size(); ++s) {
    PROHEART_REQUIRE(std::isfinite(p.sources[s].time_ms), src, "sources[" + std::to_string(s) + "]",
                     "time must be finite");
    for (int v : p.sources[s].nodes)
      PROHEART_REQUIRE(v >= 0 && v < n, src, "sources[" + std::to_string(s) + "]",
                       "node " << v << " outside [0, " << n << ")");
  }
  // Label-correcting fast marching: the anisotropic local solver is not causal (a node can be
  // improved after it was popped, through a face whose other vertices come later), so an
  // improved node goes back into the heap. Improvements below `tol` (ms) are not propagated:
  // without that threshold a node would be corrected again and again by round-off amounts.
  const double tol = 1e-9;
  long pops = 0;
  auto march = [&](const std::vector<Metric>& metric) {
    std::fill(T.begin(), T.end(), kInf);
    for (const auto& so : p.sources)
      for (int v : so.nodes)
        if (so.time_ms < T[v]) {
          T[v] = so.time_ms;
          heap.emplace(T[v], v);
        }
    while (!heap.empty()) {
      const auto [tv, v] = heap.top();
      heap.pop();
      if (tv > T[v]) continue;  // stale entry
      ++pops;
      const double* pv = &pts[static_cast<std::size_t>(3 * v)];
      for (int q = start[v]; q < start[v + 1]; ++q) {
        const int t = adj[q];
        const int* tv4 = &tet[static_cast<std::size_t>(4 * t)];
        for (int a = 0; a < 4; ++a) {
          const int x = tv4[a];
          if (x == v) continue;
          // The two vertices of the tet other than x and v, and whether they have a time.
          int w[2], nw = 0;
          for (int b = 0; b < 4; ++b)
            if (tv4[b] != x && tv4[b] != v) w[nw++] = tv4[b];
          const double T0 = T[v], T1 = T[w[0]], T2 = T[w[1]];
          // Every candidate is T(y) + |x - y|_M with y on the known part of the face, so at
          // least the smallest known time there: x already at or below it cannot improve.
          if (T[x] <= std::min(T0, std::min(T1, T2))) continue;
          const double* px = &pts[static_cast<std::size_t>(3 * x)];
          LocalSolve L{metric[static_cast<std::size_t>(t)], {}, {}, {}};
          for (int c = 0; c < 3; ++c) L.a[c] = px[c] - pv[c];
          L.aa = L.M.dot(L.a, L.a);
          const bool k1 = T1 < kInf, k2 = T2 < kInf;
          for (int c = 0; c < 3; ++c) {
            L.e1[c] = pts[static_cast<std::size_t>(3 * w[0] + c)] - pv[c];
            L.e2[c] = pts[static_cast<std::size_t>(3 * w[1] + c)] - pv[c];
          }
          double best = kInf;
          ++R.updates;
          if (k1 && k2) best = L.face(T0, T1, T2);
          if (best == kInf) {
            // The face's minimum (if any) is on its boundary: the edges through v, then v.
            const double b1 = k1 ? L.edge(L.e1, T0, T1) : kInf;
            const double b2 = k2 ? L.edge(L.e2, T0, T2) : kInf;
            best = std::min(b1, b2);
            if (best == kInf) best = L.vertex(T0);
          }
          if (best < T[x] - tol) {
            T[x] = best;
            heap.emplace(best, x);
          }
        }
      }
    }
  };
  march(metric);
  if (p.curvature_mm2_per_ms > 0) {
    // Eikonal-diffusion correction (see the header): per node L = div(D grad T) of the last map
    // (P1, lumped mass, no-flux boundaries), per tet the speed divided by 1 + L (the mean of its
    // vertices, clamped to [kMinFactor, kMaxFactor]), then march again.
    constexpr double kMinFactor = 0.5, kMaxFactor = 3.0;
    std::vector<double> vol(static_cast<std::size_t>(m), 0.0), mass(static_cast<std::size_t>(n), 0.0);
    std::vector<Eigen::Matrix<double, 4, 3>> grad(static_cast<std::size_t>(m));
    std::vector<Mat3> D(static_cast<std::size_t>(m));
    std::vector<char> in_L(static_cast<std::size_t>(m), 0);
    const double dc = p.curvature_mm2_per_ms / (p.cv_mm_per_ms * p.cv_mm_per_ms);
    for (Eigen::Index t = 0; t < m; ++t) {
      if (blocked[t]) continue;
      const int* tv4 = &tet[static_cast<std::size_t>(4 * t)];
      Mat3 E;
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < 3; ++c) E(c, a) = pts[3 * tv4[a + 1] + c] - pts[3 * tv4[0] + c];
      const double det = E.determinant();
      if (!(std::abs(det) > 0)) continue;  // a flat tet carries no gradient: left out of L
      in_L[t] = 1;
      vol[t] = std::abs(det) / 6;
      const Mat3 Ei = E.inverse();  // row a: gradient of barycentric a + 1
      for (int a = 0; a < 3; ++a) grad[t].row(a + 1) = Ei.row(a);
      grad[t].row(0) = -(Ei.row(0) + Ei.row(1) + Ei.row(2));
      for (int a = 0; a < 4; ++a) mass[tv4[a]] += vol[t] / 4;
      D[t] = vel[t] * dc;  // D = d V / cv^2: d along the fibre, the same anisotropy and scale as V
    }
    std::vector<Metric> scaled = metric;
    std::vector<double> acc(static_cast<std::size_t>(n));
    // A source's time is imposed (a stimulated region drives the tissue): no-flux does not hold
    // there and its nodes carry no correction (L = 0), or a planar front leaving a stimulated
    // face would bend where that face meets a wall.
    std::vector<char> source(static_cast<std::size_t>(n), 0);
    for (const auto& so : p.sources)
      for (int v : so.nodes) source[static_cast<std::size_t>(v)] = 1;
    for (Eigen::Index t = 0; t < m; ++t) {
      if (!in_L[t]) continue;
      const int* tv4 = &tet[static_cast<std::size_t>(4 * t)];
      Vec3 g = Vec3::Zero();
      bool reached = true;
      for (int a = 0; a < 4; ++a) {
        reached = reached && T[tv4[a]] < kInf;
        if (reached) g += grad[t].row(a).transpose() * T[tv4[a]];
      }
      if (!reached) continue;
      const Vec3 q = D[t] * g;
      for (int a = 0; a < 4; ++a) acc[tv4[a]] -= vol[t] * grad[t].row(a).dot(q);
    }
    for (Eigen::Index t = 0; t < m; ++t) {
      if (!in_L[t]) continue;
      const int* tv4 = &tet[static_cast<std::size_t>(4 * t)];
      double L = 0;
      for (int a = 0; a < 4; ++a)
        if (!source[tv4[a]]) L += acc[tv4[a]] / mass[tv4[a]] / 4;
      const double phi = std::clamp(1.0 + L, kMinFactor, kMaxFactor);
      for (int c = 0; c < 6; ++c) scaled[t].m[c] = metric[t].m[c] * phi * phi;
    }
    march(scaled);
  }
  R.activation_ms.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) R.activation_ms[i] = std::isfinite(T[i]) ? T[i] : -1.0;
  R.pops = pops;
  R.wall_ms = watch.elapsed_ms();
  return R;
}

double rms_difference_ms(const std::vector<double>& a, const std::vector<double>& b, long* count) {
  PROHEART_ASSERT(a.size() == b.size(), "maps of different sizes");
  double s = 0;
  long c = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] >= 0 && b[i] >= 0) {
      s += (a[i] - b[i]) * (a[i] - b[i]);
      ++c;
    }
  if (count) *count = c;
  return c ? std::sqrt(s / c) : 0.0;
}

}  // namespace proheart
