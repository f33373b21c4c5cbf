#include "tetmesh/mesh_from_image.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <set>

#include "core/log.h"
#include "image/components.h"
#include "image/morphology.h"
#include "image/threshold.h"
#include "surface/surface_from_mask.h"

namespace proheart {

ThickSliceMode parse_thick_slice_mode(const std::string& s, const std::string& field) {
  if (s == "auto") return ThickSliceMode::automatic;
  if (s == "on") return ThickSliceMode::on;
  if (s == "off") return ThickSliceMode::off;
  throw InputError("", field, "expected auto, on or off, got '" + s + "'");
}

const char* to_string(ThickSliceMode m) {
  switch (m) {
    case ThickSliceMode::on: return "on";
    case ThickSliceMode::off: return "off";
    default: return "auto";
  }
}

bool interpolates_thick_slices(const ImageGeometry& geometry, const MeshFromImageParams& params) {
  if (params.thick_slices == ThickSliceMode::on) return true;
  if (params.thick_slices == ThickSliceMode::off) return false;
  return slice_geometry(geometry).ratio > params.thick_ratio;
}

Eigen::Index tets_below_dihedral(const TetMesh& mesh, double deg) {
  constexpr int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  Eigen::Index count = 0;
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    std::array<Vec3, 4> p;
    for (int c = 0; c < 4; ++c) p[c] = mesh.points.row(mesh.tets(t, c)).transpose();
    std::array<Vec3, 4> n;
    for (int f = 0; f < 4; ++f)
      n[f] = (p[kFace[f][1]] - p[kFace[f][0]]).cross(p[kFace[f][2]] - p[kFace[f][0]]).normalized();
    double least = 180;
    for (int k = 0; k < 4; ++k)
      for (int l = k + 1; l < 4; ++l)
        least = std::min(least, std::acos(std::clamp(-n[k].dot(n[l]), -1.0, 1.0)) * 180.0 / std::numbers::pi);
    if (least < deg) ++count;
  }
  return count;
}

nlohmann::json MeshFromImageResult::to_json() const {
  nlohmann::json j = {{"quality", proheart::to_json(quality)},
                      {"surface", {{"marching_cubes_faces", marching_cubes_faces},
                                   {"faces", surface.face_count()},
                                   {"decimation_hausdorff_mm", hausdorff_mm},
                                   {"decimation_mean_distance_mm", mean_distance_mm}}},
                      {"points", mesh.point_count()},
                      {"mask_voxels", mask_voxels},
                      {"mask_components", mask_components}};
  j["quality"]["tets_below_10_deg"] = tets_below_dihedral(mesh, 10.0);
  j["quality_floor_met"] = quality_floor_met;
  j["thick_slices"] = interpolated ? interpolation.to_json() : nlohmann::json{{"interpolated", false}};
  if (interpolated) j["thick_slices"]["interpolated"] = true;
  return j;
}

