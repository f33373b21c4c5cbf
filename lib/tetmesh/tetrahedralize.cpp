// CGAL Mesh_3 with a polyhedral domain: the one translation unit that instantiates it.

#include "tetmesh/tetrahedralize.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polyhedral_mesh_domain_3.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/make_mesh_3.h>

#include <array>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/log.h"
#include "tetmesh/mesh_3_internal.h"

namespace proheart {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<K::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;
using Base_domain = CGAL::Polyhedral_mesh_domain_3<Mesh, K>;

// The polyhedral domain with initial points on every connected component of the surface (the
// base class shoots rays from the bbox centre and can miss inner or small components).
class Domain : public Base_domain {
 public:
  Domain(const Mesh& m, std::vector<K::Segment_3> seeds, CGAL::Random* rng)
      : Base_domain(m, rng), seeds_(std::move(seeds)) {}

  struct Construct_initial_points {
    const Domain& d;
    template <class OutputIterator>
    OutputIterator operator()(OutputIterator pts, const int = 0) const {
      const auto intersect = d.construct_intersection_object();
      for (const auto& s : d.seeds_) {
        const auto x = intersect(s);
        if (std::get<2>(x) != 0) *pts++ = std::make_pair(std::get<0>(x), std::get<1>(x));
      }
      return pts;
    }
  };
  Construct_initial_points construct_initial_points_object() const { return {*this}; }

