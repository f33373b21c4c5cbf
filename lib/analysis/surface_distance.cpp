#include "analysis/surface_distance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>
#include <utility>

#include "core/error.h"

namespace proheart {

std::vector<double> distances_to_surface(const Points& P, const std::vector<int>& queries,
                                         const Triangles& F) {
  std::vector<double> out;
  out.reserve(queries.size());
  if (F.rows() == 0) {
    out.assign(queries.size(), std::numeric_limits<double>::infinity());
    return out;
  }
  const TriangleDistance dist(TriMesh{P, F});
  for (int q : queries) out.push_back(dist.distance(P.row(q).transpose()));
  return out;
}

namespace {

struct Directed {
  double mean = 0, p95 = 0, max = 0;
  long samples = 0;
};

// Distances from samples of `from` to `to`: the centroids of the n^2 sub-triangles of each face
// (n = round(longest edge / spacing), at least 1), weighted by their area, for the mean and the percentile;
// and the vertices of `from`, for the maximum only (a surface's farthest point is often a vertex).
Directed directed(const TriMesh& from, const TriangleDistance& to, double spacing) {
  const Eigen::Index nf = from.face_count();
  // Faces split over the hardware threads (at most 8); each keeps its own (d, w) list.
  const unsigned nt = std::max(1u, std::min(8u, std::thread::hardware_concurrency()));
  std::vector<std::vector<std::pair<double, double>>> part(nt);
  std::vector<double> vmax(nt, 0.0);
  std::vector<char> used(static_cast<std::size_t>(from.V.rows()), 0);
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) used[static_cast<std::size_t>(from.F(f, c))] = 1;
  auto work = [&](unsigned t) {
    auto& out = part[t];
    for (Eigen::Index f = t; f < nf; f += nt) {
      const Vec3 a = from.V.row(from.F(f, 0)).transpose();
      const Vec3 b = from.V.row(from.F(f, 1)).transpose();
      const Vec3 c = from.V.row(from.F(f, 2)).transpose();
      const double area = 0.5 * (b - a).cross(c - a).norm();
      if (!(area > 0)) continue;  // a degenerate face has no area to weigh
      const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
      const int n = std::max(1, static_cast<int>(std::lround(longest / spacing)));
      const double w = area / (static_cast<double>(n) * n);
      const Vec3 u = (b - a) / n, v = (c - a) / n;
      for (int i = 0; i < n; ++i)
        for (int j = 0; i + j < n; ++j) {
          out.emplace_back(to.distance(a + (i + 1.0 / 3) * u + (j + 1.0 / 3) * v), w);
          if (i + j + 1 < n) out.emplace_back(to.distance(a + (i + 2.0 / 3) * u + (j + 2.0 / 3) * v), w);
        }
    }
    for (Eigen::Index k = t; k < from.V.rows(); k += nt)
      if (used[static_cast<std::size_t>(k)]) vmax[t] = std::max(vmax[t], to.distance(from.V.row(k).transpose()));
  };
  std::vector<std::thread> threads;
  for (unsigned t = 1; t < nt; ++t) threads.emplace_back(work, t);
  work(0);
  for (auto& th : threads) th.join();
  std::vector<std::pair<double, double>> s;
  for (auto& p : part) s.insert(s.end(), p.begin(), p.end());
  Directed r;
  r.samples = static_cast<long>(s.size());
  if (s.empty()) return r;
  std::sort(s.begin(), s.end());
  double total = 0, sum = 0;
  for (const auto& [d, w] : s) {
    total += w;
    sum += d * w;
  }
  r.mean = sum / total;
  r.max = std::max(s.back().first, *std::max_element(vmax.begin(), vmax.end()));
  double cum = 0;
  r.p95 = s.back().first;
  for (const auto& [d, w] : s) {
    cum += w;
    if (cum >= 0.95 * total) {
      r.p95 = d;
      break;
    }
  }
  return r;
}

}  // namespace

SurfaceDistanceStats surface_distance_stats(const TriMesh& a, const TriMesh& b, double spacing) {
  PROHEART_REQUIRE(a.face_count() > 0 && b.face_count() > 0, "", "surface",
                   "distance between surfaces needs faces on both, got " << a.face_count() << " and "
                                                                         << b.face_count());
  PROHEART_REQUIRE(spacing > 0 && std::isfinite(spacing), "", "sample_spacing_mm", "must be > 0, got " << spacing);
  // Buckets of a few faces: near queries check few triangles, far ones (a poor model, 10-20 mm
  // off) few rings of buckets (4.5 face sizes: measured fastest of 3, 4.5, 6 and 10 on both).
  auto cell = [](const TriMesh& m) {
    double area = 0;
    for (Eigen::Index f = 0; f < m.face_count(); ++f)
      area += 0.5 * (m.V.row(m.F(f, 1)) - m.V.row(m.F(f, 0))).cross(m.V.row(m.F(f, 2)) - m.V.row(m.F(f, 0))).norm();
    return 4.5 * std::sqrt(area / static_cast<double>(m.face_count()));
  };
  const TriangleDistance to_a(a, cell(a)), to_b(b, cell(b));
  const Directed ab = directed(a, to_b, spacing), ba = directed(b, to_a, spacing);
  PROHEART_REQUIRE(ab.samples > 0 && ba.samples > 0, "", "surface", "all faces are degenerate");
  SurfaceDistanceStats r;
  r.mean_a_to_b_mm = ab.mean;
  r.p95_a_to_b_mm = ab.p95;
  r.max_a_to_b_mm = ab.max;
  r.mean_b_to_a_mm = ba.mean;
  r.p95_b_to_a_mm = ba.p95;
  r.max_b_to_a_mm = ba.max;
  r.samples_a = ab.samples;
  r.samples_b = ba.samples;
  r.mean_mm = 0.5 * (ab.mean + ba.mean);
  r.p95_mm = std::max(ab.p95, ba.p95);
  r.hausdorff_mm = std::max(ab.max, ba.max);
  return r;
}

}  // namespace proheart