MeshFromImageResult mesh_from_image(const Labels3& labels, const Image3<float>& intensity,
                                    const MeshFromImageParams& params, const StageCallback& stage) {
  auto done = [&](const char* s) {
    if (stage) stage(s);
  };
  check_criteria(params.criteria);
  PROHEART_REQUIRE(params.closing_mm >= 0, "", "closing_mm", "must be >= 0 mm, got " << params.closing_mm);
  PROHEART_REQUIRE(params.thick_ratio > 0, "", "thick_ratio", "must be > 0, got " << params.thick_ratio);
  MeshFromImageResult r;

  // 1-2. image -> [interpolation] -> mask
  Mask3 mask;
  const ImageGeometry& geometry = params.threshold ? intensity.geometry() : labels.geometry();
  r.interpolated = interpolates_thick_slices(geometry, params);
  if (params.threshold) {
    PROHEART_REQUIRE(params.lo <= params.hi, "", params.threshold_field,
                     "LO must be <= HI, got " << params.lo << " " << params.hi);
    mask = threshold_range(intensity, params.lo, params.hi);
    PROHEART_REQUIRE(count_nonzero(mask) > 0, params.source, params.threshold_field,
                     "no voxel selected: the myocardium mask is empty");
    if (r.interpolated) mask = interpolate_slices(mask, params.interpolation, &r.interpolation);
  } else {
    const std::set<int> keep(params.labels.begin(), params.labels.end());
    bool any = false;
    for (std::size_t i = 0; i < labels.size() && !any; ++i) any = keep.count(labels[i]) > 0;
    PROHEART_REQUIRE(any, params.source, params.labels_field, "no voxel selected: the myocardium mask is empty");
    r.labels = r.interpolated ? interpolate_slices(labels, params.interpolation, &r.interpolation) : labels;
    mask = r.labels.like<std::uint8_t>(0);
    for (std::size_t i = 0; i < r.labels.size(); ++i) mask[i] = keep.count(r.labels[i]) ? 1 : 0;
  }
  if (r.interpolated) PROHEART_INFO(r.interpolation.summary);
  r.mask_voxels = count_nonzero(mask);
  PROHEART_REQUIRE(r.mask_voxels > 0, params.source, params.threshold ? params.threshold_field : params.labels_field,
                   "no voxel selected: the myocardium mask is empty");
  done("read_and_select");

  // 3. cleanup
  if (params.closing_mm > 0) mask = closing(mask, params.closing_mm);
  PROHEART_REQUIRE(params.connectivity == 6 || params.connectivity == 18 || params.connectivity == 26, "",
                   "connectivity", "must be 6, 18 or 26, got " << params.connectivity);
  const Components comps = connected_components(mask, params.connectivity);
  r.mask_components = comps.count;
  if (params.keep_largest && comps.count > 1) {
    PROHEART_INFO("mask has " << comps.count << " " << params.connectivity
                              << "-connected components: keeping the largest (--keep-all to keep all)");
    mask = keep_largest_component(mask, params.connectivity);
  }
  r.mask_voxels = count_nonzero(mask);
  done("cleanup");

  // 4-5. surface
  SurfaceChainParams sp;
  sp.smooth = params.smooth;
  sp.decimate_faces = params.decimate_faces;
  SurfaceChainResult sr = surface_from_mask(mask, sp, done);
  r.surface = std::move(sr.surface);
  r.marching_cubes_faces = sr.marching_cubes_faces;
  r.hausdorff_mm = sr.hausdorff_mm;
  r.mean_distance_mm = sr.mean_distance_mm;

  // 6. tetrahedra
  if (params.label_domain) {
    Labels3 myo = mask.like<std::int32_t>(0);
    for (std::size_t i = 0; i < mask.size(); ++i) myo[i] = mask[i] ? 1 : 0;
    r.mesh = tetrahedralize_labels(myo, {1}, params.criteria);
  } else {
    r.mesh = tetrahedralize_surface(r.surface, params.criteria);
  }
  r.quality = tet_quality(r.mesh);
  PROHEART_ASSERT(r.quality.inverted == 0 && r.quality.flat == 0, "meshing produced inverted or flat tets");
  const Eigen::Index below = tets_below_dihedral(r.mesh, params.dihedral_floor_deg);
  r.quality_floor_met = below == 0;
  if (!r.quality_floor_met)
    PROHEART_WARN("quality floor not met: " << below << " tet(s) with a dihedral angle below "
                                            << params.dihedral_floor_deg << " degrees (min "
                                            << r.quality.min_dihedral_deg << ")"
                                            << (r.interpolated || slice_geometry(geometry).ratio <= params.thick_ratio
                                                    ? ""
                                                    : ": the image has thick slices and was not interpolated "
                                                      "(--thick-slices off); its staircase surface has sharp edges "
                                                      "every slice"));
  done("tetrahedra");
  return r;
}

}  // namespace proheart
