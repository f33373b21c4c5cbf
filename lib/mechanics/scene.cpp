#include "mechanics/scene.h"

#include "core/hdf5.h"

#include <algorithm>
#include <sstream>

#include "core/error.h"
#include "core/log.h"
#include "core/scene_json.h"
#include "ep/sites.h"

namespace proheart {

std::string mechanics_model_name(MechanicsModel m) {
  switch (m) {
    case MechanicsModel::none: return "none";
    case MechanicsModel::passive: return "passive";
    case MechanicsModel::active: return "active";
  }
  return "?";
}

const std::set<std::string>& mechanics_scene_keys() {
  static const std::set<std::string> keys{"mechanics", "cycle"};
  return keys;
}

DynamicsParams heart_dynamics_defaults() {
  DynamicsParams d;
  d.elasticity.material.E_along_kPa = 100.0;
  d.elasticity.material.E_across_kPa = 50.0;
  d.corotational = true;
  // The cusps of a coarse mesh's RV cavity (tets with all four nodes on rv_endo, where the
  // crescent's two walls meet at the insertion lines) open like a crack tip under pressure and
  // contraction: on the sample heart up to 10 of its 35,420 tets (2.8e-4) invert for a while
  // and recover. More than that stops the run: the seed's law without length dependence at
  // sigma0 70 kPa crushes well-shaped tets at the apex, 53 at once.
  d.max_inverted_fraction = 5e-4;
  d.length_dependence = 1.45;
  return d;
}

namespace {

MechanicsModel parse_model(const std::string& s) {
  if (s == "passive") return MechanicsModel::passive;
  if (s == "active") return MechanicsModel::active;
  return MechanicsModel::none;
}

void parse_circuit(const nlohmann::json& o, VentricleCircuit& c, const std::string& src, const std::string& path) {
  check_keys(o, {"atrial_mmHg", "arterial_mmHg", "windkessel", "resistance_mmHg_s_per_mL", "compliance_mL_per_mmHg",
                 "impedance_mmHg_s_per_mL"},
             src, path);
  // Scene units are the clinical ones; the library works in kPa, ms, mm^3:
  // 1 mmHg s/mL = 0.133322 kPa * 1000 ms / 1000 mm^3; 1 mL/mmHg = 1000 mm^3 / 0.133322 kPa.
  c.atrial_kPa = kPaPerMmHg * scene_number(o, "atrial_mmHg", c.atrial_kPa / kPaPerMmHg, src, path,
                                           SceneRange::non_negative(1000));
  c.arterial_kPa = kPaPerMmHg * scene_number(o, "arterial_mmHg", c.arterial_kPa / kPaPerMmHg, src, path,
                                             SceneRange::positive(1000));
  PROHEART_REQUIRE(c.arterial_kPa > c.atrial_kPa, src, scene_key_path(path, "arterial_mmHg"),
                   "must exceed atrial_mmHg (" << c.atrial_kPa / kPaPerMmHg << ")");
  c.windkessel = scene_bool(o, "windkessel", c.windkessel, src, path);
  c.resistance_kPa_ms_per_mm3 = kPaPerMmHg * scene_number(o, "resistance_mmHg_s_per_mL",
                                                          c.resistance_kPa_ms_per_mm3 / kPaPerMmHg, src, path,
                                                          SceneRange::positive(1e3));
  c.compliance_mm3_per_kPa = 1000.0 / kPaPerMmHg * scene_number(o, "compliance_mL_per_mmHg",
                                                                c.compliance_mm3_per_kPa * kPaPerMmHg / 1000.0, src,
                                                                path, SceneRange::positive(1e3));
  c.impedance_kPa_ms_per_mm3 = kPaPerMmHg * scene_number(o, "impedance_mmHg_s_per_mL",
                                                         c.impedance_kPa_ms_per_mm3 / kPaPerMmHg, src, path,
                                                         SceneRange::non_negative(1e3));
}

}  // namespace

MechanicsScene parse_mechanics_scene(const nlohmann::json& scene, const std::string& src) {
  MechanicsScene m;
  PROHEART_REQUIRE(scene.is_object(), src, "", "expected a JSON object");
  // "mechanics": a string or an object.
  nlohmann::json mo = nlohmann::json::object();
  if (scene.contains("mechanics")) {
    const auto& v = scene["mechanics"];
    if (v.is_string()) {
      mo["model"] = v;
    } else {
      PROHEART_REQUIRE(v.is_object(), src, "mechanics",
                       "expected \"none\", \"passive\", \"active\" or an object with \"model\" and the mechanics keys");
      mo = v;
      if (!mo.contains("model")) mo["model"] = "active";
    }
  }
  const std::string P = "mechanics";
  check_keys(mo, {"model", "integrator", "dt_ms", "corotational", "E_along_kPa", "E_across_kPa", "nu_along",
                  "nu_across", "G_along_kPa", "density_mg_per_mm3", "rayleigh_alpha_per_ms", "rayleigh_beta_ms",
                  "base_stiffness_kPa_per_mm", "sigma0_kPa", "length_dependence", "max_inverted_fraction", "k_atp_per_ms", "k_rs_per_ms", "target_ef_percent",
                  "contractility"},
             src, P);
  m.model = parse_model(scene_string(mo, "model", "none", src, P, {"none", "passive", "active"}));
  auto& d = m.dynamics;
  d.scheme = parse_time_scheme(scene_string(mo, "integrator", "houbolt", src, P, {"houbolt", "newmark"}), src);
  d.dt_ms = scene_number(mo, "dt_ms", d.dt_ms, src, P, SceneRange::positive(100));
  d.corotational = scene_bool(mo, "corotational", d.corotational, src, P);
  d.max_inverted_fraction = scene_number(mo, "max_inverted_fraction", d.max_inverted_fraction, src, P,
                                         SceneRange::closed(0, 0.01));
  d.length_dependence = scene_number(mo, "length_dependence", d.length_dependence, src, P, SceneRange::non_negative(10));
  auto& mat = d.elasticity.material;
  mat.E_along_kPa = scene_number(mo, "E_along_kPa", mat.E_along_kPa, src, P, SceneRange::positive(1e7));
  mat.E_across_kPa = scene_number(mo, "E_across_kPa", mat.E_across_kPa, src, P, SceneRange::positive(1e7));
  const SceneRange poisson{0.0, 0.5, false, true};
  mat.nu_along = scene_number(mo, "nu_along", mat.nu_along, src, P, poisson);
  mat.nu_across = scene_number(mo, "nu_across", mat.nu_across, src, P, poisson);
  mat.G_along_kPa = scene_number(mo, "G_along_kPa", mat.G_along_kPa, src, P, SceneRange::non_negative(1e7));
  (void)elasticity_matrix_fibre_frame(mat, src);  // an unstable combination is an InputError here
  d.density_mg_per_mm3 = scene_number(mo, "density_mg_per_mm3", d.density_mg_per_mm3, src, P, SceneRange::positive(100));
  d.rayleigh_alpha_per_ms = scene_number(mo, "rayleigh_alpha_per_ms", d.rayleigh_alpha_per_ms, src, P,
                                         SceneRange::non_negative(1e3));
  d.rayleigh_beta_ms = scene_number(mo, "rayleigh_beta_ms", d.rayleigh_beta_ms, src, P, SceneRange::non_negative(1e4));
  m.base_stiffness_kPa_per_mm = scene_number(mo, "base_stiffness_kPa_per_mm", m.base_stiffness_kPa_per_mm, src, P,
                                             SceneRange::non_negative(1e6));
  auto& c = m.contraction;
  c.sigma0_kPa = scene_number(mo, "sigma0_kPa", c.sigma0_kPa, src, P, SceneRange::non_negative(1e5));
  c.k_atp_per_ms = scene_number(mo, "k_atp_per_ms", c.k_atp_per_ms, src, P, SceneRange::positive(100));
  c.k_rs_per_ms = scene_number(mo, "k_rs_per_ms", c.k_rs_per_ms, src, P, SceneRange::positive(100));
  m.target_ef_percent = scene_optional_number(mo, "target_ef_percent", src, P, {0.0, 100.0, true, true});
  const auto& regions = scene_array(mo, "contractility", src, P);
  for (std::size_t i = 0; i < regions.size(); ++i) {
    ContractilityRegion r;
    r.path = scene_index_path(scene_key_path(P, "contractility"), i);
    const auto& o = regions[i];
    check_keys(o, {"labels", "aha", "center", "radius_mm", "factor"}, src, r.path);
    r.labels = scene_int_list(o, "labels", src, r.path);
    r.aha = scene_int_list(o, "aha", src, r.path, 1, 17);
    r.sphere = o.contains("center");
    if (r.sphere) {
      r.center_mm = scene_vec3(o, "center", src, r.path);
      r.radius_mm = scene_number(o, "radius_mm", 10, src, r.path, SceneRange::positive());
    }
    PROHEART_REQUIRE(int(!r.labels.empty()) + int(!r.aha.empty()) + int(r.sphere) == 1, src, r.path,
                     "give exactly one of labels, aha or center (+ radius_mm)");
    PROHEART_REQUIRE(o.contains("factor"), src, scene_key_path(r.path, "factor"), "required (>= 0)");
    r.factor = scene_number(o, "factor", 1, src, r.path, SceneRange::non_negative(100));
    m.contractility.push_back(r);
  }
  // "cycle": a bool or an object; on by default with mechanics.
  const bool has_mech = m.model != MechanicsModel::none;
  nlohmann::json co = nlohmann::json::object();
  m.cycle = has_mech;
  if (scene.contains("cycle")) {
    const auto& v = scene["cycle"];
    if (v.is_boolean()) {
      m.cycle = v.get<bool>();
    } else {
      PROHEART_REQUIRE(v.is_object(), src, "cycle", "expected true, false or an object");
      co = v;
      m.cycle = true;
    }
    PROHEART_REQUIRE(!m.cycle || has_mech, src, "cycle",
                     "a cardiac cycle needs mechanics (\"mechanics\": \"active\" or \"passive\")");
  }
  check_keys(co, {"mode", "preload", "schedule_ms", "flow_tolerance_mL_per_s", "valve_load", "lv", "rv"}, src, "cycle");
  auto& cp = m.cycle_params;
  cp.mode = scene_string(co, "mode", "valves", src, "cycle", {"valves", "schedule"}) == "schedule"
                ? CycleParams::Mode::schedule
                : CycleParams::Mode::valves;
  cp.preload = scene_bool(co, "preload", cp.preload, src, "cycle");
  cp.valve_load = scene_string(co, "valve_load", cp.valve_load == CycleParams::ValveLoad::annulus ? "annulus" : "endocardium",
                               src, "cycle", {"annulus", "endocardium"}) == "annulus"
                      ? CycleParams::ValveLoad::annulus
                      : CycleParams::ValveLoad::endocardium;
  if (co.contains("schedule_ms")) {
    const auto& a = co["schedule_ms"];
    PROHEART_REQUIRE(a.is_array() && a.size() == 4, src, "cycle.schedule_ms",
                     "expected 4 times (ms): isovolumetric contraction, ejection, isovolumetric relaxation, filling");
    for (std::size_t k = 0; k < 4; ++k) {
      PROHEART_REQUIRE(a[k].is_number() && std::isfinite(a[k].get<double>()) && a[k].get<double>() >= 0, src,
                       scene_index_path("cycle.schedule_ms", k), "expected a time >= 0 (ms)");
      cp.schedule_ms[k] = a[k].get<double>();
      PROHEART_REQUIRE(k == 0 || cp.schedule_ms[k] > cp.schedule_ms[k - 1], src,
                       scene_index_path("cycle.schedule_ms", k), "the phase start times must increase");
    }
  }
  // mL/s = 1000 mm^3 / 1000 ms = mm^3/ms.
  cp.flow_tolerance_mm3_per_ms = scene_number(co, "flow_tolerance_mL_per_s", cp.flow_tolerance_mm3_per_ms, src,
                                              "cycle", SceneRange::non_negative(1e4));
  parse_circuit(scene_object(co, "lv", src, "cycle"), cp.lv, src, "cycle.lv");
  parse_circuit(scene_object(co, "rv", src, "cycle"), cp.rv, src, "cycle.rv");
  PROHEART_REQUIRE(!m.target_ef_percent || (m.model == MechanicsModel::active && m.cycle), src,
                   "mechanics.target_ef_percent", "calibrating sigma0 to an EF needs active mechanics and the cycle");
  return m;
}

std::vector<double> contractility_scale(const MechanicsScene& scene, const TetMesh& mesh,
                                        const std::vector<int>& labels, const std::vector<int>& aha,
                                        const std::string& model_source, std::vector<std::string>* built) {
  if (scene.contractility.empty()) return {};
  const auto m = static_cast<std::size_t>(mesh.tet_count());
  std::vector<double> scale(m, 1.0);
  for (const auto& r : scene.contractility) {
    std::vector<int> tets;
    if (!r.labels.empty()) {
      PROHEART_REQUIRE(labels.size() == m, model_source, "labels",
                       "the scene's " << r.path << " selects atlas zones but the model has none (label-mesh --atlas)");
      tets = tets_with_labels(labels, r.labels);
    } else if (!r.aha.empty()) {
      PROHEART_REQUIRE(aha.size() == m, model_source, "aha",
                       "the scene's " << r.path << " selects AHA segments but the model has none (label-mesh)");
      tets = tets_with_labels(aha, r.aha);
    } else {
      tets = tets_in_sphere(mesh, r.center_mm, r.radius_mm);
    }
    PROHEART_REQUIRE(!tets.empty(), "scene", r.path, "selects no tet");
    for (int t : tets) scale[static_cast<std::size_t>(t)] = r.factor;
    if (built)
      built->push_back("contractility x" + std::to_string(r.factor) + " on " + std::to_string(tets.size()) +
                       " tets (" + r.path + ")");
  }
  return scale;
}

}  // namespace proheart

