#pragma once
// A synthetic LV/RV model for the EP tests: a thick cylinder standing in for the LV wall
// (r in [r_in, r_in + wall] mm, z in [0, height] mm, seam welded so the ring conducts all
// round), "lv_endo" = its inner face closed by a flat cap at the apex end z = 0 (so its only
// open rim is the base, as in a real heart), "rv_endo" = the outer face where |theta| < 60 deg
// (the RV side is +x), "base" = the top ring z = height. RAS: anterior is +y.

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "tetmesh/structured.h"

namespace proheart::test {

struct SyntheticVentricles {
  TetMesh mesh;
  std::map<std::string, Triangles> surfaces;
  Vec3i cells;
  double r_in = 0, wall = 0, height = 0;
  /// Node of structured cell corner (i, j, k) after welding (j wraps around).
  std::vector<int> node;  ///< structured index -> welded index
  int index(int i, int j, int k) const {
    return node[static_cast<std::size_t>(structured_index(cells, i, j % cells.y(), k))];
  }
};

inline SyntheticVentricles synthetic_ventricles(int radial_cells, int angular_cells, int axial_cells,
                                                double r_in = 20, double wall = 10, double height = 60) {
  SyntheticVentricles v;
  v.cells = Vec3i(radial_cells, angular_cells, axial_cells);
  v.r_in = r_in;
  v.wall = wall;
  v.height = height;
  StructuredBoxParams bp;
  bp.cells = v.cells;
  bp.spacing = Vec3(wall / radial_cells, 2 * M_PI / angular_cells, height / axial_cells);
  bp.origin = Vec3(r_in, -M_PI, 0);
  const TetMesh box = structured_box(bp);
  // Weld theta = +pi onto theta = -pi: drop the j = angular_cells nodes.
  v.node.assign(static_cast<std::size_t>(box.point_count()), -1);
  std::vector<Eigen::Index> keep;
  for (int k = 0; k <= axial_cells; ++k)
    for (int j = 0; j < angular_cells; ++j)
      for (int i = 0; i <= radial_cells; ++i) {
        const auto s = structured_index(v.cells, i, j, k);
        v.node[static_cast<std::size_t>(s)] = static_cast<int>(keep.size());
        keep.push_back(s);
      }
  for (int k = 0; k <= axial_cells; ++k)
    for (int i = 0; i <= radial_cells; ++i)
      v.node[static_cast<std::size_t>(structured_index(v.cells, i, angular_cells, k))] =
          v.node[static_cast<std::size_t>(structured_index(v.cells, i, 0, k))];
  v.mesh.points.resize(static_cast<Eigen::Index>(keep.size()), 3);
  for (std::size_t q = 0; q < keep.size(); ++q) {
    const double r = box.points(keep[q], 0), th = box.points(keep[q], 1), z = box.points(keep[q], 2);
    v.mesh.points.row(static_cast<Eigen::Index>(q)) << r * std::cos(th), r * std::sin(th), z;
  }
  v.mesh.tets.resize(box.tet_count(), 4);
  for (Eigen::Index t = 0; t < box.tet_count(); ++t)
    for (int a = 0; a < 4; ++a) v.mesh.tets(t, a) = v.node[static_cast<std::size_t>(box.tets(t, a))];
  auto tris = [](const std::vector<Eigen::Vector3i>& f) {
    Triangles T(static_cast<Eigen::Index>(f.size()), 3);
    for (std::size_t q = 0; q < f.size(); ++q) T.row(static_cast<Eigen::Index>(q)) = f[q].transpose();
    return T;
  };
  std::vector<Eigen::Vector3i> lv, rv, base;
  for (int k = 0; k < axial_cells; ++k)
    for (int j = 0; j < angular_cells; ++j) {
      const double th = -M_PI + (j + 0.5) * bp.spacing.y();
      for (int i : {0, radial_cells}) {
        if (i == radial_cells && std::abs(th) >= M_PI / 3) continue;
        const int a = v.index(i, j, k), b = v.index(i, j + 1, k), c = v.index(i, j + 1, k + 1), d = v.index(i, j, k + 1);
        auto& f = i == 0 ? lv : rv;
        f.emplace_back(a, b, c);
        f.emplace_back(a, c, d);
      }
    }
  for (int j = 1; j + 1 < angular_cells; ++j) lv.emplace_back(v.index(0, 0, 0), v.index(0, j + 1, 0), v.index(0, j, 0));
  for (int j = 0; j < angular_cells; ++j)
    for (int i = 0; i < radial_cells; ++i) {
      const int a = v.index(i, j, axial_cells), b = v.index(i + 1, j, axial_cells),
                c = v.index(i + 1, j + 1, axial_cells), d = v.index(i, j + 1, axial_cells);
      base.emplace_back(a, b, c);
      base.emplace_back(a, c, d);
    }
  v.surfaces["lv_endo"] = tris(lv);
  v.surfaces["rv_endo"] = tris(rv);
  v.surfaces["base"] = tris(base);
  return v;
}

}  // namespace proheart::test
