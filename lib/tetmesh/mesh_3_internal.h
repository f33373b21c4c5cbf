#pragma once
// Internal to the two CGAL Mesh_3 translation units (tetrahedralize.cpp: polyhedral domain,
// tetrahedralize_labels.cpp: labelled-image domain): the steps they share once the domain is
// built. Include only after the CGAL headers of Mesh_3. Not a public API.

#include <CGAL/make_mesh_3.h>

#include <unordered_map>
#include <vector>

#include "core/error.h"
#include "core/types.h"
#include "core/log.h"
#include "tetmesh/manifold.h"
#include "tetmesh/tetrahedralize.h"

namespace proheart::detail {

/// make_mesh_3 on `domain` with the criteria, then perturbation and exudation as make_mesh_3
/// would run them but bounded by a sliver angle instead of a time, so that the result does not
/// depend on the machine's speed.
template <class C3t3, class Domain, class Criteria>
C3t3 mesh_3(const Domain& domain, const TetCriteria& criteria, double facet_size, double facet_distance,
            double cell_size) {
  using Facet_criteria = typename Criteria::Facet_criteria;
  using Cell_criteria = typename Criteria::Cell_criteria;
  const Criteria mesh_criteria(Facet_criteria(criteria.facet_angle_deg, facet_size, facet_distance),
                               Cell_criteria(criteria.cell_radius_edge_ratio, cell_size));
  C3t3 c3t3 = CGAL::make_mesh_3<C3t3>(domain, mesh_criteria, CGAL::parameters::no_perturb(),
                                      CGAL::parameters::no_exude());
  if (criteria.perturb)
    CGAL::perturb_mesh_3(c3t3, domain, CGAL::parameters::time_limit = 0,
                         CGAL::parameters::sliver_bound = criteria.perturb_sliver_bound_deg);
  if (criteria.exude) CGAL::exude_mesh_3(c3t3, CGAL::parameters::time_limit = 0,
                                         CGAL::parameters::sliver_bound = criteria.exude_sliver_bound_deg);
  return c3t3;
}

/// The complex's cells as a TetMesh (compacted, positively oriented), with each cell's
/// subdomain index in `subdomains` if not null. `what` names the input in the error raised when
/// Mesh_3 produced no cell.
template <class C3t3>
TetMesh extract_tets(const C3t3& c3t3, const char* what, std::vector<int>* subdomains = nullptr) {
  using Tr = typename C3t3::Triangulation;
  const Tr& tr = c3t3.triangulation();
  const auto point = tr.geom_traits().construct_point_3_object();
  std::unordered_map<typename Tr::Vertex_handle, int> index;
  std::vector<Vec3> pts;
  const auto n = static_cast<Eigen::Index>(c3t3.number_of_cells_in_complex());
  Tetrahedra tets(n, 4);
  std::vector<int> sub;
  sub.reserve(static_cast<std::size_t>(n));
  Eigen::Index t = 0;
  for (auto c = c3t3.cells_in_complex_begin(); c != c3t3.cells_in_complex_end(); ++c, ++t) {
    for (int i = 0; i < 4; ++i) {
      const auto v = c->vertex(i);
      auto [it, inserted] = index.try_emplace(v, static_cast<int>(pts.size()));
      if (inserted) {
        const auto& p = point(tr.point(v));
        pts.emplace_back(CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z()));
      }
      tets(t, i) = it->second;
    }
    sub.push_back(static_cast<int>(c3t3.subdomain_index(c)));
  }
  PROHEART_REQUIRE(t > 0, "", "criteria", "Mesh_3 produced no tetrahedron: sizes too large for the " << what << "?");
  Points P(static_cast<Eigen::Index>(pts.size()), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) P.row(static_cast<Eigen::Index>(i)) = pts[i].transpose();
  TetMesh mesh = compact_and_orient(P, tets);
  // A pinch of the domain (a cavity's tip, a wall a cell thick) can leave tets touching only
  // along an edge or at a vertex: the boundary and every surface cut from it are then not
  // manifold. The fewest tets go (lib/tetmesh/manifold.h).
  ManifoldRepair repair;
  const std::vector<Eigen::Index> keep = manifold_boundary_tets(mesh, &repair);
  if (static_cast<Eigen::Index>(keep.size()) < mesh.tet_count()) {
    PROHEART_INFO("tetrahedra: removed " << repair.removed_tets << " tet(s) at " << repair.edges
                                         << " non-manifold boundary edge(s) and " << repair.vertices
                                         << " vertex(es)");
    Tetrahedra kept(static_cast<Eigen::Index>(keep.size()), 4);
    std::vector<int> kept_sub;
    kept_sub.reserve(keep.size());
    for (std::size_t i = 0; i < keep.size(); ++i) {
      kept.row(static_cast<Eigen::Index>(i)) = mesh.tets.row(keep[i]);
      kept_sub.push_back(sub[static_cast<std::size_t>(keep[i])]);
    }
    mesh = compact_and_orient(mesh.points, kept);
    sub = std::move(kept_sub);
  }
  if (subdomains) *subdomains = std::move(sub);
  return mesh;
}

}  // namespace proheart::detail