namespace proheart {

MechanicsRun run_mechanics_scene(const MechanicsScene& scene, const HeartGeometry& heart, const Points& fibres,
                                 const std::vector<int>& labels, const std::vector<int>& aha,
                                 const DepolarisationIntervals& intervals, double duration_ms,
                                 double save_interval_ms, const std::function<void(const BeatFrame&)>& frame,
                                 const Checkpointing<MechanicsState>& ck) {
  PROHEART_REQUIRE(scene.model != MechanicsModel::none, "scene", "mechanics", "no mechanics to run");
  const TetMesh& mesh = *heart.mesh;
  PROHEART_REQUIRE(fibres.rows() == mesh.tet_count(), heart.source, "fibres",
                   "the scene's mechanics need fibres (one per tet: map-fibres makes them) for the transversely "
                   "isotropic material and the contraction");
  MechanicsRun run;
  DynamicsParams dp = scene.dynamics;
  dp.elasticity.fibres = fibres;
  ContractionParams cp = scene.contraction;
  const bool active = scene.model == MechanicsModel::active;
  if (active) cp.tet_scale = contractility_scale(scene, mesh, labels, aha, heart.source, &run.built);
  BeatSettings bs;
  bs.duration_ms = duration_ms;
  bs.save_interval_ms = save_interval_ms;
  bs.cycle = scene.cycle;
  bs.active = active;
  bs.base_stiffness_kPa_per_mm = scene.base_stiffness_kPa_per_mm;
  bs.progress = true;
  const auto& m = dp.elasticity.material;
  std::ostringstream mat;
  mat << "material: transversely isotropic, E " << m.E_along_kPa << " / " << m.E_across_kPa << " kPa along / across, nu "
      << m.nu_along << " / " << m.nu_across << (dp.corotational ? ", corotational" : ", linear");
  run.built.insert(run.built.begin(), mat.str());
  run.built.push_back(std::string("integrator ") + time_scheme_name(dp.scheme) + ", dt " + std::to_string(dp.dt_ms) + " ms");
  run.built.push_back(active ? "contraction: " + intervals.source : std::string("passive (no contraction)"));
  if (scene.cycle)
    run.built.push_back(std::string("cardiac cycle: ") +
                        (scene.cycle_params.mode == CycleParams::Mode::valves ? "valves (pressure and flow)" : "schedule") +
                        (scene.cycle_params.lv.windkessel ? ", Windkessel ejection" : ", constant arterial pressure"));
  nlohmann::json calib;
  const MechanicsState* resume = ck.resume;
  if (scene.target_ef_percent && resume && resume->calibrated) {
    cp.sigma0_kPa = resume->sigma0_kPa;
    calib = resume->calibration;
    run.built.insert(run.built.end(), resume->calibration_built.begin(), resume->calibration_built.end());
    PROHEART_INFO("mechanics: sigma0 " << cp.sigma0_kPa << " kPa from the checkpoint's calibration");
  } else if (scene.target_ef_percent) {
    double ef = 0;
    int runs = 0;
    cp.sigma0_kPa = calibrate_sigma0(heart, dp, cp, intervals, scene.cycle_params, bs, *scene.target_ef_percent, 0.5, &ef,
                                     &runs);
    calib = {{"target_ef_percent", *scene.target_ef_percent}, {"ef_percent", ef}, {"runs", runs},
             {"sigma0_kPa", cp.sigma0_kPa}};
    run.built.push_back("sigma0 calibrated to LV EF " + std::to_string(*scene.target_ef_percent) + " %: " +
                        std::to_string(cp.sigma0_kPa) + " kPa in " + std::to_string(runs) + " runs");
  }
  MechanicsState ms;
  ms.calibrated = scene.target_ef_percent.has_value();
  ms.sigma0_kPa = cp.sigma0_kPa;
  ms.calibration = calib;
  if (ms.calibrated) ms.calibration_built = {run.built.back()};
  if (ck.enabled() && ms.calibrated && !(resume && resume->calibrated)) ck.save(ms);  // the calibration is not redone
  if (ck.enabled()) {
    bs.checkpointing.interval_ms = ck.interval_ms;
    bs.checkpointing.save = [&](const BeatState& b) {
      ms.beat = b;
      ck.save(ms);
      ms.beat.reset();
    };
  }
  if (resume && resume->beat) bs.checkpointing.resume = &*resume->beat;
  run.sigma0_kPa = active ? cp.sigma0_kPa : 0.0;
  run.beat = run_beat(heart, dp, cp, intervals, scene.cycle_params, bs, frame);
  const BeatResult& b = run.beat;
  run.built.push_back(b.describe);
  auto peak = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); };
  auto lo = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); };
  nlohmann::json s = {{"model", mechanics_model_name(scene.model)},
                      {"integrator", time_scheme_name(dp.scheme)},
                      {"dt_ms", dp.dt_ms},
                      {"corotational", dp.corotational},
                      {"sigma0_kPa", run.sigma0_kPa},
                      {"steps", b.steps},
                      {"factorisations", b.factorisations},
                      {"wall_ms", b.wall_ms},
                      {"activation", active ? intervals.source : "none"},
                      {"steps_with_inverted_tets", b.steps_with_inverted_tets},
                      {"max_inverted_tets", b.max_inverted_tets}};
  if (!calib.empty()) s["calibration"] = calib;
  if (scene.cycle) {
    s["lv"] = {{"edv_mL", peak(b.lv_volume_mm3) / 1000}, {"esv_mL", lo(b.lv_volume_mm3) / 1000},
               {"ef_percent", b.lv_ef_percent}, {"peak_pressure_mmHg", peak(b.lv_pressure_kPa) / kPaPerMmHg}};
    if (!b.rv_volume_mm3.empty())
      s["rv"] = {{"edv_mL", peak(b.rv_volume_mm3) / 1000}, {"esv_mL", lo(b.rv_volume_mm3) / 1000},
                 {"ef_percent", b.rv_ef_percent}, {"peak_pressure_mmHg", peak(b.rv_pressure_kPa) / kPaPerMmHg}};
    nlohmann::json tr = nlohmann::json::array();
    for (const auto& [t, what] : b.transitions) tr.push_back({{"time_ms", t}, {"phase", what}});
    s["transitions"] = tr;
  }
  run.summary = s;
  return run;
}

