#include "tetmesh/structured.h"

#include <array>
#include <cmath>

#include "core/error.h"

namespace proheart {

TetMesh structured_box(const StructuredBoxParams& p) {
  PROHEART_REQUIRE((p.cells.array() >= 1).all(), "structured_box", "cells",
                   "every cell count must be >= 1, got " << p.cells.transpose());
  PROHEART_REQUIRE((p.spacing.array() > 0).all() && p.spacing.allFinite(), "structured_box",
                   "spacing", "every spacing must be finite and > 0 mm, got " << p.spacing.transpose());
  const int nx = p.cells.x(), ny = p.cells.y(), nz = p.cells.z();
  TetMesh m;
  m.points.resize(static_cast<Eigen::Index>(nx + 1) * (ny + 1) * (nz + 1), 3);
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        m.points.row(structured_index(p.cells, i, j, k)) =
            (p.origin + Vec3(i * p.spacing.x(), j * p.spacing.y(), k * p.spacing.z())).transpose();

  // The 6 paths from corner (0,0,0) to (1,1,1) along the axes, one tet each.
  static constexpr std::array<std::array<int, 3>, 6> perms{
      {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  static constexpr std::array<bool, 6> odd{false, true, true, false, false, true};
  m.tets.resize(static_cast<Eigen::Index>(6) * nx * ny * nz, 4);
  Eigen::Index t = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (int q = 0; q < 6; ++q) {
          std::array<int, 3> c{i, j, k};
          std::array<int, 4> v{};
          v[0] = static_cast<int>(structured_index(p.cells, c[0], c[1], c[2]));
          for (int s = 0; s < 3; ++s) {
            ++c[perms[q][s]];
            v[s + 1] = static_cast<int>(structured_index(p.cells, c[0], c[1], c[2]));
          }
          // The path tet has det = sign(perm) * hx*hy*hz: swap two vertices for odd perms.
          if (odd[q]) std::swap(v[1], v[2]);
          m.tets.row(t++) << v[0], v[1], v[2], v[3];
        }
  return m;
}

TetMesh structured_box(const Vec3& origin, const Vec3& size, double h) {
  PROHEART_REQUIRE(std::isfinite(h) && h > 0, "structured_box", "h", "must be > 0 mm, got " << h);
  PROHEART_REQUIRE((size.array() > 0).all() && size.allFinite(), "structured_box", "size",
                   "must be > 0 mm on every axis, got " << size.transpose());
  StructuredBoxParams p;
  p.origin = origin;
  for (int a = 0; a < 3; ++a) {
    p.cells[a] = std::max(1, static_cast<int>(std::lround(size[a] / h)));
    p.spacing[a] = size[a] / p.cells[a];
  }
  return structured_box(p);
}

}  // namespace proheart
