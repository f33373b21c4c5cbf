#pragma once
// Visiting a uniform bucket grid ring by ring around a cell, for exact nearest-item searches
// (core/point_grid.h, surface/triangle_distance.h).

#include <algorithm>
#include <cstdlib>

#include "core/types.h"

namespace proheart {

/// Calls visit(x, y, z) for every cell of a grid of `dims` cells at Chebyshev distance exactly
/// `ring` from cell `c` (the shell of the (2 ring + 1)^3 cube, clipped to the grid): O(ring^2)
/// cells, each once.
template <class Visit>
void for_each_ring_cell(const Vec3i& c, int ring, const Vec3i& dims, Visit&& visit) {
  const int z0 = std::max(c.z() - ring, 0), z1 = std::min(c.z() + ring, dims.z() - 1);
  const int y0 = std::max(c.y() - ring, 0), y1 = std::min(c.y() + ring, dims.y() - 1);
  const int x0 = std::max(c.x() - ring, 0), x1 = std::min(c.x() + ring, dims.x() - 1);
  for (int z = z0; z <= z1; ++z)
    for (int y = y0; y <= y1; ++y) {
      if (std::abs(z - c.z()) == ring || std::abs(y - c.y()) == ring) {
        for (int x = x0; x <= x1; ++x) visit(x, y, z);
      } else {
        if (c.x() - ring >= 0) visit(c.x() - ring, y, z);
        if (ring > 0 && c.x() + ring < dims.x()) visit(c.x() + ring, y, z);
      }
    }
}

}  // namespace proheart