void write_mechanics_state(h5::File& f, const std::string& g, const MechanicsState& s) {
  f.create_group(g);
  f.write_attribute(g, "calibrated", static_cast<std::int64_t>(s.calibrated));
  f.write_attribute(g, "sigma0_kPa", s.sigma0_kPa);
  f.write_attribute(g, "calibration", s.calibration.dump());
  f.write_attribute(g, "calibration_built", nlohmann::json(s.calibration_built).dump());
  if (s.beat) write_beat_state(f, g + "/beat", *s.beat);
}

MechanicsState read_mechanics_state(const h5::File& f, const std::string& g, Eigen::Index n, Eigen::Index m) {
  PROHEART_REQUIRE(f.is_group(g), f.name(), g, "missing group: not a checkpoint of a run with mechanics");
  MechanicsState s;
  s.calibrated = f.read_int_attribute(g, "calibrated") != 0;
  s.sigma0_kPa = f.read_double_attribute(g, "sigma0_kPa");
  try {
    s.calibration = nlohmann::json::parse(f.read_string_attribute(g, "calibration"));
    s.calibration_built = nlohmann::json::parse(f.read_string_attribute(g, "calibration_built")).get<std::vector<std::string>>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(f.name(), g + "/@calibration", std::string("invalid: ") + e.what());
  }
  if (f.is_group(g + "/beat")) s.beat = read_beat_state(f, g + "/beat", n, m);
  return s;
}

