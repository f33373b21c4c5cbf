// simulate-heart: electrophysiology of a heart model (Aliev-Panfilov monodomain or eikonal
// activation) as described by a scene file; writes activation, repolarisation and APD maps and
// u(t) as a time series (.h5 + .xdmf, ParaView) and a summary.json.
//
// Sample runs:
//   simulate-heart heart.h5 --scene beat.json --out run/
//   simulate-heart heart.h5 --scene eikonal.json --out run-eik/ -v
//
// Scene (JSON; every key optional, unknown keys are an error):
//   {
//     "ep_model": "aliev-panfilov",     // or "eikonal" (activation only) or "none"
//     "scheme": "strang",               // forward_euler | rk4 | semi_implicit | strang
//     "dt_ms": 0.5, "duration_ms": 500, // the defaults: a full beat of the sample heart in ~1 s at
//                                       // 0.2 ms RMS activation error (scripts/bench/results/ep.md)
//     "apd_ms": 300,                    // sets ms per model unit from the 0D APD50 (or "ms_per_unit")
//     "cv_mm_per_ms": 0.6, "r": 0.25,   // target along-fibre velocity, conductivity ratio
//     "cv_across_mm_per_ms": 0.3,       // target across-fibre velocity (default cv sqrt(r))
//     "calibrate": true,                // calibrate d0 (along) and r (across) on cables of the
//                                       // mesh's mean edge length, scheme and dt (aliev-panfilov)
//     "linear_solver": "cg",            // cg (warm-started Jacobi CG) | cholmod (implicit schemes)
//     "d0": 1.2,                        // explicit d0 (mm^2 per model unit): no calibration
//     "default_sites": true,            // Durrer-like LV/RV endocardial sites from lv_endo/rv_endo
//     "stimuli": [{"name": "s", "center": [x,y,z], "radius_mm": 5, "onset_ms": 0,
//                  "duration_ms": 4, "amplitude": 1, "period_ms": 0, "count": 1}],
//     "pathologies": [{"type": "scar", "center": [..], "radius_mm": 10, "conductivity_factor": 0},
//                     {"type": "scar", "labels": [3, 4], "conductivity_factor": 0.3},
//                     {"type": "ablation", "center": [..], "radius_mm": 4},
//                     {"type": "ectopic", "center": [..], "radius_mm": 4, "onset_ms": 20},
//                     {"type": "lbbb"}, {"type": "rbbb"}],
//     "outputs": {"save_interval_ms": 5}   // 0: maps only
//   }
// Outputs in --out: ep.h5 + ep.xdmf (static fields activation_time_ms, repolarisation_time_ms,
// apd_ms, -1 where the event did not happen; steps with u and V_mV), summary.json.

#include <CLI/CLI.hpp>

#include <cmath>
#include <fstream>
#include <iostream>
#include <set>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "ep/cv_calibration.h"
#include "ep/eikonal.h"
#include "ep/monodomain.h"
#include "ep/sites.h"
#include "io/heart_model_io.h"
#include "io/time_series.h"
#include "tetmesh/quality.h"
#include "tool_main.h"

using namespace proheart;
using nlohmann::json;

