#pragma once
// Shared by the AHA tests: analytic volumes of spheroid slabs, and a mesh's volume per segment.

#include <algorithm>
#include <vector>

#include "tetmesh/tet_mesh.h"

namespace proheart::test {

/// Volume (mm^3) of the solid spheroid with semi-axes (a, a, c) between the planes z1 < z2
/// (clamped to [-c, c]).
inline double ellipsoid_slab(double a, double c, double z1, double z2) {
  z1 = std::max(z1, -c), z2 = std::min(z2, c);
  if (z2 <= z1) return 0;
  const auto F = [&](double z) { return z - z * z * z / (3 * c * c); };
  return kPi * a * a * (F(z2) - F(z1));
}

/// Volume (mm^3) of the tets of each segment 0..17.
inline std::vector<double> segment_volumes(const TetMesh& mesh, const std::vector<int>& seg) {
  std::vector<double> vol(18, 0);
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    const Vec3 p0 = mesh.points.row(mesh.tets(t, 0)), p1 = mesh.points.row(mesh.tets(t, 1)),
               p2 = mesh.points.row(mesh.tets(t, 2)), p3 = mesh.points.row(mesh.tets(t, 3));
    vol[static_cast<std::size_t>(seg[static_cast<std::size_t>(t)])] += (p1 - p0).cross(p2 - p0).dot(p3 - p0) / 6;
  }
  return vol;
}

}  // namespace proheart::test
