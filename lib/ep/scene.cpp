#include "ep/scene.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/log.h"
#include "ep/monodomain.h"
#include "ep/sites.h"
#include "tetmesh/quality.h"

namespace proheart {
using nlohmann::json;

std::string ep_model_name(EpModelKind m) {
  switch (m) {
    case EpModelKind::aliev_panfilov: return "aliev-panfilov";
    case EpModelKind::eikonal: return "eikonal";
    case EpModelKind::none: return "none";
  }
  return "none";
}

std::string pathology_name(PathologyType t) {
  switch (t) {
    case PathologyType::scar: return "scar";
    case PathologyType::ablation: return "ablation";
    case PathologyType::ectopic: return "ectopic";
    case PathologyType::lbbb: return "lbbb";
    case PathologyType::rbbb: return "rbbb";
  }
  return "scar";
}

const std::set<std::string>& ep_scene_keys() {
  static const std::set<std::string> keys = {
      "ep_model", "scheme", "dt_ms",     "duration_ms",   "apd_ms",        "ms_per_unit",
      "cv_mm_per_ms", "cv_across_mm_per_ms", "r", "calibrate", "d0", "default_sites",
      "stimuli",  "pathologies", "outputs", "linear_solver", "calibration_mesh",
      "eikonal_curvature_mm2_per_ms"};
  return keys;
}

namespace {

EpSceneStimulus parse_stimulus(const json& p, const std::string& src, const std::string& w) {
  check_keys(p, {"name", "center", "radius_mm", "nodes", "onset_ms", "duration_ms", "amplitude", "period_ms", "count"},
             src, w);
  EpSceneStimulus s;
  s.path = w;
  s.name = scene_string(p, "name", w, src, w);
  s.has_nodes = p.contains("nodes");
  if (s.has_nodes) {
    PROHEART_REQUIRE(!p.contains("center") && !p.contains("radius_mm"), src, w,
                     "give nodes or center/radius_mm, not both");
    s.nodes = scene_int_list(p, "nodes", src, w, 0);
  } else {
    s.center_mm = scene_vec3(p, "center", src, w);
    s.radius_mm = scene_number(p, "radius_mm", 4, src, w, SceneRange::positive());
  }
  s.onset_ms = scene_number(p, "onset_ms", 0, src, w, SceneRange::non_negative());
  s.duration_ms = scene_number(p, "duration_ms", 4, src, w, SceneRange::positive());
  s.amplitude = scene_number(p, "amplitude", 1, src, w, SceneRange::positive());
  s.period_ms = scene_number(p, "period_ms", 0, src, w, SceneRange::non_negative());
  PROHEART_REQUIRE(s.period_ms == 0 || s.period_ms > s.duration_ms, src, scene_key_path(w, "period_ms"),
                   "must be 0 (one pulse) or exceed duration_ms (" << s.duration_ms << "), got " << s.period_ms);
  s.count = static_cast<int>(scene_int(p, "count", 1, src, w, 1, std::numeric_limits<int>::max()));
  return s;
}

EpScenePathology parse_pathology(const json& p, const std::string& src, const std::string& w) {
  PROHEART_REQUIRE(p.is_object(), src, w, "expected a JSON object with a \"type\"");
  PROHEART_REQUIRE(p.contains("type"), src, scene_key_path(w, "type"),
                   "missing (expected scar, ablation, ectopic, lbbb or rbbb)");
  const std::string type = scene_string(p, "type", "", src, w);
  EpScenePathology q;
  q.path = w;
  if (type == "lbbb" || type == "rbbb") {
    q.type = type == "lbbb" ? PathologyType::lbbb : PathologyType::rbbb;
    check_keys(p, {"type"}, src, w);
    return q;
  }
  if (type == "scar" || type == "ablation") {
    q.type = type == "scar" ? PathologyType::scar : PathologyType::ablation;
    if (q.type == PathologyType::scar)
      check_keys(p, {"type", "center", "radius_mm", "labels", "conductivity_factor"}, src, w);
    else
      check_keys(p, {"type", "center", "radius_mm", "labels"}, src, w);
    q.conductivity_factor =
        q.type == PathologyType::ablation ? 0.0 : scene_number(p, "conductivity_factor", 0.0, src, w, SceneRange::non_negative());
    q.has_labels = p.contains("labels");
    if (q.has_labels) {
      PROHEART_REQUIRE(!p.contains("center") && !p.contains("radius_mm"), src, w,
                       "give labels or center/radius_mm, not both");
      q.labels = scene_int_list(p, "labels", src, w);
    } else {
      q.center_mm = scene_vec3(p, "center", src, w);
      q.radius_mm = scene_number(p, "radius_mm", 5, src, w, SceneRange::positive());
    }
    return q;
  }
  if (type == "ectopic") {
    q.type = PathologyType::ectopic;
    check_keys(p, {"type", "center", "radius_mm", "onset_ms", "duration_ms", "amplitude"}, src, w);
    q.center_mm = scene_vec3(p, "center", src, w);
    q.radius_mm = scene_number(p, "radius_mm", 4, src, w, SceneRange::positive());
    q.onset_ms = scene_number(p, "onset_ms", 0, src, w, SceneRange::non_negative());
    q.duration_ms = scene_number(p, "duration_ms", 4, src, w, SceneRange::positive());
    q.amplitude = scene_number(p, "amplitude", 1, src, w, SceneRange::positive());
    return q;
  }
  throw InputError(src, scene_key_path(w, "type"),
                   "unknown pathology \"" + type + "\" (expected scar, ablation, ectopic, lbbb, rbbb)");
}

}  // namespace

EpScene parse_ep_scene(const json& j, const std::string& src, const std::set<std::string>& other_keys) {
  std::set<std::string> allowed = ep_scene_keys();
  allowed.insert(other_keys.begin(), other_keys.end());
  check_keys(j, allowed, src, "");
  EpScene s;
  s.source = src;
  s.json = j;
  const std::string model = scene_string(j, "ep_model", "aliev-panfilov", src, "", {"aliev-panfilov", "eikonal", "none"});
  s.ep_model = model == "eikonal" ? EpModelKind::eikonal : model == "none" ? EpModelKind::none : EpModelKind::aliev_panfilov;
  s.dt_ms = scene_number(j, "dt_ms", 0.5, src, "", SceneRange::positive());
  s.duration_ms = scene_number(j, "duration_ms", 500, src, "", SceneRange::positive());
  s.cv_mm_per_ms = scene_number(j, "cv_mm_per_ms", 0.6, src, "", SceneRange::positive());
  s.r = scene_number(j, "r", 0.25, src, "", SceneRange::positive(1.0));
  s.cv_across_mm_per_ms = scene_number(j, "cv_across_mm_per_ms", s.cv_mm_per_ms * std::sqrt(s.r), src, "",
                                       SceneRange::positive());
  PROHEART_REQUIRE(s.cv_across_mm_per_ms <= s.cv_mm_per_ms, src, "cv_across_mm_per_ms",
                   "must not exceed cv_mm_per_ms (" << s.cv_mm_per_ms << "), got " << s.cv_across_mm_per_ms);
  s.linear_solver = parse_linear_solver(scene_string(j, "linear_solver", "cg", src, ""), src);
  s.scheme = parse_scheme(scene_string(j, "scheme", "strang", src, ""), src);
  if (s.ep_model == EpModelKind::aliev_panfilov) {
    const double steps = s.duration_ms / s.dt_ms;
    PROHEART_REQUIRE(steps <= kEpMaxSteps, src, "dt_ms",
                     "duration_ms / dt_ms = " << steps << " steps, more than " << kEpMaxSteps
                                              << ": take a larger step or a shorter duration");
  }
  s.ms_per_unit = scene_optional_number(j, "ms_per_unit", src, "", SceneRange::positive());
  PROHEART_REQUIRE(!(s.ms_per_unit && j.contains("apd_ms")), src, "ms_per_unit",
                   "give apd_ms or ms_per_unit, not both");
  s.apd_ms = scene_number(j, "apd_ms", 300, src, "", SceneRange::positive());
  s.d0_mm2_per_unit = scene_optional_number(j, "d0", src, "", SceneRange::positive());
  s.calibrate = scene_bool(j, "calibrate", true, src, "");
  PROHEART_REQUIRE(!(s.d0_mm2_per_unit && j.contains("calibrate") && s.calibrate), src, "calibrate",
                   "calibrate is true but d0 is given (an explicit d0 is not calibrated)");
  s.calibration_mesh = parse_calibration_mesh(scene_string(j, "calibration_mesh", "cable", src, ""), src);
  PROHEART_REQUIRE(!(s.d0_mm2_per_unit && j.contains("calibration_mesh")), src, "calibration_mesh",
                   "an explicit d0 is not calibrated: calibration_mesh needs the calibration");
  s.default_sites = scene_bool(j, "default_sites", true, src, "");
  s.eikonal_curvature_mm2_per_ms =
      scene_optional_number(j, "eikonal_curvature_mm2_per_ms", src, "", SceneRange::non_negative());
  const json& outputs = scene_object(j, "outputs", src, "");
  check_keys(outputs, {"save_interval_ms"}, src, "outputs");
  s.save_interval_ms = scene_number(outputs, "save_interval_ms", 5.0, src, "outputs", SceneRange::non_negative());
  const json& paths = scene_array(j, "pathologies", src, "");
  for (std::size_t i = 0; i < paths.size(); ++i)
    s.pathologies.push_back(parse_pathology(paths[i], src, scene_index_path("pathologies", i)));
  const json& stims = scene_array(j, "stimuli", src, "");
  for (std::size_t i = 0; i < stims.size(); ++i)
    s.stimuli.push_back(parse_stimulus(stims[i], src, scene_index_path("stimuli", i)));
  return s;
}

double ep_ms_per_unit(const EpScene& scene, const AlievPanfilovParams& model) {
  return scene.ms_per_unit ? *scene.ms_per_unit : ms_per_unit_for_apd(model, scene.apd_ms);
}

EpStimuli resolve_ep_stimuli(const EpScene& scene, const TetMesh& mesh,
                             const std::map<std::string, Triangles>& surfaces, const std::vector<int>& labels,
                             const std::string& model_source) {
  const std::string& src = scene.source;
  EpStimuli out;
  bool lbbb = false, rbbb = false;
  std::vector<Stimulus> ectopic;
  for (const auto& p : scene.pathologies) {
    const std::string& w = p.path;
    switch (p.type) {
      case PathologyType::lbbb:
        lbbb = true;
        out.built.push_back("LBBB (LV sites removed)");
        break;
      case PathologyType::rbbb:
        rbbb = true;
        out.built.push_back("RBBB (RV site removed)");
        break;
      case PathologyType::scar:
      case PathologyType::ablation: {
        std::vector<int> tets;
        if (p.has_labels) {
          PROHEART_REQUIRE(labels.size() == static_cast<std::size_t>(mesh.tet_count()), model_source, "labels",
                           "the scene's " << w << " selects labels but the model has none");
          tets = tets_with_labels(labels, p.labels);
        } else {
          tets = tets_in_sphere(mesh, p.center_mm, p.radius_mm);
        }
        PROHEART_REQUIRE(!tets.empty(), src, w, "selects no tet");
        scale_conductivity(out.tet_scale, mesh.tet_count(), tets, p.conductivity_factor);
        out.built.push_back(pathology_name(p.type) + " (" + std::to_string(tets.size()) + " tets, conductivity x" +
                            std::to_string(p.conductivity_factor) + ")");
        break;
      }
      case PathologyType::ectopic: {
        Stimulus s;
        s.name = "ectopic";
        s.nodes = nodes_in_sphere(mesh.points, p.center_mm, p.radius_mm);
        PROHEART_REQUIRE(!s.nodes.empty(), src, w, "selects no node");
        s.onset_ms = p.onset_ms;
        s.duration_ms = p.duration_ms;
        s.amplitude = p.amplitude;
        ectopic.push_back(s);
        out.built.push_back("ectopic focus (" + std::to_string(s.nodes.size()) + " nodes at " +
                            std::to_string(s.onset_ms) + " ms)");
        break;
      }
    }
  }
  if (scene.default_sites) {
    DurrerSiteParams dp;
    for (const auto& s : durrer_sites(mesh, surfaces, dp, model_source)) {
      if ((s.side == "lv" && lbbb) || (s.side == "rv" && rbbb)) continue;
      out.stimuli.push_back(s.stimulus);
      out.built.push_back("site " + s.stimulus.name + " (" + std::to_string(s.stimulus.nodes.size()) + " nodes)");
    }
  }
  for (const auto& p : scene.stimuli) {
    const std::string& w = p.path;
    Stimulus s;
    s.name = p.name;
    s.nodes = p.has_nodes ? p.nodes : nodes_in_sphere(mesh.points, p.center_mm, p.radius_mm);
    PROHEART_REQUIRE(!s.nodes.empty(), src, w, "selects no node");
    for (int v : s.nodes)
      PROHEART_REQUIRE(v >= 0 && v < mesh.point_count(), src, w + ".nodes",
                       "node " << v << " outside the mesh (" << mesh.point_count() << " nodes)");
    s.onset_ms = p.onset_ms;
    s.duration_ms = p.duration_ms;
    s.amplitude = p.amplitude;
    s.period_ms = p.period_ms;
    s.count = p.count;
    out.stimuli.push_back(s);
    out.built.push_back("stimulus " + s.name);
  }
  for (auto& s : ectopic) out.stimuli.push_back(s);
  PROHEART_REQUIRE(!out.stimuli.empty(), src, "stimuli", "no stimulus left (all sites blocked and none given)");
  // A scar over the whole heart is a valid scene, but its result (only the stimulated nodes
  // activate) looks like a failure: say so where the run says what it built.
  if (!out.tet_scale.empty() &&
      std::all_of(out.tet_scale.begin(), out.tet_scale.end(), [](double f) { return f == 0; })) {
    out.built.push_back("no conduction: scars and ablations cover every tet, only the stimulated nodes activate");
    PROHEART_WARN(src << ": the scars and ablations cover all " << mesh.tet_count()
                      << " tets with conductivity 0: nothing conducts, only the stimulated nodes will activate");
  }
  return out;
}

namespace {

// The calibration at the scene's step, and the heart's own explicit bound at the calibrated
// conductivity (MonodomainSolver checks it). A step above the bound (on the calibration's
// cable or on the heart) cannot be fixed by the bound it reports: the conductivity the target
// velocity needs is calibrated for the step, so a smaller step moves the bound (the advised
// 0.43 ms of a 2 ms forward-Euler scene was refused at 0.36 ms). Then smaller steps are tried,
// each calibrated and checked on the heart, and the largest that works is the advice.
CvCalibrationResult calibrate_for_stable_step(const CvCalibrationParams& cp, const MonodomainParams& mp,
                                              const TetMesh& mesh, const EpScene& scene) {
  const bool explicit_diffusion = mp.scheme == EpScheme::forward_euler || mp.scheme == EpScheme::rk4;
  auto attempt = [&](double dt) {
    CvCalibrationParams c = cp;
    c.ep.dt_ms = dt;
    CvCalibrationResult cal = calibrate_conduction(c);
    if (explicit_diffusion) {
      MonodomainParams heart = mp;
      heart.dt_ms = dt;
      heart.conductivity.d0 = cal.d0;
      heart.conductivity.r = cal.r;
      (void)MonodomainSolver(mesh, heart, "the heart mesh");  // throws (field dt_ms) above its bound
    }
    return cal;
  };
  try {
    return attempt(scene.dt_ms);
  } catch (const InputError& e) {
    if (e.field() == "target_cv" || e.field() == "target_cv_across") {
      // No conductivity reaches the target velocity. With a long step the cause can be the step
      // itself (the reaction's upstroke is not resolved: Strang at 8 ms on a 5 mm heart), not
      // the mesh: if a shorter step calibrates, that is the advice; otherwise the mesh's error stands.
      for (double dt = std::floor(scene.dt_ms * 500) / 1000; dt >= 0.05; dt = std::floor(dt * 500) / 1000) {
        std::optional<CvCalibrationResult> cal;
        try {
          cal = attempt(dt);
        } catch (const InputError&) {
          continue;
        }
        std::ostringstream msg;
        msg << "at a step of " << scene.dt_ms << " ms no conductivity gives the target velocities ("
            << cp.target_cv_mm_per_ms << " / " << cp.target_cv_across_mm_per_ms
            << " mm/ms) on this mesh: the step is too long for the action potential's upstroke; dt_ms = " << dt
            << " works (calibrated on this mesh: d0 " << cal->d0 << "), and steps up to 0.5 ms keep the activation"
            << " and APD errors under 0.3 ms (scripts/bench/results/ep.md)";
        throw InputError(scene.source, "dt_ms", msg.str());
      }
      throw;
    }
    if (e.field() != "dt_ms") throw;
    PROHEART_INFO("dt " << scene.dt_ms << " ms is above the explicit bound: searching for a step that works");
    for (double step = 0.8 * scene.dt_ms; step >= 1e-3 * scene.dt_ms; step *= 0.8) {
      const double dt = std::floor(step * 1000) / 1000;  // ms to 1 us: the advice is the step checked
      if (dt <= 0) break;
      std::optional<CvCalibrationResult> cal;
      try {
        cal = attempt(dt);
      } catch (const InputError& again) {
        if (again.field() != "dt_ms") throw;
        continue;
      }
      std::ostringstream msg;
      msg << "step " << scene.dt_ms << " ms is above the stability bound of " << scheme_name(mp.scheme)
          << " at the conductivity this mesh needs for the target velocity (the conductivity is calibrated for the"
          << " step, so the bound moves with it); dt_ms = " << dt
          << " works (calibrated and checked on this mesh: d0 " << cal->d0 << "), or use scheme strang / semi_implicit";
      throw InputError(scene.source, "dt_ms", msg.str());
    }
    throw InputError(scene.source, "dt_ms",
                     std::string("no step down to a thousandth of the scene's is stable for ") +
                         scheme_name(mp.scheme) + " on this mesh (" + e.what() + "): use scheme strang / semi_implicit");
  }
}

}  // namespace

EpSetup build_ep_setup(const EpScene& scene, const TetMesh& mesh, const std::map<std::string, Triangles>& surfaces,
                       const std::vector<int>& labels, const Points& fibres, const std::string& model_source) {
  EpSetup S;
  S.ep_model = scene.ep_model;
  S.cv_mm_per_ms = scene.cv_mm_per_ms;
  S.cv_across_mm_per_ms = scene.cv_across_mm_per_ms;
  S.r = scene.r;
  if (scene.ep_model == EpModelKind::none) return S;
  PROHEART_REQUIRE(fibres.rows() == mesh.tet_count(), model_source, "fibres",
                   "the scene needs fibres (one per tet) for anisotropic conduction");
  const AlievPanfilovParams ap;
  S.ms_per_unit = ep_ms_per_unit(scene, ap);
  S.stimuli = resolve_ep_stimuli(scene, mesh, surfaces, labels, model_source);
  const double cv = scene.cv_mm_per_ms, cv_across = scene.cv_across_mm_per_ms;
  if (scene.ep_model == EpModelKind::eikonal) {
    EikonalParams& ep = S.eikonal;
    ep.cv_mm_per_ms = cv;
    ep.r = (cv_across / cv) * (cv_across / cv);  // velocity ratio squared (= r by default)
    ep.fibres = fibres;
    ep.tet_scale = S.stimuli.tet_scale;
    for (const auto& s : S.stimuli.stimuli) ep.sources.push_back({s.nodes, s.onset_ms});
    // The curvature correction: off unless the scene asks for it. It is 40 % closer to the
    // Aliev-Panfilov map on the sample heart (scripts/bench/results/ep.md), but the heartbeat's
    // and the segmentation's figures (which use the eikonal) were measured without it.
    ep.curvature_mm2_per_ms = scene.eikonal_curvature_mm2_per_ms.value_or(0.0);
    return S;
  }
  MonodomainParams& mp = S.monodomain;
  mp.model = ap;
  mp.units.ms_per_unit = S.ms_per_unit;
  mp.scheme = scene.scheme;
  mp.dt_ms = scene.dt_ms;
  mp.linear_solver = scene.linear_solver;
  mp.conductivity.r = scene.r;
  mp.conductivity.fibres = fibres;
  mp.conductivity.tet_scale = S.stimuli.tet_scale;
  // Measured on the sample heart (scripts/bench/results/ep.md): Strang at 2 ms is 1.4 ms RMS
  // off in activation and 10 ms in APD; longer steps are worse, and past ~7 ms the front
  // cannot be calibrated at all (then calibrate_for_stable_step says which step works).
  if (scene.dt_ms > 2.0)
    PROHEART_WARN(scene.source << ": dt_ms " << scene.dt_ms << " ms is a long step for the action potential: at 2 ms"
                               << " the activation times are off by 1.4 ms RMS and the APD by 10 ms on a 35k-tet heart,"
                               << " more beyond; 0.5 ms keeps both under 0.3 ms");
  if (scene.d0_mm2_per_unit) {
    mp.conductivity.d0 = *scene.d0_mm2_per_unit;
    S.stimuli.built.push_back("d0 from the scene");
  } else if (scene.calibrate) {
    CvCalibrationParams cp;
    cp.h = tet_quality(mesh).mean_edge_mm;
    cp.target_cv_mm_per_ms = cv;
    cp.target_cv_across_mm_per_ms = cv_across;
    cp.ep = mp;
    cp.ep.conductivity.fibres.resize(0, 3);
    cp.ep.conductivity.tet_scale.clear();
    cp.mesh = scene.calibration_mesh;
    PROHEART_INFO("calibrating d0 and r on " << (cp.mesh == CalibrationMesh::kuhn_cable ? "Kuhn cables" : "an unstructured slab")
                                             << " of mean edge " << cp.h << " mm for " << cv << " / " << cv_across
                                                           << " mm/ms along / across, " << scheme_name(scene.scheme)
                                                           << ", dt " << scene.dt_ms << " ms");
    const auto cal = calibrate_for_stable_step(cp, mp, mesh, scene);
    mp.conductivity.d0 = cal.d0;
    mp.conductivity.r = cal.r;
    S.calibration = cal;
    S.calibration_h_mm = cp.h;
    PROHEART_INFO("calibrated: d0 " << cal.d0 << " mm^2/unit, r " << cal.r << " (" << cal.iterations << " runs on "
                                    << cal.mesh_tets << " tets, " << cal.wall_ms / 1000 << " s)");
    S.stimuli.built.push_back("CV calibration on a " + calibration_mesh_name(cal.mesh) + " (d0 " + std::to_string(cal.d0) +
                              ", r " + std::to_string(cal.r) + ")");
  } else {
    mp.conductivity.d0 = d0_for_front_speed(ap, cv, S.ms_per_unit);
  }
  S.r = mp.conductivity.r;
  S.run.duration_ms = scene.duration_ms;
  S.run.stimuli = S.stimuli.stimuli;
  S.run.save_interval_ms = scene.save_interval_ms;
  return S;
}

json ep_setup_summary(const EpSetup& S) {
  json s;
  s["ep_model"] = ep_model_name(S.ep_model);
  s["built"] = S.stimuli.built;
  s["ms_per_unit"] = S.ms_per_unit;
  s["cv_target_mm_per_ms"] = S.cv_mm_per_ms;
  s["cv_across_target_mm_per_ms"] = S.cv_across_mm_per_ms;
  s["r"] = S.r;
  if (S.ep_model == EpModelKind::eikonal) {
    s["eikonal_curvature_mm2_per_ms"] = S.eikonal.curvature_mm2_per_ms;
  }
  if (S.ep_model == EpModelKind::aliev_panfilov) {
    const auto& mp = S.monodomain;
    if (S.calibration) {
      const auto& cal = *S.calibration;
      s["calibration"] = {{"mesh", calibration_mesh_name(cal.mesh)},
                          {"h_mm", S.calibration_h_mm},
                          {"mesh_tets", cal.mesh_tets},
                          {"mesh_mean_edge_mm", cal.mesh_mean_edge_mm},
                          {"d0", cal.d0},
                          {"r", cal.r},
                          {"d0_analytic", cal.d0_analytic},
                          {"cv_along", cal.cv_along},
                          {"cv_across", cal.cv_across},
                          {"runs", cal.iterations},
                          {"wall_ms", cal.wall_ms}};
    }
    s["d0_mm2_per_unit"] = mp.conductivity.d0;
    s["d0_mm2_per_ms"] = mp.conductivity.d0 / S.ms_per_unit;
    s["scheme"] = scheme_name(mp.scheme);
    s["dt_ms"] = mp.dt_ms;
  }
  return s;
}

Eigen::VectorXd u_to_mV(const Eigen::VectorXd& u, const ApUnits& units) {
  return (u.array() * units.amplitude_mV + units.rest_mV).matrix();
}

Eigen::VectorXd frame_vector(const std::vector<float>& u) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(u.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = u[static_cast<std::size_t>(i)];
  return v;
}

ActivationStats activation_stats(std::span<const double> act) {
  ActivationStats st;
  st.nodes = static_cast<long>(act.size());
  double tmax = 0, tmin = 1e300;
  for (double t : act)
    if (t >= 0) {
      ++st.activated;
      tmax = std::max(tmax, t);
      tmin = std::min(tmin, t);
    }
  if (st.activated) {
    st.first_ms = tmin;
    st.last_ms = tmax;
    st.total_ms = tmax - tmin;
  }
  return st;
}

}  // namespace proheart
