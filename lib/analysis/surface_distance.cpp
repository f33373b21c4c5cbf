#include "analysis/surface_distance.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace proheart {

Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double den = d1 - d3;
    return den > 0 ? Vec3(a + (d1 / den) * ab) : a;
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double den = d2 - d6;
    return den > 0 ? Vec3(a + (d2 / den) * ac) : a;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double den = (d4 - d3) + (d5 - d6);
    return den > 0 ? Vec3(b + ((d4 - d3) / den) * (c - b)) : b;
  }
  const double sum = va + vb + vc;
  if (!(sum > 0)) {  // degenerate (collinear) triangle: best of the three edges
    auto seg = [&](const Vec3& u, const Vec3& v) {
      const Vec3 e = v - u;
      const double l2 = e.squaredNorm();
      const double t = l2 > 0 ? std::clamp((p - u).dot(e) / l2, 0.0, 1.0) : 0.0;
      return Vec3(u + t * e);
    };
    Vec3 best = seg(a, b);
    for (const Vec3& q : {seg(b, c), seg(c, a)})
      if ((q - p).squaredNorm() < (best - p).squaredNorm()) best = q;
    return best;
  }
  const double v = vb / sum, w = vc / sum;
  return a + ab * v + ac * w;
}

std::vector<double> distances_to_surface(const Points& P, const std::vector<int>& queries,
                                         const Triangles& F) {
  const Eigen::Index nf = F.rows();
  std::vector<Vec3> centre(static_cast<std::size_t>(nf));
  std::vector<double> radius(static_cast<std::size_t>(nf));
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Vec3 a = P.row(F(f, 0)).transpose(), b = P.row(F(f, 1)).transpose(),
               c = P.row(F(f, 2)).transpose();
    const Vec3 m = (a + b + c) / 3.0;
    centre[static_cast<std::size_t>(f)] = m;
    radius[static_cast<std::size_t>(f)] =
        std::sqrt(std::max({(a - m).squaredNorm(), (b - m).squaredNorm(), (c - m).squaredNorm()}));
  }
  std::vector<double> out;
  out.reserve(queries.size());
  std::vector<double> bound(static_cast<std::size_t>(nf));
  auto exact = [&](const Vec3& p, Eigen::Index f) {
    const Vec3 c = closest_point_on_triangle(p, P.row(F(f, 0)).transpose(),
                                             P.row(F(f, 1)).transpose(), P.row(F(f, 2)).transpose());
    return (c - p).norm();
  };
  for (int q : queries) {
    const Vec3 p = P.row(q).transpose();
    // Lower bound per triangle: |p - centre| - radius. Start from the triangle with the smallest
    // bound (a tight upper bound), then test exactly only the triangles that could be closer.
    Eigen::Index first = 0;
    for (Eigen::Index f = 0; f < nf; ++f) {
      const auto i = static_cast<std::size_t>(f);
      bound[i] = (p - centre[i]).norm() - radius[i];
      if (bound[i] < bound[static_cast<std::size_t>(first)]) first = f;
    }
    double best = nf > 0 ? exact(p, first) : std::numeric_limits<double>::infinity();
    for (Eigen::Index f = 0; f < nf; ++f)
      if (bound[static_cast<std::size_t>(f)] < best && f != first) best = std::min(best, exact(p, f));
    out.push_back(best);
  }
  return out;
}

}  // namespace proheart
