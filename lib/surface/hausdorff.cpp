// Sampled symmetric surface distance with CGAL's AABB tree over the triangles of each surface.

#include "surface/hausdorff.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/parallel_for.h"

namespace proheart {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Triangle = K::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

std::vector<Triangle> triangles(const TriMesh& m) {
  std::vector<Triangle> t;
  t.reserve(static_cast<std::size_t>(m.face_count()));
  for (Eigen::Index f = 0; f < m.face_count(); ++f) {
    K::Point_3 p[3];
    for (int c = 0; c < 3; ++c) {
      const auto v = m.V.row(m.F(f, c));
      p[c] = K::Point_3(v(0), v(1), v(2));
    }
    if (!K::Collinear_3()(p[0], p[1], p[2])) t.emplace_back(p[0], p[1], p[2]);
  }
  return t;
}

double mean_edge(const TriMesh& m) {
  double s = 0;
  for (Eigen::Index f = 0; f < m.face_count(); ++f)
    for (int c = 0; c < 3; ++c) s += (m.V.row(m.F(f, c)) - m.V.row(m.F(f, (c + 1) % 3))).norm();
  return s / (3.0 * static_cast<double>(std::max<Eigen::Index>(1, m.face_count())));
}

// Max and area-weighted mean distance from samples of `from` to the surface in `tree` (built).
// A face's corner samples are its vertices, shared with its neighbours: each vertex is measured
// once (on a marching-cubes surface that is most of the samples). Vertices, then faces, are
// measured on the machine's cores (parallel_for), each into its own slot; the sums run in face
// order afterwards, so the result does not depend on the threads.
void one_sided(const TriMesh& from, const Tree& tree, double spacing, double& max_d, double& mean_d) {
  const auto distance = [&tree](const Vec3& p) { return std::sqrt(tree.squared_distance(K::Point_3(p.x(), p.y(), p.z()))); };
  std::vector<char> used(static_cast<std::size_t>(from.vertex_count()), 0);
  for (Eigen::Index f = 0; f < from.face_count(); ++f)
    for (int c = 0; c < 3; ++c) used[static_cast<std::size_t>(from.F(f, c))] = 1;
  std::vector<double> at_vertex(used.size(), 0.0);
  parallel_for(from.vertex_count(), [&](Eigen::Index v) {
    if (used[static_cast<std::size_t>(v)]) at_vertex[static_cast<std::size_t>(v)] = distance(from.V.row(v).transpose());
  });
  struct Face {
    double max = 0, mean = 0, area = 0;
  };
  std::vector<Face> faces(static_cast<std::size_t>(from.face_count()));
  parallel_for(from.face_count(), [&](Eigen::Index f) {
    const Vec3 a = from.V.row(from.F(f, 0)).transpose();
    const Vec3 b = from.V.row(from.F(f, 1)).transpose();
    const Vec3 c = from.V.row(from.F(f, 2)).transpose();
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int n = std::max(1, static_cast<int>(std::ceil(longest / spacing)));
    Face& out = faces[static_cast<std::size_t>(f)];
    out.area = 0.5 * (b - a).cross(c - a).norm();
    double fsum = 0;
    int count = 0;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        const int corner = i == 0 && j == 0 ? 0 : (i == n ? 1 : (j == n ? 2 : -1));
        const double d = corner >= 0 ? at_vertex[static_cast<std::size_t>(from.F(f, corner))]
                                     : distance(a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n));
        out.max = std::max(out.max, d);
        fsum += d;
        ++count;
      }
    out.mean = fsum / count;
  });
  max_d = 0;
  double sum = 0, area = 0;
  for (const Face& f : faces) {
    max_d = std::max(max_d, f.max);
    sum += f.area * f.mean;
    area += f.area;
  }
  mean_d = area > 0 ? sum / area : 0;
}

}  // namespace

SurfaceDistance surface_distance(const TriMesh& a, const TriMesh& b, double sample_spacing_mm) {
  PROHEART_REQUIRE(a.face_count() > 0 && b.face_count() > 0, "", "surface",
                   "distance between surfaces needs faces on both, got " << a.face_count()
                                                                         << " and " << b.face_count());
  PROHEART_REQUIRE(sample_spacing_mm >= 0, "", "sample_spacing_mm", "must be >= 0");
  double spacing = sample_spacing_mm;
  if (spacing == 0) spacing = std::min(mean_edge(a), mean_edge(b));
  PROHEART_REQUIRE(spacing > 0, "", "surface", "surfaces have zero-length edges only");

  const auto ta = triangles(a), tb = triangles(b);
  PROHEART_REQUIRE(!ta.empty() && !tb.empty(), "", "surface", "all faces are degenerate");
  Tree tree_a(ta.begin(), ta.end()), tree_b(tb.begin(), tb.end());
  // Built before the threads query them (CGAL builds a tree lazily on its first query).
  tree_a.build();
  tree_b.build();
  tree_a.accelerate_distance_queries();
  tree_b.accelerate_distance_queries();

  SurfaceDistance r;
  one_sided(a, tree_b, spacing, r.max_a_to_b_mm, r.mean_a_to_b_mm);
  one_sided(b, tree_a, spacing, r.max_b_to_a_mm, r.mean_b_to_a_mm);
  r.hausdorff_mm = std::max(r.max_a_to_b_mm, r.max_b_to_a_mm);
  r.mean_mm = 0.5 * (r.mean_a_to_b_mm + r.mean_b_to_a_mm);
  return r;
}

}  // namespace proheart
