#include "surface/triangle_distance.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/grid_rings.h"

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

TriangleDistance::TriangleDistance(const TriMesh& mesh, double cell_mm) : mesh_(mesh) {
  PROHEART_REQUIRE(mesh.F.rows() > 0, "", "mesh", "distance to an empty mesh");
  const BBox3 box = bounding_box(mesh.V);
  const Vec3 size = box.size().cwiseMax(1e-6);
  if (cell_mm <= 0) {
    double area = 0;
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
      const Vec3 a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
      area += 0.5 * (b - a).cross(c - a).norm();
    }
    // Cells of a few triangle sizes: few rings to search for points far from the surface.
    cell_mm = std::max(1e-3, 6 * std::sqrt(area / static_cast<double>(mesh.F.rows())));
    cell_mm = std::max(cell_mm, size.maxCoeff() / 128);
  }
  cell_ = cell_mm;
  origin_ = box.lo;
  for (int d = 0; d < 3; ++d) dims_[d] = std::max(1, static_cast<int>(std::ceil(size[d] / cell_)) + 1);
  const std::size_t ncell = static_cast<std::size_t>(dims_.x()) * dims_.y() * dims_.z();
  std::vector<std::uint32_t> count(ncell + 1, 0);
  auto cells_of = [&](Eigen::Index f, auto&& visit) {
    Vec3 lo = mesh_.V.row(mesh_.F(f, 0)), hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = lo.cwiseMin(Vec3(mesh_.V.row(mesh_.F(f, k))));
      hi = hi.cwiseMax(Vec3(mesh_.V.row(mesh_.F(f, k))));
    }
    Vec3i l, u;
    for (int d = 0; d < 3; ++d) {
      l[d] = std::clamp(static_cast<int>(std::floor((lo[d] - origin_[d]) / cell_)), 0, dims_[d] - 1);
      u[d] = std::clamp(static_cast<int>(std::floor((hi[d] - origin_[d]) / cell_)), 0, dims_[d] - 1);
    }
    for (int z = l.z(); z <= u.z(); ++z)
      for (int y = l.y(); y <= u.y(); ++y)
        for (int x = l.x(); x <= u.x(); ++x)
          visit(static_cast<std::size_t>(x) + static_cast<std::size_t>(dims_.x()) * (y + static_cast<std::size_t>(dims_.y()) * z));
  };
  face_box_.resize(static_cast<std::size_t>(mesh_.F.rows()) * 6);
  for (Eigen::Index f = 0; f < mesh_.F.rows(); ++f) {
    Vec3 lo = mesh_.V.row(mesh_.F(f, 0)), hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = lo.cwiseMin(Vec3(mesh_.V.row(mesh_.F(f, k))));
      hi = hi.cwiseMax(Vec3(mesh_.V.row(mesh_.F(f, k))));
    }
    for (int d = 0; d < 3; ++d) {
      face_box_[static_cast<std::size_t>(f) * 6 + d] = lo[d];
      face_box_[static_cast<std::size_t>(f) * 6 + 3 + d] = hi[d];
    }
  }
  for (Eigen::Index f = 0; f < mesh_.F.rows(); ++f) cells_of(f, [&](std::size_t c) { ++count[c + 1]; });
  for (std::size_t i = 0; i < ncell; ++i) count[i + 1] += count[i];
  start_ = count;
  items_.resize(count[ncell]);
  std::vector<std::uint32_t> fill(count.begin(), count.end() - 1);
  for (Eigen::Index f = 0; f < mesh_.F.rows(); ++f)
    cells_of(f, [&](std::size_t c) { items_[fill[c]++] = static_cast<std::uint32_t>(f); });
}

double TriangleDistance::distance(const Vec3& q, Vec3* closest) const {
  // Search shells of cells around q's (clamped) cell until no closer triangle can exist.
  Vec3i qc;
  for (int d = 0; d < 3; ++d)
    qc[d] = std::clamp(static_cast<int>(std::floor((q[d] - origin_[d]) / cell_)), 0, dims_[d] - 1);
  double best = std::numeric_limits<double>::infinity(), best2 = best;
  Vec3 best_p = Vec3::Zero();
  auto visit = [&](int x, int y, int z) {
    const std::size_t c = static_cast<std::size_t>(x) + static_cast<std::size_t>(dims_.x()) * (y + static_cast<std::size_t>(dims_.y()) * z);
    if (start_[c] == start_[c + 1]) return;
    // A cell whose box is no closer than the best triangle so far holds no closer triangle part.
    const Vec3 lo = origin_ + cell_ * Vec3(x, y, z);
    const Vec3 gap = (lo - q).cwiseMax(q - lo - Vec3::Constant(cell_)).cwiseMax(0.0);
    if (gap.squaredNorm() >= best2) return;
    for (std::uint32_t i = start_[c]; i < start_[c + 1]; ++i) {
      const auto f = static_cast<Eigen::Index>(items_[i]);
      const double* b = &face_box_[static_cast<std::size_t>(f) * 6];
      double g2 = 0;
      for (int d = 0; d < 3; ++d) {
        const double g = std::max({b[d] - q[d], q[d] - b[3 + d], 0.0});
        g2 += g * g;
      }
      if (g2 >= best2) continue;
      const Vec3 p = closest_point_on_triangle(q, mesh_.V.row(mesh_.F(f, 0)), mesh_.V.row(mesh_.F(f, 1)),
                                               mesh_.V.row(mesh_.F(f, 2)));
      const double d2 = (p - q).squaredNorm();
      if (d2 < best2) {
        best2 = d2;
        best = std::sqrt(d2);
        best_p = p;
      }
    }
  };
  const int max_ring = dims_.maxCoeff();
  for (int ring = 0; ring <= max_ring; ++ring) {
    // Every triangle not yet seen lies in a cell at Chebyshev distance >= ring from qc, hence at
    // least (ring - 1) * cell_ from q (more if q is outside the grid).
    const double lower = std::max(0.0, (ring - 1) * cell_);
    if (ring > 0 && lower > best) break;
    for_each_ring_cell(qc, ring, dims_, visit);
  }
  if (closest) *closest = best_p;
  return best;
}

}  // namespace proheart
