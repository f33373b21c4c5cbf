#include "anatomy/atlas.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace proheart {
namespace {

// The zone of the myocardium voxel nearest to u within `r` voxels, or 0.
int nearest_zone(const Labels3& img, const Vec3& u, int r) {
  Vec3i v;
  return nearest_voxel_where(img, u, r, [](std::int32_t z) { return z > 0; }, v) ? img(v.x(), v.y(), v.z()) : 0;
}

}  // namespace

nlohmann::json AtlasLabelling::to_json() const {
  nlohmann::json vol = nlohmann::json::object();
  for (const auto& [z, v] : zone_volume_ml) vol[std::to_string(z)] = v;
  return {{"tets_by_vote", by_vote},         {"tets_by_centroid", by_centroid}, {"tets_by_nearest", by_nearest},
          {"tets_unlabelled", unlabelled},   {"zone_volume_ml", vol},           {"labelled_fraction", labelled_fraction}};
}

Mask3 atlas_myocardium(const Labels3& zones) {
  Mask3 m = zones.like<std::uint8_t>(0);
  for (std::size_t i = 0; i < zones.size(); ++i) m[i] = zones[i] > 0 ? 1 : 0;
  return m;
}

std::map<int, double> atlas_zone_volumes_ml(const Labels3& zones) {
  std::map<int, double> v;
  const double vox = zones.voxel_volume() / 1000;
  for (std::size_t i = 0; i < zones.size(); ++i)
    if (zones[i] > 0) v[zones[i]] += vox;
  return v;
}

AtlasLabelling label_tets_from_atlas(const TetMesh& mesh, const Labels3& zones, const AffineMap& mesh_to_atlas,
                                     const AtlasLabelParams& params, const std::string& source) {
  PROHEART_REQUIRE(!zones.empty(), source, "zones", "the atlas zone image is empty");
  // mesh world -> atlas index coordinates.
  const Mat3 L = zones.affine().block<3, 3>(0, 0).inverse();
  const Vec3 o = zones.affine().block<3, 1>(0, 3);
  auto to_index = [&](const Vec3& p) -> Vec3 { return L * (mesh_to_atlas(p) - o); };
  const Vec3i dims = zones.dims();

  AtlasLabelling out;
  out.labels.assign(static_cast<std::size_t>(mesh.tet_count()), 0);
  double total = 0, labelled = 0;
  std::vector<int> votes;
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    Vec3 u[4], x[4];
    for (int k = 0; k < 4; ++k) {
      x[k] = mesh.points.row(mesh.tets(t, k)).transpose();
      u[k] = to_index(x[k]);
    }
    const double volume_ml = std::abs((x[1] - x[0]).dot((x[2] - x[0]).cross(x[3] - x[0]))) / 6000;
    total += volume_ml;
    Mat3 E;
    E << u[1] - u[0], u[2] - u[0], u[3] - u[0];
    const Vec3 centroid = 0.25 * (u[0] + u[1] + u[2] + u[3]);
    Vec3i centre_ijk;
    const bool centre_in = nearest_voxel_where(zones, centroid, 0, [](std::int32_t) { return true; }, centre_ijk);
    const int centre_zone = centre_in ? zones(centre_ijk.x(), centre_ijk.y(), centre_ijk.z()) : 0;

    int zone = 0;
    if (std::abs(E.determinant()) > 1e-12) {
      const Mat3 Einv = E.inverse();
      Vec3 lo = u[0], hi = u[0];
      for (int k = 1; k < 4; ++k) {
        lo = lo.cwiseMin(u[k]);
        hi = hi.cwiseMax(u[k]);
      }
      Vec3i a, b;
      for (int d = 0; d < 3; ++d) {
        // Clamped in floating point first: a tet far outside the grid must not overflow int.
        a[d] = static_cast<int>(std::clamp(std::ceil(lo[d] - 1e-9), 0.0, static_cast<double>(dims[d])));
        b[d] = static_cast<int>(std::clamp(std::floor(hi[d] + 1e-9), -1.0, static_cast<double>(dims[d] - 1)));
      }
      votes.assign(1, 0);
      for (int k = a.z(); k <= b.z(); ++k)
        for (int j = a.y(); j <= b.y(); ++j)
          for (int i = a.x(); i <= b.x(); ++i) {
            const Vec3 l = Einv * (Vec3(i, j, k) - u[0]);
            if (l.minCoeff() < -1e-9 || l.sum() > 1 + 1e-9) continue;
            const int z = zones(i, j, k);
            if (z <= 0) continue;
            if (static_cast<std::size_t>(z) >= votes.size()) votes.resize(static_cast<std::size_t>(z) + 1, 0);
            ++votes[static_cast<std::size_t>(z)];
          }
      // The most voted zone; a tie goes to the centroid's zone if it is among the tied, else
      // to the smaller zone.
      const int best = *std::max_element(votes.begin(), votes.end());
      if (best > 0) {
        const auto cz = static_cast<std::size_t>(std::max(centre_zone, 0));
        if (cz > 0 && cz < votes.size() && votes[cz] == best) zone = centre_zone;
        else zone = static_cast<int>(std::find(votes.begin() + 1, votes.end(), best) - votes.begin());
        ++out.by_vote;
      }
    }
    if (zone == 0 && centre_zone > 0) {
      zone = centre_zone;
      ++out.by_centroid;
    }
    if (zone == 0) {
      zone = nearest_zone(zones, centroid, params.search_voxels);
      if (zone > 0) ++out.by_nearest;
    }
    if (zone == 0) ++out.unlabelled;
    else labelled += volume_ml;
    out.labels[static_cast<std::size_t>(t)] = zone;
    out.zone_volume_ml[zone] += volume_ml;
  }
  out.labelled_fraction = total > 0 ? labelled / total : 0;
  PROHEART_REQUIRE(out.labelled_fraction >= params.min_labelled_fraction, source, "overlap",
                   "the atlas does not overlap the mesh after alignment: only "
                       << 100 * out.labelled_fraction << "% of the mesh volume lies in the atlas myocardium (need "
                       << 100 * params.min_labelled_fraction << "%)");
  return out;
}

}  // namespace proheart
