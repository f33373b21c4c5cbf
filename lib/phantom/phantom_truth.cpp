// Ground truth JSON and surface files of the phantom.

#include "phantom/phantom_truth.h"

#include <cstdio>
#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "phantom/phantom_atlas.h"
#include "surface/surface_io.h"

namespace proheart {

namespace {
nlohmann::json vec_json(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }
}  // namespace

nlohmann::json phantom_truth_json(const Phantom& ph, const std::vector<double>& times) {
  nlohmann::json j;
  j["generator"] = "proheart " + version() + " lib/phantom";
  j["units"] = {{"length", "mm"}, {"time", "ms"}, {"volume", "mL"}, {"angle", "deg"}};
  j["labels"] = {{"background", kPhantomBackground},
                 {"myocardium", kPhantomMyocardium},
                 {"lv_blood", kPhantomLVBlood},
                 {"rv_blood", kPhantomRVBlood}};
  j["conventions"] = {
      {"long_axis", "unit vector from apex to base (world)"},
      {"rv_direction", "unit vector from the LV long axis toward the RV, perpendicular to the long axis"},
      {"rotation", "degrees about the long axis, positive = counter-clockwise seen from the apex "
                   "(right-handed about the base-to-apex direction); levels are material (ED) levels"},
      {"motion", "exactly invertible; myocardial volume conserved exactly; cavity volumes "
                 "V(t) = (1 - EF f(t)) V(0), f = 0 at ED, 1 at ES"},
      {"lv_volume", "closed form (truncated prolate spheroid) times (1 - EF f)"},
      {"rv_volume", "adaptive quadrature (relative accuracy < 1e-8) times (1 - EF f)"}};
  j["parameters"] = phantom_params_to_json(ph.params());
  const double es = ph.es_time_ms();
  j["geometry"] = {{"center_mm", vec_json(ph.center())},
                   {"long_axis", vec_json(ph.long_axis())},
                   {"rv_direction", vec_json(ph.rv_direction())},
                   {"apex_epi_mm", vec_json(ph.apex_epi())},
                   {"apex_endo_ed_mm", vec_json(ph.apex_endo(0))},
                   {"apex_endo_es_mm", vec_json(ph.apex_endo(es))},
                   {"base_center_ed_mm", vec_json(ph.base_center(0))},
                   {"base_center_es_mm", vec_json(ph.base_center(es))},
                   {"base_normal", vec_json(ph.long_axis())},
                   {"levels_ed_local_z_mm",
                    {{"apex", ph.apex_level_mm()}, {"equator", ph.equator_level_mm()}, {"base", ph.base_level_mm()}}}};
  j["summary"] = {{"period_ms", ph.period_ms()},
                  {"es_time_ms", es},
                  {"lv_edv_ml", ph.lv_volume_ml(0)},
                  {"lv_esv_ml", ph.lv_volume_ml(es)},
                  {"lv_ef", ph.lv_ef()},
                  {"rv_edv_ml", ph.rv_volume_ml(0)},
                  {"rv_esv_ml", ph.rv_volume_ml(es)},
                  {"rv_ef", ph.rv_ef()},
                  {"myocardium_volume_ml", ph.myocardium_volume_ml()},
                  {"rotation_es_deg",
                   {{"base", ph.rotation_deg(ph.base_level_mm(), es)},
                    {"equator", ph.rotation_deg(ph.equator_level_mm(), es)},
                    {"apex", ph.rotation_deg(ph.apex_level_mm(), es)}}}};
  nlohmann::json frames = nlohmann::json::array();
  std::size_t es_frame = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const double t = times[k];
    if (ph.lv_volume_ml(t) < ph.lv_volume_ml(times[es_frame])) es_frame = k;
    frames.push_back({{"frame", k},
                      {"time_ms", t},
                      {"activation", ph.activation(t)},
                      {"lv_volume_ml", ph.lv_volume_ml(t)},
                      {"rv_volume_ml", ph.rv_volume_ml(t)},
                      {"myocardium_volume_ml", ph.myocardium_volume_ml()},
                      {"rotation_deg",
                       {{"base", ph.rotation_deg(ph.base_level_mm(), t)},
                        {"equator", ph.rotation_deg(ph.equator_level_mm(), t)},
                        {"apex", ph.rotation_deg(ph.apex_level_mm(), t)}}},
                      {"apex_endo_mm", vec_json(ph.apex_endo(t))},
                      {"base_center_mm", vec_json(ph.base_center(t))}});
  }
  j["frames"] = frames;
  if (!times.empty()) {
    const double ed_v = ph.lv_volume_ml(times[0]), es_v = ph.lv_volume_ml(times[es_frame]);
    j["summary"]["ed_frame"] = 0;
    j["summary"]["es_frame"] = es_frame;
    j["summary"]["lv_ef_frames"] = ed_v > 0 ? 1 - es_v / ed_v : 0.0;
    const double ed_r = ph.rv_volume_ml(times[0]), es_r = ph.rv_volume_ml(times[es_frame]);
    j["summary"]["rv_ef_frames"] = ed_r > 0 ? 1 - es_r / ed_r : 0.0;
  }
  return j;
}

std::vector<Points> phantom_displacements(const Phantom& ph, const Points& X, const std::vector<double>& times_ms) {
  std::vector<Points> out;
  out.reserve(times_ms.size());
  for (double t : times_ms) {
    Points u(X.rows(), 3);
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      const Vec3 x = X.row(i).transpose();
      u.row(i) = (ph.forward(x, t) - x).transpose();
    }
    out.push_back(std::move(u));
  }
  return out;
}

nlohmann::json atlas_zone_truth_json(const Labels3& zones) {
  std::vector<double> ml(kAtlasZoneCount + 1, 0.0);
  const double voxel_ml = zones.geometry().voxel_volume() / 1000;
  for (std::size_t n = 0; n < zones.size(); ++n)
    if (zones[n] >= 1 && zones[n] <= kAtlasZoneCount) ml[static_cast<std::size_t>(zones[n])] += voxel_ml;
  nlohmann::json names = nlohmann::json::object(), volumes = nlohmann::json::object();
  for (int z = 1; z <= kAtlasZoneCount; ++z) {
    names[std::to_string(z)] = atlas_zone_name(z);
    volumes[std::to_string(z)] = ml[static_cast<std::size_t>(z)];
  }
  return {{"zone_names", names}, {"zone_voxel_volume_ml", volumes}};
}

nlohmann::json write_phantom_surfaces(const Phantom& ph, double t, const std::filesystem::path& dir,
                                      const std::string& prefix, const PhantomMeshParams& params) {
  const PhantomSurfaces s = phantom_surfaces(ph, t, params);
  nlohmann::json files;
  auto put = [&](const std::string& name, const TriMesh& m) {
    const std::string fname = prefix + "_" + name + ".obj";
    write_surface(m, dir / fname);
    files[name] = fname;
  };
  const bool with_rv = !ph.params().lv_only;
  put("lv_endo", s.lv_endo);
  if (with_rv) put("rv_endo", s.rv_endo);
  put("epi", s.epi);
  put("base", s.base);
  put("lv_cavity", phantom_cavity_surface(s, false));
  if (with_rv) put("rv_cavity", phantom_cavity_surface(s, true));
  return files;
}

}  // namespace proheart
