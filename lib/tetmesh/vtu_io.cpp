#include "tetmesh/vtu_io.h"

#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/log.h"

namespace proheart {
namespace fs = std::filesystem;

namespace {
double signed_volume(const Points& P, const Tetrahedra& T, Eigen::Index t) {
  const Vec3 a = P.row(T(t, 0)).transpose(), b = P.row(T(t, 1)).transpose(), c = P.row(T(t, 2)).transpose(),
             d = P.row(T(t, 3)).transpose();
  return (b - a).cross(c - a).dot(d - a) / 6.0;
}
}  // namespace

std::size_t check_read_tets(TetMesh& mesh, const std::string& file, const std::string& field,
                            const TetReadOptions& opts) {
  const Eigen::Index n = mesh.points.rows();
  for (Eigen::Index t = 0; t < mesh.tets.rows(); ++t)
    for (int k = 0; k < 4; ++k)
      PROHEART_REQUIRE(mesh.tets(t, k) >= 0 && mesh.tets(t, k) < n, file, field,
                       "tet " << t << " refers to point " << mesh.tets(t, k) << ", out of range [0, " << n << ")");
  for (Eigen::Index i = 0; i < n; ++i)
    PROHEART_REQUIRE(mesh.points.row(i).allFinite(), file, "points", "point " << i << " is not finite");
  if (mesh.tets.rows() == 0) return 0;
  Eigen::VectorXd vol(mesh.tets.rows());
  for (Eigen::Index t = 0; t < mesh.tets.rows(); ++t) vol(t) = signed_volume(mesh.points, mesh.tets, t);
  const double mean = vol.cwiseAbs().mean();
  std::size_t flipped = 0;
  for (Eigen::Index t = 0; t < mesh.tets.rows(); ++t) {
    PROHEART_REQUIRE(std::abs(vol(t)) > opts.flat_relative_volume * mean && mean > 0, file, field,
                     "tet " << t << " is flat (volume " << vol(t) << " mm³, mean " << mean << " mm³)");
    if (vol(t) < 0) {
      PROHEART_REQUIRE(opts.reorient_inverted, file, field,
                       "tet " << t << " is inverted (volume " << vol(t)
                              << " mm³; expected det[p1-p0, p2-p0, p3-p0] > 0)");
      std::swap(mesh.tets(t, 2), mesh.tets(t, 3));
      ++flipped;
    }
  }
  if (flipped) PROHEART_WARN(file << ": reoriented " << flipped << " inverted tets of " << mesh.tets.rows());
  return flipped;
}

void write_vtu(const fs::path& path, const TetMesh& mesh, const FieldMap& point_data, const FieldMap& cell_data,
               const VtkWriteOptions& opts) {
  VtkUnstructured g;
  g.points = mesh.points;
  const auto m = static_cast<std::size_t>(mesh.tets.rows());
  g.connectivity.resize(4 * m);
  g.offsets.resize(m);
  g.types.assign(m, vtk_tetra);
  for (std::size_t t = 0; t < m; ++t) {
    for (int k = 0; k < 4; ++k) g.connectivity[4 * t + k] = mesh.tets(static_cast<Eigen::Index>(t), k);
    g.offsets[t] = static_cast<std::int64_t>(4 * (t + 1));
  }
  g.point_data = point_data;
  g.cell_data = cell_data;
  write_vtu_unstructured(path, g, opts);
}

TetMesh read_vtu(const fs::path& path, FieldMap* point_data, FieldMap* cell_data, const TetReadOptions& opts) {
  VtkUnstructured g = read_vtu_unstructured(path);
  const std::string file = path.string();
  std::vector<std::size_t> keep;
  std::size_t dropped = 0;
  for (std::size_t c = 0; c < g.types.size(); ++c) {
    const int t = g.types[c];
    if (t == vtk_tetra) keep.push_back(c);
    else if (t == 1 || t == 2 || t == 3 || t == 4 || t == 5 || t == 6 || t == 7 || t == 9) ++dropped;
    else
      throw InputError(file, "Cells/types", "cell " + std::to_string(c) + " has VTK type " + std::to_string(t) +
                                                ": only linear tetrahedra (type 10) are supported");
  }
  PROHEART_REQUIRE(!keep.empty(), file, "Cells", "no tetrahedra (VTK type 10) in the file");
  if (dropped) PROHEART_WARN(file << ": ignoring " << dropped << " cells of lower dimension (kept " << keep.size() << " tets)");
  TetMesh mesh;
  mesh.points = std::move(g.points);
  mesh.tets.resize(static_cast<Eigen::Index>(keep.size()), 4);
  for (std::size_t i = 0; i < keep.size(); ++i) {
    const std::int64_t b = g.offsets[keep[i]] - 4;
    for (int k = 0; k < 4; ++k) mesh.tets(static_cast<Eigen::Index>(i), k) = static_cast<int>(g.connectivity[b + k]);
  }
  check_read_tets(mesh, file, "Cells", opts);
  if (point_data) *point_data = std::move(g.point_data);
  if (cell_data) {
    cell_data->clear();
    for (auto& [name, m] : g.cell_data) {
      Eigen::MatrixXd out(static_cast<Eigen::Index>(keep.size()), m.cols());
      for (std::size_t i = 0; i < keep.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = m.row(static_cast<Eigen::Index>(keep[i]));
      (*cell_data)[name] = std::move(out);
    }
  }
  return mesh;
}

}  // namespace proheart
