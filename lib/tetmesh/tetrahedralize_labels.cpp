// CGAL Mesh_3 with a labelled-image domain: the one translation unit that instantiates it.
//
// The domain is a labelling function in world coordinates (nearest voxel through the image's
// inverse affine), so any image orientation is meshed in the image's world frame directly.

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/make_mesh_3.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <vector>

#include "core/error.h"
#include "core/log.h"
#include "tetmesh/mesh_3_internal.h"
#include "tetmesh/tetrahedralize.h"

namespace proheart {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Domain = CGAL::Labeled_mesh_domain_3<K>;
using Tr = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr>;
using Criteria = CGAL::Mesh_criteria_3<Tr>;

}  // namespace

TetMesh tetrahedralize_labels(const Labels3& labels, const std::vector<int>& keep_labels,
                              const TetCriteria& criteria, std::vector<int>* cell_labels) {
  check_criteria(criteria);
  PROHEART_REQUIRE(!labels.empty(), "", "labels", "the label image is empty");
  // Labels kept: as given, or every nonzero label present.
  std::vector<char> keep;  // indexed by label - min_label
  const auto [lo_it, hi_it] = std::minmax_element(labels.voxels().begin(), labels.voxels().end());
  const int lo = *lo_it, hi = *hi_it;
  keep.assign(static_cast<std::size_t>(hi - lo + 1), 0);
  std::size_t kept_voxels = 0;
  for (int l : keep_labels) {
    PROHEART_REQUIRE(l != 0, "", "labels", "label 0 is the background and cannot be meshed");
    if (l >= lo && l <= hi) keep[static_cast<std::size_t>(l - lo)] = 1;
  }
  for (auto v : labels.voxels()) {
    if (keep_labels.empty() && v != 0) keep[static_cast<std::size_t>(v - lo)] = 1;
    kept_voxels += v != 0 && keep[static_cast<std::size_t>(v - lo)];
  }
  PROHEART_REQUIRE(kept_voxels > 0, "", "labels", "no voxel carries a label to mesh");

  const Vec3 spacing = labels.spacing();
  const double voxel = spacing.maxCoeff();
  const double facet_size = criteria.facet_size_mm > 0 ? criteria.facet_size_mm : 2 * voxel;
  const double facet_distance = criteria.facet_distance_mm > 0 ? criteria.facet_distance_mm : 0.5 * voxel;
  const double cell_size = criteria.cell_size_mm > 0 ? criteria.cell_size_mm : 2 * voxel;

  const Mat3 A = labels.affine().block<3, 3>(0, 0);
  const Mat3 Ainv = A.inverse();
  const Vec3 origin = labels.affine().block<3, 1>(0, 3);
  const Vec3i dims = labels.dims();
  auto label_at = [&labels, &keep, Ainv, origin, dims, lo](const K::Point_3& p) -> int {
    const Vec3 ijk = Ainv * (Vec3(p.x(), p.y(), p.z()) - origin);
    const int i = static_cast<int>(std::lround(ijk.x())), j = static_cast<int>(std::lround(ijk.y())),
              k = static_cast<int>(std::lround(ijk.z()));
    if (i < 0 || j < 0 || k < 0 || i >= dims.x() || j >= dims.y() || k >= dims.z()) return 0;
    const int l = labels(i, j, k);
    return keep[static_cast<std::size_t>(l - lo)] ? l : 0;
  };
  // World box of the voxel grid grown by one voxel, so objects touching the border are closed.
  BBox3 box;
  for (int c = 0; c < 8; ++c) {
    const Vec3 corner((c & 1) ? dims.x() : -1.0, (c & 2) ? dims.y() : -1.0, (c & 4) ? dims.z() : -1.0);
    box.add(A * corner + origin);
  }
  CGAL::get_default_random() = CGAL::Random(static_cast<unsigned>(criteria.seed));
  CGAL::Random rng(static_cast<unsigned>(criteria.seed));
  const Domain domain(std::function<int(const K::Point_3&)>(label_at),
                      K::Iso_cuboid_3(box.lo.x(), box.lo.y(), box.lo.z(), box.hi.x(), box.hi.y(), box.hi.z()),
                      1e-6, CGAL::Null_subdomain_index(), &rng);
  const C3t3 c3t3 = detail::mesh_3<C3t3, Domain, Criteria>(domain, criteria, facet_size, facet_distance, cell_size);
  return detail::extract_tets(c3t3, "labels", cell_labels);
}

}  // namespace proheart
