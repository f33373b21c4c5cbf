// Edge-collapse decimation with CGAL Surface_mesh_simplification (the only TU of lib/surface
// that instantiates it).

#include "surface/decimate.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_filter.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/GarlandHeckbert_plane_policies.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>
#include <CGAL/boost/graph/helpers.h>

#include <array>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/log.h"
#include "surface/hausdorff.h"

namespace proheart {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<K::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;
namespace SMS = CGAL::Surface_mesh_simplification;

// Soup of the TriMesh; throws InputError unless it is a closed, manifold, oriented mesh.
Mesh to_mesh(const TriMesh& s, const char* what) {
  PROHEART_REQUIRE(s.face_count() > 0, "", "surface", what << " has no faces");
  std::vector<K::Point_3> pts;
  pts.reserve(static_cast<std::size_t>(s.vertex_count()));
  for (Eigen::Index i = 0; i < s.vertex_count(); ++i) {
    PROHEART_REQUIRE(s.V.row(i).allFinite(), "", "surface", what << " vertex " << i << " is not finite");
    pts.emplace_back(s.V(i, 0), s.V(i, 1), s.V(i, 2));
  }
  std::vector<std::array<std::size_t, 3>> polys(static_cast<std::size_t>(s.face_count()));
  for (Eigen::Index f = 0; f < s.face_count(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int v = s.F(f, c);
      PROHEART_REQUIRE(v >= 0 && v < s.vertex_count(), "", "surface",
                       what << " face " << f << " indexes vertex " << v << " of " << s.vertex_count());
      polys[static_cast<std::size_t>(f)][c] = static_cast<std::size_t>(v);
    }
  PROHEART_REQUIRE(PMP::is_polygon_soup_a_polygon_mesh(polys), "", "surface",
                   what << " is not a consistently oriented 2-manifold (an edge with more than two "
                           "faces, a non-manifold vertex, a repeated or degenerate face, or "
                           "inconsistent face orientation)");
  Mesh m;
  PMP::polygon_soup_to_polygon_mesh(pts, polys, m);
  PROHEART_REQUIRE(CGAL::is_closed(m), "", "surface",
                   what << " is not closed (it has boundary edges); a closed surface is expected");
  return m;
}

TriMesh to_trimesh(const Mesh& m) {
  TriMesh t;
  std::vector<int> index(m.number_of_vertices() + m.number_of_removed_vertices(), -1);
  int n = 0;
  for (auto v : m.vertices()) index[v.idx()] = n++;
  t.V.resize(n, 3);
  for (auto v : m.vertices()) {
    const auto& p = m.point(v);
    t.V.row(index[v.idx()]) << p.x(), p.y(), p.z();
  }
  t.F.resize(static_cast<Eigen::Index>(m.number_of_faces()), 3);
  Eigen::Index f = 0;
  for (auto fd : m.faces()) {
    int c = 0;
    for (auto v : CGAL::vertices_around_face(m.halfedge(fd), m)) t.F(f, c++) = index[v.idx()];
    ++f;
  }
  return t;
}

double area(const TriMesh& s) {
  double a = 0;
  for (Eigen::Index f = 0; f < s.face_count(); ++f) {
    const Vec3 p0 = s.V.row(s.F(f, 0)), p1 = s.V.row(s.F(f, 1)), p2 = s.V.row(s.F(f, 2));
    a += 0.5 * (p1 - p0).cross(p2 - p0).norm();
  }
  return a;
}

}  // namespace

DecimateResult decimate(const TriMesh& surface, const DecimateParams& p) {
  PROHEART_REQUIRE(p.target_faces >= 0, "", "target_faces", "must be >= 0, got " << p.target_faces);
  PROHEART_REQUIRE(p.target_edge_mm >= 0 && std::isfinite(p.target_edge_mm), "", "target_edge_mm",
                   "must be >= 0 (mm), got " << p.target_edge_mm);
  PROHEART_REQUIRE(!(p.target_faces > 0 && p.target_edge_mm > 0), "", "target_faces",
                   "give either a target face count or a target edge length, not both");
  const Mesh input = to_mesh(surface, "input surface");
  long target = p.target_faces;
  if (p.target_edge_mm > 0)
    target = std::lround(area(surface) / (std::sqrt(3.0) / 4.0 * p.target_edge_mm * p.target_edge_mm));
  const long faces = static_cast<long>(input.number_of_faces());
  if (target <= 0 || target >= faces) {
    if (target > faces) PROHEART_INFO("decimate: target " << target << " faces >= input " << faces << ", surface unchanged");
    return DecimateResult{surface, 0.0, 0.0};
  }
  // Edge collapse keeps the topology but can make thin walls pass through each other. Then
  // the collapse is redone from the input to a target 1.5 times larger, up to four times.
  Mesh m;
  for (int attempt = 0;; ++attempt) {
    m = input;
    // A closed triangle surface has E = 3F/2; stop once E < 3F_target/2 + 1, i.e. F <= target.
    SMS::Count_stop_predicate<Mesh> stop(static_cast<std::size_t>(3 * target / 2 + 1));
    SMS::Bounded_normal_change_filter<> filter;
    if (p.garland_heckbert) {
      SMS::GarlandHeckbert_plane_policies<Mesh, K> gh(m);
      SMS::edge_collapse(m, stop,
                         CGAL::parameters::get_cost(gh.get_cost()).get_placement(gh.get_placement()).filter(filter));
    } else {
      SMS::edge_collapse(m, stop,
                         CGAL::parameters::get_cost(SMS::LindstromTurk_cost<Mesh>())
                             .get_placement(SMS::LindstromTurk_placement<Mesh>())
                             .filter(filter));
    }
    m.collect_garbage();
    if (!PMP::does_self_intersect(m)) break;
    if (attempt == 0 && PMP::does_self_intersect(input)) {
      PROHEART_WARN("decimate: the input surface intersects itself; so does the decimated one");
      break;
    }
    PROHEART_REQUIRE(attempt < 4, "", "target_faces",
                     "decimating to " << target << " faces still makes the surface intersect itself; "
                                         "ask for more faces (or none: no decimation)");
    const long next = std::min(faces, target * 3 / 2);
    PROHEART_WARN("decimate: " << target << " faces make the surface intersect itself (thin walls); retrying with "
                               << next << " faces");
    target = next;
  }

  DecimateResult r;
  r.mesh = to_trimesh(m);
  try {
    to_mesh(r.mesh, "decimated surface");  // the invariant: still closed and manifold
  } catch (const InputError& e) {
    PROHEART_ASSERT(false, "decimation broke the surface: " << e.what());
  }
  const SurfaceDistance d = surface_distance(r.mesh, surface);
  r.hausdorff_mm = d.hausdorff_mm;
  r.mean_distance_mm = d.mean_mm;
  PROHEART_DEBUG("decimate: " << faces << " -> " << r.mesh.face_count() << " faces, Hausdorff "
                              << r.hausdorff_mm << " mm, mean " << r.mean_distance_mm << " mm");
  return r;
}

}  // namespace proheart
