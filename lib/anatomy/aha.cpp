#include "anatomy/aha.h"

#include <algorithm>
#include <cmath>
#include <memory>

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
  const std::vector<int> rv = vertices_of(surfaces, {"rv_endo"});
  const std::vector<int> other = vertices_of(surfaces, {"epi", "rv_endo"});
  PROHEART_REQUIRE(!lv.empty(), "", "lv_endo", "the model has no LV endocardium");
  const Points lv_pts = rows_of(mesh.points, lv), rv_pts = rows_of(mesh.points, rv);
  const PointGrid lv_grid(lv_pts);
  const bool with_rv = axes.has_rv && !rv.empty();
  std::unique_ptr<PointGrid> rv_grid;
  Points rv_normals;  // unit vertex normals of rv_endo, into the RV cavity
  if (with_rv) {
    rv_grid = std::make_unique<PointGrid>(rv_pts);
    std::vector<int> row_of(static_cast<std::size_t>(mesh.point_count()), -1);
    for (std::size_t i = 0; i < rv.size(); ++i) row_of[static_cast<std::size_t>(rv[i])] = static_cast<int>(i);
    rv_normals = Points::Zero(rv_pts.rows(), 3);
    const Triangles& F = surfaces.at("rv_endo");
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Vec3 a = mesh.points.row(F(f, 0)), b = mesh.points.row(F(f, 1)), cc = mesh.points.row(F(f, 2));
      const Vec3 n = (b - a).cross(cc - a);  // area-weighted; outward of the myocardium = into the cavity
      for (int k = 0; k < 3; ++k) rv_normals.row(row_of[static_cast<std::size_t>(F(f, k))]) += n.transpose();
    }
    rv_normals.rowwise().normalize();
  }
  // Beyond this distance from the LV endocardium a tet is not LV wall whatever the side rule says.
  double max_lv_distance = std::numeric_limits<double>::infinity();
  if (with_rv) {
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
    const PointGrid::Hit l = lv_grid.nearest(c);
    if (l.distance > max_lv_distance) continue;
    if (with_rv) {
      // RV free wall: nearer the RV endocardium than the LV's, and the LV endocardium lies
      // across the RV cavity: within 60 degrees of the cavity side's normal at the nearest RV
      // endocardial node. A septal tet has the LV behind it (opposite the normal), an LV wall
      // tet below the RV cavity has it at about right angles.
      const PointGrid::Hit r = rv_grid->nearest(c);
      const Vec3 to_l = lv_pts.row(l.index).transpose() - c;
      if (r.distance < l.distance && rv_normals.row(r.index).dot(to_l) > 0.5 * l.distance) continue;
    }
    seg[static_cast<std::size_t>(t)] = aha_segment_of(axes.axial(c) / axes.endo_length_mm, axes.angle_deg(c), inferior_deg);
  }
  return seg;
}

}  // namespace proheart