 private:
  std::vector<K::Segment_3> seeds_;
};

using Tr = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr>;
using Criteria = CGAL::Mesh_criteria_3<Tr>;

Mesh to_checked_mesh(const TriMesh& s) {
  PROHEART_REQUIRE(s.face_count() > 0, "", "surface", "the surface has no faces");
  std::vector<K::Point_3> pts;
  for (Eigen::Index i = 0; i < s.vertex_count(); ++i) {
    PROHEART_REQUIRE(s.V.row(i).allFinite(), "", "surface", "vertex " << i << " is not finite");
    pts.emplace_back(s.V(i, 0), s.V(i, 1), s.V(i, 2));
  }
  std::vector<std::array<std::size_t, 3>> polys(static_cast<std::size_t>(s.face_count()));
  for (Eigen::Index f = 0; f < s.face_count(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int v = s.F(f, c);
      PROHEART_REQUIRE(v >= 0 && v < s.vertex_count(), "", "surface",
                       "face " << f << " indexes vertex " << v << " of " << s.vertex_count());
      polys[static_cast<std::size_t>(f)][c] = static_cast<std::size_t>(v);
    }
  PROHEART_REQUIRE(PMP::is_polygon_soup_a_polygon_mesh(polys), "", "surface",
                   "not a consistently oriented 2-manifold (an edge with more than two faces, a "
                   "non-manifold vertex, a repeated or degenerate face, or inconsistent orientation)");
  Mesh m;
  PMP::polygon_soup_to_polygon_mesh(pts, polys, m);
  PROHEART_REQUIRE(CGAL::is_closed(m), "", "surface",
                   "not closed (it has boundary edges): the volume to mesh must be bounded by closed surfaces");
  PROHEART_REQUIRE(!PMP::does_self_intersect(m), "", "surface",
                   "the surface intersects itself: the inside of the domain is undefined");
  return m;
}

// A few short segments crossing each connected component through face centroids.
std::vector<K::Segment_3> seed_segments(Mesh& m) {
  auto fccmap = m.add_property_map<Mesh::Face_index, std::size_t>("f:cc").first;
  const std::size_t ncc = PMP::connected_components(m, fccmap);
  std::vector<std::vector<Mesh::Face_index>> faces(ncc);
  for (auto f : m.faces()) faces[fccmap[f]].push_back(f);
  std::vector<K::Segment_3> seeds;
  constexpr std::size_t per_component = 12;
  for (const auto& fs : faces) {
    const std::size_t step = std::max<std::size_t>(1, fs.size() / per_component);
    for (std::size_t i = 0; i < fs.size(); i += step) {
      std::array<K::Point_3, 3> p;
      int c = 0;
      for (auto v : CGAL::vertices_around_face(m.halfedge(fs[i]), m)) p[c++] = m.point(v);
      const K::Point_3 g = CGAL::centroid(p[0], p[1], p[2]);
      const K::Vector_3 n = CGAL::cross_product(p[1] - p[0], p[2] - p[0]);
      const double len = std::sqrt(n.squared_length());
      if (len <= 0) continue;
      const double h = 0.1 * std::sqrt(CGAL::squared_distance(p[0], p[1]));
      seeds.emplace_back(g - n * (h / len), g + n * (h / len));
    }
  }
  return seeds;
}

double mean_edge(const TriMesh& s) {
  double sum = 0;
  for (Eigen::Index f = 0; f < s.face_count(); ++f)
    for (int c = 0; c < 3; ++c) sum += (s.V.row(s.F(f, c)) - s.V.row(s.F(f, (c + 1) % 3))).norm();
  return sum / (3.0 * static_cast<double>(s.face_count()));
}

}  // namespace

void check_criteria(const TetCriteria& c) {
  PROHEART_REQUIRE(std::isfinite(c.facet_angle_deg) && c.facet_angle_deg > 0 && c.facet_angle_deg <= 30,
                   "", "facet_angle_deg",
                   "must be in (0, 30] degrees (Mesh_3 guarantees termination only up to 30), got "
                       << c.facet_angle_deg);
  PROHEART_REQUIRE(std::isfinite(c.cell_radius_edge_ratio) && c.cell_radius_edge_ratio >= 2, "",
                   "cell_radius_edge_ratio",
                   "must be >= 2 (Mesh_3 guarantees termination only from 2), got " << c.cell_radius_edge_ratio);
  PROHEART_REQUIRE(std::isfinite(c.facet_size_mm) && c.facet_size_mm >= 0, "", "facet_size_mm",
                   "must be > 0 mm (or 0 for automatic), got " << c.facet_size_mm);
  PROHEART_REQUIRE(std::isfinite(c.facet_distance_mm) && c.facet_distance_mm >= 0, "", "facet_distance_mm",
                   "must be > 0 mm (or 0 for automatic), got " << c.facet_distance_mm);
  PROHEART_REQUIRE(std::isfinite(c.cell_size_mm) && c.cell_size_mm >= 0, "", "cell_size_mm",
                   "must be > 0 mm (or 0 for automatic), got " << c.cell_size_mm);
  for (const auto& [bound, field] : {std::pair{c.perturb_sliver_bound_deg, "perturb_sliver_bound_deg"},
                                     std::pair{c.exude_sliver_bound_deg, "exude_sliver_bound_deg"}})
    PROHEART_REQUIRE(std::isfinite(bound) && bound >= 0 && bound <= 90, "", field,
                     "must be in [0, 90] degrees, got " << bound);
}

TetMesh compact_and_orient(const Points& points, const Tetrahedra& tets) {
  std::vector<int> index(static_cast<std::size_t>(points.rows()), -1);
  TetMesh out;
  out.tets.resize(tets.rows(), 4);
  int n = 0;
  for (Eigen::Index t = 0; t < tets.rows(); ++t)
    for (int c = 0; c < 4; ++c) {
      const int v = tets(t, c);
      PROHEART_ASSERT(v >= 0 && v < points.rows(), "tet " << t << " indexes point " << v);
      if (index[static_cast<std::size_t>(v)] < 0) index[static_cast<std::size_t>(v)] = n++;
      out.tets(t, c) = index[static_cast<std::size_t>(v)];
    }
  out.points.resize(n, 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    if (index[static_cast<std::size_t>(i)] >= 0) out.points.row(index[static_cast<std::size_t>(i)]) = points.row(i);
  for (Eigen::Index t = 0; t < out.tets.rows(); ++t) {
    const Vec3 p0 = out.points.row(out.tets(t, 0)), p1 = out.points.row(out.tets(t, 1)),
               p2 = out.points.row(out.tets(t, 2)), p3 = out.points.row(out.tets(t, 3));
    const double det = (p1 - p0).dot((p2 - p0).cross(p3 - p0));
    double longest = 0;
    const Vec3 q[4] = {p0, p1, p2, p3};
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) longest = std::max(longest, (q[i] - q[j]).norm());
    PROHEART_ASSERT(std::abs(det) > 1e-12 * longest * longest * longest,
                    "flat tet " << t << " (6 volume " << det << " mm^3)");
    if (det < 0) std::swap(out.tets(t, 2), out.tets(t, 3));
  }
  return out;
}

TetMesh tetrahedralize_surface(const TriMesh& closed_surface, const TetCriteria& criteria) {
  check_criteria(criteria);
  Mesh m = to_checked_mesh(closed_surface);
  const double h = mean_edge(closed_surface);
  const double facet_size = criteria.facet_size_mm > 0 ? criteria.facet_size_mm : h;
  const double facet_distance = criteria.facet_distance_mm > 0 ? criteria.facet_distance_mm : 0.1 * h;
  const double cell_size = criteria.cell_size_mm > 0 ? criteria.cell_size_mm : h;
  PROHEART_DEBUG("tetrahedralize_surface: facet angle " << criteria.facet_angle_deg << " deg, size " << facet_size
                 << " mm, distance " << facet_distance << " mm; cell ratio " << criteria.cell_radius_edge_ratio
                 << ", size " << cell_size << " mm");

  CGAL::get_default_random() = CGAL::Random(static_cast<unsigned>(criteria.seed));
  CGAL::Random rng(static_cast<unsigned>(criteria.seed));
  const Domain domain(m, seed_segments(m), &rng);
  const C3t3 c3t3 = detail::mesh_3<C3t3, Domain, Criteria>(domain, criteria, facet_size, facet_distance, cell_size);
  return detail::extract_tets(c3t3, "surface");
}

}  // namespace proheart