nlohmann::json beat_record_json(const BeatResult& b) {
  auto scaled = [](const std::vector<double>& v, double f) {
    std::vector<double> o(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) o[i] = v[i] * f;
    return o;
  };
  auto phases = [](const std::vector<CyclePhase>& v) {
    std::vector<std::string> o;
    for (auto p : v) o.push_back(phase_name(p));
    return o;
  };
  nlohmann::json j = {{"times_ms", b.times_ms},
                      {"lv_volume_mL", scaled(b.lv_volume_mm3, 1e-3)},
                      {"lv_pressure_mmHg", scaled(b.lv_pressure_kPa, 1 / kPaPerMmHg)},
                      {"lv_arterial_mmHg", scaled(b.lv_arterial_kPa, 1 / kPaPerMmHg)},
                      {"lv_phase", phases(b.lv_phase)}};
  if (!b.rv_volume_mm3.empty()) {
    j["rv_volume_mL"] = scaled(b.rv_volume_mm3, 1e-3);
    j["rv_pressure_mmHg"] = scaled(b.rv_pressure_kPa, 1 / kPaPerMmHg);
    j["rv_arterial_mmHg"] = scaled(b.rv_arterial_kPa, 1 / kPaPerMmHg);
    j["rv_phase"] = phases(b.rv_phase);
  }
  return j;
}

}  // namespace proheart
