#include "anatomy/aha.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/point_grid.h"

namespace proheart {
namespace {

Points rows_of(const Points& P, const std::vector<int>& idx) {
  Points Q(static_cast<Eigen::Index>(idx.size()), 3);
  for (std::size_t i = 0; i < idx.size(); ++i) Q.row(static_cast<Eigen::Index>(i)) = P.row(idx[i]);
  return Q;
}

std::vector<int> vertices_of(const SurfaceMap& s, std::initializer_list<const char*> names) {
  std::vector<int> v;
  for (const char* name : names) {
    const auto it = s.find(name);
    if (it != s.end()) v.insert(v.end(), it->second.data(), it->second.data() + it->second.size());
  }
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

}  // namespace

int aha_segment_of(double xi, double theta, double inferior_deg) {
  if (xi >= 1.0) return 17;
  theta = std::fmod(std::fmod(theta, 360.0) + 360.0, 360.0);
  if (xi < 2.0 / 3.0) {
    const int base = xi < 1.0 / 3.0 ? 0 : 6;
    int sector;  // 0 anterior, 1 anteroseptal, 2 inferoseptal, 3 inferior, 4 inferolateral, 5 anterolateral
    if (theta < inferior_deg) {
      sector = theta < 0.5 * inferior_deg ? 1 : 2;
    } else {
      const int q = std::min(3, static_cast<int>((theta - inferior_deg) / ((360.0 - inferior_deg) / 4.0)));
      sector = (3 + q) % 6;  // 3 inferior, 4 inferolateral, 5 anterolateral, 0 anterior
    }
    return base + sector + 1;
  }
  // Apical: four 90-degree sectors, the septal one centred on the septum.
  const double rel = std::fmod(theta - (0.5 * inferior_deg - 45.0) + 720.0, 360.0);
  static constexpr int apical[4] = {14, 15, 16, 13};  // septal, inferior, lateral, anterior
  return apical[std::min(3, static_cast<int>(rel / 90.0))];
}

std::vector<int> aha_segments(const TetMesh& mesh, const SurfaceMap& surfaces, const LvAxes& axes,
                              const AhaParams& params) {
  PROHEART_REQUIRE(axes.endo_length_mm > 0, "", "lv_endo", "the LV axis has no length");
  const std::vector<int> lv = vertices_of(surfaces, {"lv_endo"});
  const std::vector<int> other = vertices_of(surfaces, {"epi", "rv_endo"});
  PROHEART_REQUIRE(!lv.empty(), "", "lv_endo", "the model has no LV endocardium");
  const Points lv_pts = rows_of(mesh.points, lv);
  const PointGrid lv_grid(lv_pts);

  // RV free wall: farther from the LV endocardium than the LV wall is thick.
  double max_lv_distance = std::numeric_limits<double>::infinity();
  if (axes.has_rv && !other.empty()) {
    const Points other_pts = rows_of(mesh.points, other);
    const PointGrid other_grid(other_pts);
    std::vector<double> thickness;
    thickness.reserve(lv.size());
    for (Eigen::Index i = 0; i < lv_pts.rows(); ++i) thickness.push_back(other_grid.nearest(lv_pts.row(i).transpose()).distance);
    std::nth_element(thickness.begin(), thickness.begin() + thickness.size() / 2, thickness.end());
    max_lv_distance = params.lv_wall_factor * thickness[thickness.size() / 2];
  }

  const double inferior_deg = axes.has_insertions ? axes.angle_deg(axes.inferior_insertion) : 120.0;
  std::vector<int> seg(static_cast<std::size_t>(mesh.tet_count()), 0);
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    Vec3 c = Vec3::Zero();
    for (int k = 0; k < 4; ++k) c += mesh.points.row(mesh.tets(t, k)).transpose();
    c /= 4.0;
    if (lv_grid.nearest(c).distance > max_lv_distance) continue;
    seg[static_cast<std::size_t>(t)] = aha_segment_of(axes.axial(c) / axes.endo_length_mm, axes.angle_deg(c), inferior_deg);
  }
  return seg;
}

}  // namespace proheart
