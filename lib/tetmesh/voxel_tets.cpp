#include "tetmesh/voxel_tets.h"

#include <array>
#include <limits>

namespace proheart {

TetMesh tet_mesh_from_voxels(const Mask3& mask, std::vector<std::size_t>* voxel_of_tet) {
  const int nx = mask.nx(), ny = mask.ny(), nz = mask.nz();
  // Node (a,b,c), 0 <= a <= nx, sits at index-space corner (a-0.5, b-0.5, c-0.5).
  const std::size_t mx = static_cast<std::size_t>(nx) + 1, my = static_cast<std::size_t>(ny) + 1;
  const std::size_t node_grid = mx * my * (static_cast<std::size_t>(nz) + 1);
  constexpr int unused = -1;
  std::vector<int> node_id(node_grid, unused);
  auto node_key = [&](int a, int b, int c) {
    return static_cast<std::size_t>(a) + mx * (static_cast<std::size_t>(b) + my * static_cast<std::size_t>(c));
  };

  // The six Kuhn tets of the unit cube: v0 -> v0+e_p -> v0+e_p+e_q -> v7 for each axis order.
  // Corners are numbered by bits (x = 1, y = 2, z = 4).
  static constexpr std::array<std::array<int, 3>, 6> orders = {
      {{1, 2, 4}, {1, 4, 2}, {2, 1, 4}, {2, 4, 1}, {4, 1, 2}, {4, 2, 1}}};

  std::vector<std::array<int, 4>> tets;
  std::vector<std::size_t> voxels;
  int node_count = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (mask(i, j, k) == 0) continue;
        std::array<int, 8> corner{};
        for (int b = 0; b < 8; ++b) {
          const std::size_t key = node_key(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
          if (node_id[key] == unused) node_id[key] = node_count++;
          corner[b] = node_id[key];
        }
        for (const auto& o : orders) {
          tets.push_back({corner[0], corner[o[0]], corner[o[0] | o[1]], corner[7]});
          voxels.push_back(mask.index(i, j, k));
        }
      }

  TetMesh mesh;
  mesh.points.resize(node_count, 3);
  for (int c = 0; c <= nz; ++c)
    for (int b = 0; b <= ny; ++b)
      for (int a = 0; a <= nx; ++a) {
        const int id = node_id[node_key(a, b, c)];
        if (id != unused) mesh.points.row(id) = mask.index_to_world(Vec3(a - 0.5, b - 0.5, c - 0.5)).transpose();
      }
  mesh.tets.resize(static_cast<Eigen::Index>(tets.size()), 4);
  for (std::size_t t = 0; t < tets.size(); ++t) {
    auto v = tets[t];
    const Vec3 p0 = mesh.points.row(v[0]), p1 = mesh.points.row(v[1]), p2 = mesh.points.row(v[2]),
               p3 = mesh.points.row(v[3]);
    if ((p1 - p0).cross(p2 - p0).dot(p3 - p0) < 0) std::swap(v[1], v[2]);
    mesh.tets.row(static_cast<Eigen::Index>(t)) << v[0], v[1], v[2], v[3];
  }
  if (voxel_of_tet) *voxel_of_tet = std::move(voxels);
  return mesh;
}

}  // namespace proheart
