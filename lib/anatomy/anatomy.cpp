#include "anatomy/anatomy.h"

#include "core/log.h"

namespace proheart {
namespace {
nlohmann::json vec(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
}  // namespace

nlohmann::json to_json(const LvAxes& a) {
  nlohmann::json j = {{"base_center_mm", vec(a.base_center)},
                      {"axis_base_to_apex", vec(a.axis)},
                      {"apex_epi_mm", vec(a.apex_epi)},
                      {"apex_endo_mm", vec(a.apex_endo)},
                      {"length_mm", a.length_mm},
                      {"endo_length_mm", a.endo_length_mm},
                      {"inertia_ratio", a.inertia_ratio},
                      {"has_rv", a.has_rv},
                      {"rv_direction", vec(a.rv_direction)},
                      {"septum", a.has_rv ? "rv_endo" : "prior (patient right + anterior, RAS world)"},
                      {"anterior", vec(a.anterior)}};
  if (a.has_insertions) {
    j["anterior_insertion_mm"] = vec(a.anterior_insertion);
    j["inferior_insertion_mm"] = vec(a.inferior_insertion);
  }
  return j;
}

void apply_atlas(const TetMesh& mesh, const AtlasInput& atlas, Anatomy& an, const LdrbParams& sheets) {
  if (atlas.empty()) return;
  const bool by_zones = atlas.zones != nullptr;
  if (atlas.mesh_to_atlas) {
    an.alignment = AtlasAlignment{};
    an.alignment.method = AlignMethod::none;
    an.alignment.mesh_to_atlas = *atlas.mesh_to_atlas;
  } else {
    const Mask3 myo = by_zones ? atlas_myocardium(*atlas.zones) : vector_support(*atlas.vectors);
    an.alignment = align_atlas_to_mesh(mesh, myo, atlas.align, by_zones ? atlas.zones_source : atlas.vectors_source);
  }
  nlohmann::json j = {{"alignment", an.alignment.to_json()},
                      {"aligned", atlas.mesh_to_atlas ? "given" : (by_zones ? "zones" : "vector support")}};
  if (by_zones) {
    j["zones_file"] = atlas.zones_source;
    const AtlasLabelling lab = label_tets_from_atlas(mesh, *atlas.zones, an.alignment.mesh_to_atlas, atlas.label,
                                                     atlas.zones_source);
    an.zones = lab.labels;
    j["labelling"] = lab.to_json();
    nlohmann::json av = nlohmann::json::object();
    for (const auto& [z, v] : atlas_zone_volumes_ml(*atlas.zones)) av[std::to_string(z)] = v;
    j["atlas_zone_volume_ml"] = av;
    PROHEART_INFO("atlas: " << lab.by_vote << " tets by vote, " << lab.by_centroid << " by centroid, " << lab.by_nearest
                            << " by nearest voxel, " << lab.unlabelled << " unlabelled; alignment RMS "
                            << an.alignment.rms_mm << " mm");
  }
  if (atlas.vectors) {
    j["vectors_file"] = atlas.vectors_source;
    const VectorFibres vf = map_vector_fibres(mesh, *atlas.vectors, an.alignment.mesh_to_atlas, atlas.vector_fibres,
                                              atlas.vectors_source);
    an.fibres = FibreField{};
    an.fibres.fibres = vf.fibres;
    if (an.surfaces.count("lv_endo") && an.surfaces.count("epi"))
      an.fibres.sheets = sheets_for_fibres(mesh, an.surfaces, vf.fibres, sheets);
    an.summary["fibres"] = {{"method", "vector image"},
                            {"sheets", an.fibres.sheets.rows() > 0 ? "LDRB sheet orthogonalised to the fibre" : "none"},
                            {"file", atlas.vectors_source},
                            {"tets_interpolated", vf.interpolated},
                            {"tets_nearest_voxel", vf.nearest},
                            {"mean_coherence", vf.mean_coherence}};
  }
  an.summary["atlas"] = j;
}

bool use_short_axis_base(const ShapeInterpolationReport& r, AnatomyParams& p) {
  if (r.base_slice < 0) return false;
  p.tags.has_base_plane = true;
  p.tags.base_point_mm = r.base_point_mm;
  p.tags.base_normal = r.base_normal;
  p.axis_method = AxisMethod::base_apex;
  return true;
}

Anatomy build_anatomy(const TetMesh& mesh, const Labels3* labels, const AnatomyParams& p, const AtlasInput& atlas) {
  Anatomy an;
  an.surfaces = labels ? tag_surfaces_from_labels(mesh, *labels, p.tags)
                       : tag_surfaces_from_geometry(mesh, p.geometry_tags);
  an.axes = compute_lv_axes(mesh.points, an.surfaces, p.axis_method);
  an.aha = aha_segments(mesh, an.surfaces, an.axes, p.aha);

  nlohmann::json surf = nlohmann::json::object();
  for (const auto& [name, tri] : an.surfaces) surf[name] = tri.rows();
  std::vector<double> seg_volume(18, 0.0);
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    const Vec3 p0 = mesh.points.row(mesh.tets(t, 0)), p1 = mesh.points.row(mesh.tets(t, 1)),
               p2 = mesh.points.row(mesh.tets(t, 2)), p3 = mesh.points.row(mesh.tets(t, 3));
    seg_volume[an.aha[t]] += (p1 - p0).cross(p2 - p0).dot(p3 - p0) / 6.0 / 1000.0;
  }
  an.summary = {{"surface_tags", labels ? "label image" : "geometry (ray casting)"},
                {"surface_triangles", surf},
                {"lv_axes", to_json(an.axes)},
                {"aha_segment_volumes_mL", seg_volume}};
  if (p.fibres && !atlas.vectors) {
    an.fibres = ldrb_fibres(mesh, an.surfaces, p.ldrb);
    an.summary["fibres"] = {{"method", "LDRB (Bayer et al. 2012)"},
                            {"alpha_endo_deg", p.ldrb.alpha_endo_deg},
                            {"alpha_epi_deg", p.ldrb.alpha_epi_deg},
                            {"beta_endo_deg", p.ldrb.beta_endo_deg},
                            {"beta_epi_deg", p.ldrb.beta_epi_deg}};
  }
  AtlasInput used = atlas;
  if (!p.fibres) used.vectors = nullptr;  // no fibres asked: the atlas gives zones only
  apply_atlas(mesh, used, an, p.ldrb);
  PROHEART_INFO("anatomy: " << surf.dump() << ", LV length " << an.axes.length_mm << " mm");
  if (!an.axes.has_rv)
    PROHEART_WARN("no RV endocardium (an LV-only model): the septum, which orients the AHA segments and the "
                  "early-activation sites, is taken as the patient's right + anterior of the image's world frame");
  return an;
}

std::string choose_atlas_alignment(const std::string& align, const nlohmann::json& metadata,
                                   const std::string& source, AtlasInput& atlas, AffineMap& stored) {
  if (align == "auto") {
    const nlohmann::json* m = &metadata;
    for (const char* key : {"anatomy", "atlas", "alignment", "mesh_to_atlas"}) {
      m = m->is_object() && m->contains(key) ? &(*m)[key] : nullptr;
      if (!m) break;
    }
    // A zone image is aligned afresh unless it is the one the stored map was made for; fibre
    // vectors alone are in the frame of the atlas aligned before.
    const nlohmann::json* zones_file = metadata.is_object() && metadata.contains("anatomy") &&
                                               metadata["anatomy"].is_object() &&
                                               metadata["anatomy"].contains("atlas") &&
                                               metadata["anatomy"]["atlas"].is_object() &&
                                               metadata["anatomy"]["atlas"].contains("zones_file")
                                           ? &metadata["anatomy"]["atlas"]["zones_file"]
                                           : nullptr;
    const bool same_atlas = !atlas.zones || (zones_file && zones_file->is_string() &&
                                              zones_file->get<std::string>() == atlas.zones_source);
    if (m && same_atlas) {
      stored = affine_map_from_json(*m, source, "/metadata/anatomy/atlas/alignment/mesh_to_atlas");
      atlas.mesh_to_atlas = &stored;
      return "stored atlas alignment";
    }
    atlas.align.method = AlignMethod::rigid_scale;
  } else {
    atlas.align.method = parse_align_method(align);
  }
  atlas.mesh_to_atlas = nullptr;
  return to_string(atlas.align.method) + " alignment";
}

}  // namespace proheart
