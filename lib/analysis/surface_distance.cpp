#include "analysis/surface_distance.h"

#include <limits>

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

}  // namespace proheart