namespace {

struct Scene {
  std::string file;
  json j;
  template <class T>
  T get(const std::string& key, const T& def) const {
    if (!j.contains(key)) return def;
    try {
      return j.at(key).get<T>();
    } catch (const std::exception& e) {
      throw InputError(file, key, std::string("wrong type: ") + e.what());
    }
  }
};

void check_keys(const json& obj, const std::set<std::string>& allowed, const std::string& file,
                const std::string& where) {
  PROHEART_REQUIRE(obj.is_object(), file, where, "expected a JSON object");
  for (const auto& [k, v] : obj.items())
    if (!allowed.count(k)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InputError(file, where.empty() ? k : where + "." + k, "unknown key (expected one of: " + list + ")");
    }
}

Vec3 get_center(const json& o, const std::string& file, const std::string& where) {
  PROHEART_REQUIRE(o.contains("center") && o["center"].is_array() && o["center"].size() == 3, file,
                   where + ".center", "expected [x, y, z] in mm");
  Vec3 c;
  for (int a = 0; a < 3; ++a) {
    PROHEART_REQUIRE(o["center"][a].is_number(), file, where + ".center", "expected numbers");
    c[a] = o["center"][a].get<double>();
  }
  return c;
}

double positive(const json& o, const std::string& key, double def, const std::string& file,
                const std::string& where, bool allow_zero = false) {
  if (!o.contains(key)) return def;
  PROHEART_REQUIRE(o[key].is_number(), file, where + key, "expected a number");
  const double v = o[key].get<double>();
  PROHEART_REQUIRE(std::isfinite(v) && (allow_zero ? v >= 0 : v > 0), file, where + key,
                   "must be " << (allow_zero ? ">= 0" : "> 0") << ", got " << v);
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Electrophysiology of a heart model (Aliev-Panfilov or eikonal) from a scene file"};
  std::string model_path, scene_path, out_dir;
  app.add_option("model", model_path, "Heart model (.h5 or .xdmf)")->required()->check(CLI::ExistingFile);
  app.add_option("--scene", scene_path, "Scene (JSON): EP model, scheme, stimuli, pathologies, outputs")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", out_dir, "Output folder (created)")->required();
  return tool_main(app, argc, argv, [&] {
    // 1. Scene.
    Scene sc{scene_path, {}};
    {
      std::ifstream f(scene_path);
      try {
        sc.j = json::parse(f);
      } catch (const std::exception& e) {
        throw InputError(scene_path, "", std::string("not valid JSON: ") + e.what());
      }
    }
    check_keys(sc.j, {"ep_model", "scheme", "dt_ms", "duration_ms", "apd_ms", "ms_per_unit", "cv_mm_per_ms",
                      "cv_across_mm_per_ms", "r", "calibrate", "d0", "default_sites", "stimuli", "pathologies",
                      "outputs", "linear_solver"},
               scene_path, "");
    const std::string ep_model = sc.get<std::string>("ep_model", "aliev-panfilov");
    PROHEART_REQUIRE(ep_model == "aliev-panfilov" || ep_model == "eikonal" || ep_model == "none", scene_path,
                     "ep_model", "expected aliev-panfilov, eikonal or none, got \"" << ep_model << "\"");
    const double dt_ms = positive(sc.j, "dt_ms", 0.5, scene_path, "");
    const double duration_ms = positive(sc.j, "duration_ms", 500, scene_path, "");
    const double cv = positive(sc.j, "cv_mm_per_ms", 0.6, scene_path, "");
    const double r = positive(sc.j, "r", 0.25, scene_path, "");
    PROHEART_REQUIRE(r <= 1, scene_path, "r", "conductivity ratio must be in (0, 1], got " << r);
    const double cv_across = positive(sc.j, "cv_across_mm_per_ms", cv * std::sqrt(r), scene_path, "");
    PROHEART_REQUIRE(cv_across <= cv, scene_path, "cv_across_mm_per_ms",
                     "must not exceed cv_mm_per_ms (" << cv << "), got " << cv_across);
    const EpLinearSolver linear_solver = parse_linear_solver(sc.get<std::string>("linear_solver", "cg"), scene_path);
    const EpScheme scheme = parse_scheme(sc.get<std::string>("scheme", "strang"), scene_path);
    json outputs = sc.get<json>("outputs", json::object());
    check_keys(outputs, {"save_interval_ms"}, scene_path, "outputs");
    const double save_ms = positive(outputs, "save_interval_ms", 5.0, scene_path, "outputs.", true);
    PROHEART_DEBUG("scene: " << sc.j.dump());

    // 2. Model and outputs.
    std::filesystem::create_directories(out_dir);
    const std::filesystem::path out_h5 = std::filesystem::path(out_dir) / "ep.h5";
    const std::filesystem::path out_json = std::filesystem::path(out_dir) / "summary.json";
    require_not_an_input(out_h5, {model_path, scene_path});
    require_not_an_input(out_json, {model_path, scene_path});
    HeartModel model = read_heart_model(model_path);
    const TetMesh& mesh = model.mesh;
    PROHEART_INFO("read " << model_path << ": " << mesh.point_count() << " nodes, " << mesh.tet_count() << " tets");
    if (ep_model == "none") {
      std::cout << "simulate-heart: ep_model none: nothing built, nothing written\n";
      return 0;
    }
    PROHEART_REQUIRE(model.fibres.rows() == mesh.tet_count(), model_path, "fibres",
                     "the scene needs fibres (one per tet) for anisotropic conduction");

    // 3. Units.
    AlievPanfilovParams ap;
    double ms_per_unit = 0;
    if (sc.j.contains("ms_per_unit")) ms_per_unit = positive(sc.j, "ms_per_unit", 2.4, scene_path, "");
    else ms_per_unit = ms_per_unit_for_apd(ap, positive(sc.j, "apd_ms", 300, scene_path, ""));

    // 4. Stimuli: default sites, pathologies, extra stimuli.
    std::vector<Stimulus> stimuli;
    std::vector<std::string> built;
    std::vector<double> tet_scale;
    bool lbbb = false, rbbb = false;
    json paths = sc.get<json>("pathologies", json::array());
    PROHEART_REQUIRE(paths.is_array(), scene_path, "pathologies", "expected an array");
    std::vector<Stimulus> ectopic;
    for (std::size_t i = 0; i < paths.size(); ++i) {
      const std::string w = "pathologies[" + std::to_string(i) + "]";
      const json& p = paths[i];
      check_keys(p, {"type", "center", "radius_mm", "labels", "conductivity_factor", "onset_ms", "duration_ms",
                     "amplitude"}, scene_path, w);
      PROHEART_REQUIRE(p.contains("type") && p["type"].is_string(), scene_path, w + ".type", "expected a string");
      const std::string type = p["type"];
      if (type == "lbbb") { lbbb = true; built.push_back("LBBB (LV sites removed)"); continue; }
      if (type == "rbbb") { rbbb = true; built.push_back("RBBB (RV site removed)"); continue; }
      if (type == "scar" || type == "ablation") {
        const double factor = type == "ablation" ? 0.0 : positive(p, "conductivity_factor", 0.0, scene_path, w + ".", true);
        std::vector<int> tets;
        if (p.contains("labels")) {
          PROHEART_REQUIRE(model.labels.size() == static_cast<std::size_t>(mesh.tet_count()), model_path, "labels",
                           "the scene's " << w << " selects labels but the model has none");
          tets = tets_with_labels(model.labels, p["labels"].get<std::vector<int>>());
        } else {
          tets = tets_in_sphere(mesh, get_center(p, scene_path, w), positive(p, "radius_mm", 5, scene_path, w + "."));
        }
        PROHEART_REQUIRE(!tets.empty(), scene_path, w, "selects no tet");
        scale_conductivity(tet_scale, mesh.tet_count(), tets, factor);
        built.push_back(type + " (" + std::to_string(tets.size()) + " tets, conductivity x" + std::to_string(factor) + ")");
        continue;
      }
      if (type == "ectopic") {
        Stimulus s;
        s.name = "ectopic";
        s.nodes = nodes_in_sphere(mesh.points, get_center(p, scene_path, w), positive(p, "radius_mm", 4, scene_path, w + "."));
        PROHEART_REQUIRE(!s.nodes.empty(), scene_path, w, "selects no node");
        s.onset_ms = p.value("onset_ms", 0.0);
        s.duration_ms = positive(p, "duration_ms", 4, scene_path, w + ".");
        s.amplitude = positive(p, "amplitude", 1, scene_path, w + ".");
        ectopic.push_back(s);
        built.push_back("ectopic focus (" + std::to_string(s.nodes.size()) + " nodes at " + std::to_string(s.onset_ms) + " ms)");
        continue;
      }
      throw InputError(scene_path, w + ".type",
                       "unknown pathology \"" + type + "\" (expected scar, ablation, ectopic, lbbb, rbbb)");
    }
    if (sc.get<bool>("default_sites", true)) {
      DurrerSiteParams dp;
      for (const auto& s : durrer_sites(mesh, model.surfaces, dp, model_path)) {
        if ((s.side == "lv" && lbbb) || (s.side == "rv" && rbbb)) continue;
        stimuli.push_back(s.stimulus);
        built.push_back("site " + s.stimulus.name + " (" + std::to_string(s.stimulus.nodes.size()) + " nodes)");
      }
    }
    json stims = sc.get<json>("stimuli", json::array());
    PROHEART_REQUIRE(stims.is_array(), scene_path, "stimuli", "expected an array");
    for (std::size_t i = 0; i < stims.size(); ++i) {
      const std::string w = "stimuli[" + std::to_string(i) + "]";
      const json& p = stims[i];
      check_keys(p, {"name", "center", "radius_mm", "nodes", "onset_ms", "duration_ms", "amplitude", "period_ms", "count"},
                 scene_path, w);
      Stimulus s;
      s.name = p.value("name", w);
      if (p.contains("nodes")) s.nodes = p["nodes"].get<std::vector<int>>();
      else s.nodes = nodes_in_sphere(mesh.points, get_center(p, scene_path, w), positive(p, "radius_mm", 4, scene_path, w + "."));
      PROHEART_REQUIRE(!s.nodes.empty(), scene_path, w, "selects no node");
      for (int v : s.nodes)
        PROHEART_REQUIRE(v >= 0 && v < mesh.point_count(), scene_path, w + ".nodes", "node " << v << " outside the mesh");
      s.onset_ms = p.value("onset_ms", 0.0);
      s.duration_ms = positive(p, "duration_ms", 4, scene_path, w + ".");
      s.amplitude = positive(p, "amplitude", 1, scene_path, w + ".");
      s.period_ms = positive(p, "period_ms", 0, scene_path, w + ".", true);
      s.count = p.value("count", 1);
      PROHEART_REQUIRE(s.count >= 1, scene_path, w + ".count", "must be >= 1");
      stimuli.push_back(s);
      built.push_back("stimulus " + s.name);
    }
    for (auto& s : ectopic) stimuli.push_back(s);
    PROHEART_REQUIRE(!stimuli.empty(), scene_path, "stimuli", "no stimulus left (all sites blocked and none given)");

    json summary;
    summary["ep_model"] = ep_model;
    summary["built"] = built;
    summary["ms_per_unit"] = ms_per_unit;
    summary["cv_target_mm_per_ms"] = cv;
    summary["cv_across_target_mm_per_ms"] = cv_across;
    summary["r"] = r;
    Eigen::VectorXd act(mesh.point_count()), rep = Eigen::VectorXd::Constant(mesh.point_count(), -1),
        apd = Eigen::VectorXd::Constant(mesh.point_count(), -1);
    TetMesh out_mesh = mesh;
    std::unique_ptr<TimeSeriesWriter> writer;
    json meta = {{"tool", "simulate-heart"}, {"model", model_path}, {"scene", sc.j}, {"units", {{"time", "ms"}, {"V", "mV"}, {"u", "dimensionless"}}}};
    if (ep_model == "eikonal") {
      EikonalParams ep;
      ep.cv_mm_per_ms = cv;
      ep.r = (cv_across / cv) * (cv_across / cv);  // velocity ratio squared (= r by default)
      ep.fibres = model.fibres;
      ep.tet_scale = tet_scale;
      for (const auto& s : stimuli) ep.sources.push_back({s.nodes, s.onset_ms});
      PROHEART_INFO("built: eikonal activation (fast marching, anisotropic), " << built.size() << " sites/pathologies");
      const auto R = eikonal_activation(mesh, ep, model_path);
      for (Eigen::Index i = 0; i < act.size(); ++i) act[i] = R.activation_ms[i];
      summary["wall_ms"] = R.wall_ms;
      writer = std::make_unique<TimeSeriesWriter>(out_h5, out_mesh, meta);
      TimeStep st;
      st.time_ms = 0;
      st.point_fields["activation_time_ms"] = act;
      writer->append(st);
    } else {
      MonodomainParams mp;
      mp.model = ap;
      mp.units.ms_per_unit = ms_per_unit;
      mp.scheme = scheme;
      mp.dt_ms = dt_ms;
      mp.linear_solver = linear_solver;
      mp.conductivity.r = r;
      mp.conductivity.fibres = model.fibres;
      mp.conductivity.tet_scale = tet_scale;
      if (sc.j.contains("d0")) {
        mp.conductivity.d0 = positive(sc.j, "d0", 1, scene_path, "");
        built.push_back("d0 from the scene");
      } else if (sc.get<bool>("calibrate", true)) {
        CvCalibrationParams cp;
        cp.h = tet_quality(mesh).mean_edge_mm;
        cp.target_cv_mm_per_ms = cv;
        cp.target_cv_across_mm_per_ms = cv_across;
        cp.ep = mp;
        cp.ep.conductivity.fibres.resize(0, 3);
        cp.ep.conductivity.tet_scale.clear();
        PROHEART_INFO("calibrating d0 and r on cables of h = " << cp.h << " mm for " << cv << " / " << cv_across
                                                               << " mm/ms along / across, " << scheme_name(scheme)
                                                               << ", dt " << dt_ms << " ms");
        const auto cal = calibrate_conduction(cp);
        mp.conductivity.d0 = cal.d0;
        mp.conductivity.r = cal.r;
        summary["calibration"] = {{"h_mm", cp.h}, {"d0", cal.d0}, {"r", cal.r}, {"d0_analytic", cal.d0_analytic},
                                  {"cv_along", cal.cv_along}, {"cv_across", cal.cv_across}};
        built.push_back("CV calibration (d0 " + std::to_string(cal.d0) + ", r " + std::to_string(cal.r) + ")");
      } else {
        mp.conductivity.d0 = d0_for_front_speed(ap, cv, ms_per_unit);
      }
      const MonodomainSolver solver(mesh, mp, model_path);
      PROHEART_INFO("built: aliev-panfilov monodomain: " << solver.describe());
      EpRunSettings rs;
      rs.duration_ms = duration_ms;
      rs.stimuli = stimuli;
      rs.save_interval_ms = save_ms;
      rs.progress = true;
      const EpResult R = solver.run(rs);
      for (Eigen::Index i = 0; i < act.size(); ++i) {
        act[i] = R.activation_ms[i];
        rep[i] = R.repolarisation_ms[i];
        apd[i] = R.apd_ms[i];
      }
      summary["d0_mm2_per_unit"] = mp.conductivity.d0;
      summary["d0_mm2_per_ms"] = mp.conductivity.d0 / ms_per_unit;
      summary["r"] = mp.conductivity.r;
      summary["scheme"] = scheme_name(scheme);
      summary["dt_ms"] = dt_ms;
      summary["steps"] = R.steps;
      summary["wall_ms"] = R.wall_ms;
      meta["summary_partial"] = summary;
      writer = std::make_unique<TimeSeriesWriter>(out_h5, out_mesh, meta);
      for (std::size_t f = 0; f < R.frames_u.size(); ++f) {
        TimeStep st;
        st.time_ms = R.frame_times_ms[f];
        Eigen::VectorXd u(mesh.point_count());
        for (Eigen::Index i = 0; i < u.size(); ++i) u[i] = R.frames_u[f][static_cast<std::size_t>(i)];
        st.point_fields["u"] = u;
        st.point_fields["V_mV"] = (u.array() * mp.units.amplitude_mV + mp.units.rest_mV).matrix();
        writer->append(st);
      }
      if (R.frames_u.empty()) {
        TimeStep st;
        st.point_fields["activation_time_ms"] = act;
        writer->append(st);
      }
    }
    summary["built"] = built;
    long activated = 0;
    double tmax = 0, tmin = 1e300;
    for (Eigen::Index i = 0; i < act.size(); ++i)
      if (act[i] >= 0) {
        ++activated;
        tmax = std::max(tmax, act[i]);
        tmin = std::min(tmin, act[i]);
      }
    summary["activated_nodes"] = activated;
    summary["nodes"] = mesh.point_count();
    summary["total_activation_time_ms"] = activated ? tmax - tmin : 0.0;
    writer->set_static_field("activation_time_ms", act);
    writer->set_static_field("repolarisation_time_ms", rep);
    writer->set_static_field("apd_ms", apd);
    writer->set_metadata("summary", summary);
    writer->close();
    {
      AtomicFile af(out_json);
      std::ofstream(af.temp_path()) << summary.dump(2) << '\n';
      af.commit();
    }
    std::cout << "simulate-heart: " << ep_model;
    if (ep_model == "eikonal")
      std::cout << ", CV " << cv << " / " << cv_across << " mm/ms along / across: ";
    else
      std::cout << " " << summary.value("scheme", std::string()) << ", dt " << dt_ms << " ms, " << ms_per_unit
                << " ms/unit, d0 " << summary.value("d0_mm2_per_unit", 0.0) << " mm^2/unit, r "
                << summary.value("r", 0.0) << ", CV target " << cv << " / " << cv_across << " mm/ms: ";
    std::cout
              << activated << "/" << mesh.point_count() << " nodes activated, total activation time "
              << summary["total_activation_time_ms"].get<double>() << " ms -> " << out_h5.string() << '\n';
    return 0;
  });
}
