// Cardiac-cycle benchmark on the biventricular heart model that mesh-from-image makes from
// sample_data (scripts/bench/bench_cycle.sh builds it in the same run): one heartbeat (800 ms,
// the four phases per ventricle, Windkessel ejection) with simulate-heart's defaults, for each
// integrator x time step -> wall time, LV/RV EF, and the RMS error of the LV volume curve
// against a converged reference (Houbolt at a small step), plus the isovolumetric volume drift.
// Activation: the eikonal map of the Durrer-like sites with a 300 ms action potential, the same
// for every row, so the rows differ only in the mechanics' integration.
//
//   bench_cycle MODEL.h5 OUT.md "machine line" [CONFIG...]   (also writes OUT.csv)
//   CONFIG: scheme:dt[:corot] (e.g. houbolt:1 newmark:2 houbolt:1:corot); default: a sweep.

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "core/log.h"
#include "ep/eikonal.h"
#include "ep/sites.h"
#include "io/heart_model_io.h"
#include "mechanics/cycle.h"
#include "mechanics/scene.h"

using namespace proheart;

namespace {

struct Config {
  TimeScheme scheme = TimeScheme::houbolt;
  double dt = 1;
  bool corot = false;
  std::string name() const {
    std::ostringstream os;
    os << time_scheme_name(scheme) << " dt " << dt << (corot ? " corot" : "");
    return os.str();
  }
};

Config parse(const std::string& s) {
  Config c;
  std::istringstream is(s);
  std::string a, b, d;
  std::getline(is, a, ':');
  std::getline(is, b, ':');
  std::getline(is, d, ':');
  c.scheme = parse_time_scheme(a, "config");
  c.dt = std::stod(b);
  c.corot = d == "corot";
  return c;
}

/// LV volume (mm^3) of a run at the times `t` (linear interpolation of its per-step record).
double volume_at(const BeatResult& r, double t) {
  const auto& T = r.times_ms;
  auto it = std::lower_bound(T.begin(), T.end(), t);
  if (it == T.begin()) return r.lv_volume_mm3.front();
  if (it == T.end()) return r.lv_volume_mm3.back();
  const std::size_t k = static_cast<std::size_t>(it - T.begin());
  const double w = (t - T[k - 1]) / (T[k] - T[k - 1]);
  return (1 - w) * r.lv_volume_mm3[k - 1] + w * r.lv_volume_mm3[k];
}

/// Largest relative volume change within an isovolumetric phase of the LV.
double iso_drift(const BeatResult& r) {
  double worst = 0;
  for (std::size_t k = 1; k < r.times_ms.size(); ++k) {
    const auto ph = r.lv_phase[k];
    if (ph != CyclePhase::isovolumetric_contraction && ph != CyclePhase::isovolumetric_relaxation) continue;
    std::size_t s = k;
    while (s > 0 && r.lv_phase[s - 1] == ph) --s;
    worst = std::max(worst, std::abs(r.lv_volume_mm3[k] / r.lv_volume_mm3[s] - 1));
  }
  return worst;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: bench_cycle MODEL.h5 OUT.md [\"machine line\"] [scheme:dt[:corot] ...]\n";
    return 2;
  }
  const std::string model_path = argv[1], out = argv[2];
  const std::string machine = argc > 3 ? argv[3] : "";
  std::vector<Config> configs;
  for (int i = 4; i < argc; ++i) configs.push_back(parse(argv[i]));
  if (configs.empty())
    for (const char* c : {"houbolt:1:corot", "houbolt:2:corot", "houbolt:4:corot", "newmark:1:corot", "newmark:2:corot",
                          "houbolt:1"})
      configs.push_back(parse(c));
  set_log_level(std::getenv("BENCH_VERBOSE") ? LogLevel::debug : LogLevel::warn);
  const HeartModel model = read_heart_model(model_path);
  const TetMesh& mesh = model.mesh;

  // Activation: eikonal from the Durrer-like sites, APD 300 ms.
  EikonalParams ep;
  ep.cv_mm_per_ms = 0.6;
  ep.r = 0.25;
  ep.fibres = model.fibres;
  for (const auto& s : durrer_sites(mesh, model.surfaces, DurrerSiteParams{}, model_path))
    ep.sources.push_back({s.stimulus.nodes, s.stimulus.onset_ms});
  const auto act = eikonal_activation(mesh, ep, model_path);
  const DepolarisationIntervals iv = intervals_from_activation(act.activation_ms, 300.0);

  // BENCH_SCENE: a scene's JSON text to take the mechanics and cycle from (default: the defaults).
  const MechanicsScene defaults = parse_mechanics_scene(
      std::getenv("BENCH_SCENE") ? nlohmann::json::parse(std::getenv("BENCH_SCENE")) : nlohmann::json{{"mechanics", "active"}},
      "BENCH_SCENE");
  HeartGeometry heart;
  heart.mesh = &mesh;
  heart.surfaces = model.surfaces;
  heart.source = model_path;
  BeatSettings bs;
  bs.duration_ms = 800;
  bs.save_interval_ms = 0;
  bs.base_stiffness_kPa_per_mm = defaults.base_stiffness_kPa_per_mm;
  auto run = [&](const Config& c) {
    DynamicsParams dp = defaults.dynamics;
    dp.elasticity.fibres = model.fibres;
    dp.scheme = c.scheme;
    dp.dt_ms = c.dt;
    dp.corotational = c.corot;
    return run_beat(heart, dp, defaults.contraction, iv, defaults.cycle_params, bs);
  };
  // BENCH_REF: the reference configuration (default houbolt:0.25).
  const Config ref_cfg = parse(std::getenv("BENCH_REF") ? std::getenv("BENCH_REF") : "houbolt:0.25:corot");
  std::cerr << "reference: " << ref_cfg.name() << "\n";
  const BeatResult ref = run(ref_cfg);
  std::ostringstream md, csv;
  md << "# Cardiac cycle: integrator and time step against the volume curve's error\n\n"
     << machine << "\n\n"
     << "One heartbeat (800 ms) of the sample heart model (" << mesh.tet_count() << " tets, " << mesh.point_count()
     << " nodes, " << 3 * mesh.point_count()
     << " dofs) made by mesh-from-image in the same run, with simulate-heart's mechanics defaults "
        "(sigma0 "
     << defaults.contraction.sigma0_kPa << " kPa, E " << defaults.dynamics.elasticity.material.E_along_kPa << "/"
     << defaults.dynamics.elasticity.material.E_across_kPa
     << " kPa, valves, Windkessel ejection, preload); activation: eikonal (Durrer-like sites) + 300 ms APD. "
        "Reference: "
     << ref_cfg.name() << " (LV EF " << ref.lv_ef_percent << " %, RV EF " << ref.rv_ef_percent << " %, "
     << ref.wall_ms / 1000 << " s). Error: RMS of the LV volume curve against the reference at the reference's "
        "steps (mL), and |EF - EF_ref|.\n\n"
     << "| integrator | dt (ms) | steps | wall (s) | LV EF (%) | RV EF (%) | LV volume RMS error (mL) | |EF error| "
        "(points) | isovolumetric drift (%) |\n|---|---|---|---|---|---|---|---|---|\n";
  csv << "integrator,dt_ms,corotational,steps,wall_s,lv_ef,rv_ef,rms_ml,ef_error,iso_drift_percent\n";
  for (const auto& c : configs) {
    BeatResult r;
    try {
      r = run(c);
    } catch (const std::exception& e) {
      md << "| " << time_scheme_name(c.scheme) << (c.corot ? " (corotational)" : "") << " | " << c.dt
         << " | failed: " << e.what() << " ||||||\n";
      std::fprintf(stderr, "%s failed: %s\n", c.name().c_str(), e.what());
      continue;
    }
    double se = 0;
    for (std::size_t k = 0; k < ref.times_ms.size(); ++k) {
      const double d = volume_at(r, ref.times_ms[k]) - ref.lv_volume_mm3[k];
      se += d * d;
    }
    const double rms_ml = std::sqrt(se / static_cast<double>(ref.times_ms.size())) / 1000;
    char line[512];
    std::snprintf(line, sizeof line, "| %s%s | %g | %ld | %.2f | %.2f | %.2f | %.3f | %.2f | %.3f |\n",
                  time_scheme_name(c.scheme).c_str(), c.corot ? " (corotational)" : "", c.dt, r.steps,
                  r.wall_ms / 1000, r.lv_ef_percent, r.rv_ef_percent, rms_ml,
                  std::abs(r.lv_ef_percent - ref.lv_ef_percent), 100 * iso_drift(r));
    md << line;
    std::fprintf(stderr, "%s", line);
    csv << time_scheme_name(c.scheme) << "," << c.dt << "," << c.corot << "," << r.steps << "," << r.wall_ms / 1000
        << "," << r.lv_ef_percent << "," << r.rv_ef_percent << "," << rms_ml << ","
        << std::abs(r.lv_ef_percent - ref.lv_ef_percent) << "," << 100 * iso_drift(r) << "\n";
  }
  md << "\nPhase transitions of the reference (ms): ";
  for (const auto& [t, what] : ref.transitions) md << what << " " << t << "; ";
  md << "\n";
  std::ofstream(out) << md.str();
  std::string csv_path = out.substr(0, out.size() - 3) + ".csv";
  std::ofstream(csv_path) << csv.str();
  return 0;
}
