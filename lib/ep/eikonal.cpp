#include "ep/eikonal.h"

#include <cmath>
#include <limits>
#include <queue>

#include "core/error.h"
#include "core/log.h"

namespace proheart {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// min over y in the simplex spanned by x_j (j < k, k = 1..3) of T(y) + |x - y|_Minv, with T linear.
// X: columns are x_j - x (vectors from the target to the known vertices), Tj their times.
double local_update(const Mat3& Minv, const Vec3* e, const double* Tj, int k) {
  if (k == 1) return Tj[0] + std::sqrt(e[0].dot(Minv * e[0]));
  // Parametrise y = x_0 + E lambda, E = [x_1 - x_0, ...], a = x - x_0 = -e[0]. Stationarity
  // gives lambda = G^-1 (b - q d) with G = E^T Minv E, b = E^T Minv a, d = T_j - T_0 and
  // q = |x - y|_Minv = |w0|_Minv / sqrt(1 - d^T G^-1 d), w0 = a - E G^-1 b.
  const Vec3 a = -e[0];
  if (k == 2) {
    const Vec3 E = e[1] - e[0];
    const Vec3 ME = Minv * E;
    const double G = E.dot(ME), b = a.dot(ME), d = Tj[1] - Tj[0];
    if (!(G > 0)) return kInf;
    const double v2 = d * d / G;
    if (!(v2 < 1.0)) return kInf;
    const Vec3 w0 = a - E * (b / G);
    const double q = std::sqrt(std::max(0.0, w0.dot(Minv * w0)) / (1.0 - v2));
    const double lam = (b - q * d) / G;
    if (lam < -1e-12 || lam > 1 + 1e-12) return kInf;
    return Tj[0] + d * lam + q;
  }
  Eigen::Matrix<double, 3, 2> E;
  E.col(0) = e[1] - e[0];
  E.col(1) = e[2] - e[0];
  const Eigen::Matrix<double, 3, 2> ME = Minv * E;
  const Eigen::Matrix2d G = E.transpose() * ME;
  const double det = G.determinant();
  if (!(det > 1e-300)) return kInf;
  const Eigen::Matrix2d Gi = G.inverse();
  const Eigen::Vector2d b = ME.transpose() * a;
  const Eigen::Vector2d d(Tj[1] - Tj[0], Tj[2] - Tj[0]);
  const Eigen::Vector2d Gb = Gi * b, Gd = Gi * d;
  const double v2 = d.dot(Gd);
  if (!(v2 < 1.0)) return kInf;  // the front would cross the face faster than the local speed
  const Vec3 w0 = a - E * Gb;
  const double q = std::sqrt(std::max(0.0, w0.dot(Minv * w0)) / (1.0 - v2));
  const Eigen::Vector2d lam = Gb - q * Gd;
  const double tol = -1e-12;
  if ((lam.array() < tol).any() || lam.sum() > 1.0 - tol) return kInf;
  return Tj[0] + d.dot(lam) + q;
}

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
  // Per-tet metric Minv = V^-1 (ms^2/mm^2); a zero scale marks a blocked tet.
  std::vector<Mat3> metric(static_cast<std::size_t>(m));
  std::vector<char> blocked(static_cast<std::size_t>(m), 0);
  for (Eigen::Index t = 0; t < m; ++t) {
    const double s = p.tet_scale.empty() ? 1.0 : p.tet_scale[static_cast<std::size_t>(t)];
    PROHEART_REQUIRE(std::isfinite(s) && s >= 0, src, "tet_scale[" + std::to_string(t) + "]",
                     "must be finite and >= 0, got " << s);
    if (s == 0) {
      blocked[static_cast<std::size_t>(t)] = 1;
      continue;
    }
    const double c2 = p.cv_mm_per_ms * p.cv_mm_per_ms * s;
    if (p.fibres.rows() == 0) {
      metric[static_cast<std::size_t>(t)] = Mat3::Identity() / c2;
    } else {
      const Vec3 f = p.fibres.row(t).transpose();
      const double len = f.norm();
      PROHEART_REQUIRE(std::isfinite(len) && std::abs(len - 1.0) <= 1e-3, src,
                       "fibres[" + std::to_string(t) + "]",
                       "fibre of tet " << t << " must be a finite unit vector, |f| = " << len);
      const Mat3 ff = f * f.transpose();
      metric[static_cast<std::size_t>(t)] = (ff + (Mat3::Identity() - ff) / p.r) / c2;
    }
  }
  // Node -> tets (CSR).
  std::vector<int> start(static_cast<std::size_t>(n) + 1, 0), adj(static_cast<std::size_t>(4 * m));
  for (Eigen::Index t = 0; t < m; ++t)
    for (int a = 0; a < 4; ++a) {
      const int v = mesh.tets(t, a);
      PROHEART_REQUIRE(v >= 0 && v < n, src, "tets[" + std::to_string(t) + "]", "vertex out of range");
      ++start[static_cast<std::size_t>(v) + 1];
    }
  for (Eigen::Index i = 0; i < n; ++i) start[i + 1] += start[i];
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (Eigen::Index t = 0; t < m; ++t)
      for (int a = 0; a < 4; ++a) adj[static_cast<std::size_t>(fill[mesh.tets(t, a)]++)] = static_cast<int>(t);
  }

  std::vector<double> T(static_cast<std::size_t>(n), kInf);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  for (std::size_t s = 0; s < p.sources.size(); ++s) {
    PROHEART_REQUIRE(std::isfinite(p.sources[s].time_ms), src, "sources[" + std::to_string(s) + "]",
                     "time must be finite");
    for (int v : p.sources[s].nodes) {
      PROHEART_REQUIRE(v >= 0 && v < n, src, "sources[" + std::to_string(s) + "]",
                       "node " << v << " outside [0, " << n << ")");
      if (p.sources[s].time_ms < T[v]) {
        T[v] = p.sources[s].time_ms;
        heap.emplace(T[v], v);
      }
    }
  }
  EikonalResult R;
  // Re-push a node only for an improvement above 1e-6 ms (+ 1e-9 relative): the anisotropic
  // local solver is not causal, so without it a node is corrected again and again by amounts
  // far below any meaningful accuracy.
  const double abs_tol = 1e-6, rel = 1e-9;
  while (!heap.empty()) {
    const auto [tv, v] = heap.top();
    heap.pop();
    if (tv > T[v]) continue;  // stale entry
    // Update the other vertices of every tet around v, using the current times of the tet.
    for (int q = start[v]; q < start[v + 1]; ++q) {
      const int t = adj[q];
      if (blocked[t]) continue;
      for (int a = 0; a < 4; ++a) {
        const int x = mesh.tets(t, a);
        if (x == v) continue;
        const Vec3 px = mesh.points.row(x).transpose();
        // Known vertices of the tet other than x, including v.
        int idx[3];
        int kk = 0;
        for (int b = 0; b < 4; ++b)
          if (b != a && std::isfinite(T[mesh.tets(t, b)])) idx[kk++] = mesh.tets(t, b);
        double best = T[x];
        Vec3 e[3];
        double tj[3];
        // All subsets of the known vertices containing v: vertex v, edges (v, w), face.
        int others[2];
        int no = 0;
        for (int j = 0; j < kk; ++j)
          if (idx[j] != v) others[no++] = idx[j];
        auto eval = [&](const int* ids, int k) {
          for (int j = 0; j < k; ++j) {
            e[j] = mesh.points.row(ids[j]).transpose() - px;
            tj[j] = T[ids[j]];
          }
          best = std::min(best, local_update(metric[t], e, tj, k));
          ++R.updates;
        };
        int ids[3] = {v, 0, 0};
        eval(ids, 1);
        for (int j = 0; j < no; ++j) {
          ids[1] = others[j];
          eval(ids, 2);
        }
        if (no == 2) {
          ids[1] = others[0];
          ids[2] = others[1];
          eval(ids, 3);
        }
        if (best < T[x] - abs_tol - rel * best || (std::isinf(T[x]) && std::isfinite(best))) {
          T[x] = best;
          heap.emplace(best, x);
        }
      }
    }
  }
  R.activation_ms.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) R.activation_ms[i] = std::isfinite(T[i]) ? T[i] : -1.0;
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
