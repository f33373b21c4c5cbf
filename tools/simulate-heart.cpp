// simulate-heart: electrophysiology of a heart model (Aliev-Panfilov monodomain or eikonal
// activation) as described by a scene file; writes activation, repolarisation and APD maps and
// u(t) as a time series (.h5 + .xdmf, ParaView) and a summary.json.
//
// Sample runs:
//   simulate-heart heart.h5 --scene beat.json --out run/
//   simulate-heart heart.h5 --scene eikonal.json --out run-eik/ -v
//
// Scene (JSON; every key optional, unknown keys are an error; the schema, its units, defaults and
// validation live in lib/ep/scene.h):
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

#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "core/scene_json.h"
#include "ep/eikonal.h"
#include "ep/monodomain.h"
#include "ep/scene.h"
#include "io/heart_model_io.h"
#include "io/time_series.h"
#include "tool_main.h"

using namespace proheart;
using nlohmann::json;

int main(int argc, char** argv) {
  CLI::App app{"Electrophysiology of a heart model (Aliev-Panfilov or eikonal) from a scene file"};
  std::string model_path, scene_path, out_dir;
  app.add_option("model", model_path, "Heart model (.h5 or .xdmf)")->required()->check(CLI::ExistingFile);
  app.add_option("--scene", scene_path, "Scene (JSON): EP model, scheme, stimuli, pathologies, outputs")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", out_dir, "Output folder (created)")->required();
  return tool_main(app, argc, argv, [&] {
    // 1. Scene: read and validated whole before anything is written.
    const EpScene scene = parse_ep_scene(load_scene_json(scene_path), scene_path);
    PROHEART_DEBUG("scene: " << scene.json.dump());

    // 2. Model and outputs.
    std::filesystem::create_directories(out_dir);
    const std::filesystem::path out_h5 = std::filesystem::path(out_dir) / "ep.h5";
    const std::filesystem::path out_json = std::filesystem::path(out_dir) / "summary.json";
    require_not_an_input(out_h5, {model_path, scene_path});
    require_not_an_input(out_json, {model_path, scene_path});
    HeartModel model = read_heart_model(model_path);
    const TetMesh& mesh = model.mesh;
    PROHEART_INFO("read " << model_path << ": " << mesh.point_count() << " nodes, " << mesh.tet_count() << " tets");
    if (scene.ep_model == EpModelKind::none) {
      std::cout << "simulate-heart: ep_model none: nothing built, nothing written\n";
      return 0;
    }

    // 3. What the scene builds on this model: parameters, stimuli, pathologies, calibration.
    const EpSetup setup = build_ep_setup(scene, mesh, model.surfaces, model.labels, model.fibres, model_path);
    json summary = ep_setup_summary(setup);

    // 4. Run and write.
    Eigen::VectorXd act(mesh.point_count()), rep = Eigen::VectorXd::Constant(mesh.point_count(), -1),
        apd = Eigen::VectorXd::Constant(mesh.point_count(), -1);
    TetMesh out_mesh = mesh;
    std::unique_ptr<TimeSeriesWriter> writer;
    json meta = {{"tool", "simulate-heart"}, {"model", model_path}, {"scene", scene.json},
                 {"units", {{"time", "ms"}, {"V", "mV"}, {"u", "dimensionless"}}}};
    if (scene.ep_model == EpModelKind::eikonal) {
      PROHEART_INFO("built: eikonal activation (fast marching, anisotropic), " << setup.stimuli.built.size()
                                                                                << " sites/pathologies");
      const auto R = eikonal_activation(mesh, setup.eikonal, model_path);
      for (Eigen::Index i = 0; i < act.size(); ++i) act[i] = R.activation_ms[i];
      summary["wall_ms"] = R.wall_ms;
      writer = std::make_unique<TimeSeriesWriter>(out_h5, out_mesh, meta);
      TimeStep st;
      st.time_ms = 0;
      st.point_fields["activation_time_ms"] = act;
      writer->append(st);
    } else {
      const MonodomainParams& mp = setup.monodomain;
      const MonodomainSolver solver(mesh, mp, model_path);
      PROHEART_INFO("built: aliev-panfilov monodomain: " << solver.describe());
      EpRunSettings rs = setup.run;
      rs.progress = true;
      const EpResult R = solver.run(rs);
      for (Eigen::Index i = 0; i < act.size(); ++i) {
        act[i] = R.activation_ms[i];
        rep[i] = R.repolarisation_ms[i];
        apd[i] = R.apd_ms[i];
      }
      summary["steps"] = R.steps;
      summary["wall_ms"] = R.wall_ms;
      meta["summary_partial"] = summary;
      writer = std::make_unique<TimeSeriesWriter>(out_h5, out_mesh, meta);
      for (std::size_t f = 0; f < R.frames_u.size(); ++f) {
        TimeStep st;
        st.time_ms = R.frame_times_ms[f];
        const Eigen::VectorXd u = frame_vector(R.frames_u[f]);
        st.point_fields["u"] = u;
        st.point_fields["V_mV"] = u_to_mV(u, mp.units);
        writer->append(st);
      }
      if (R.frames_u.empty()) {
        TimeStep st;
        st.point_fields["activation_time_ms"] = act;
        writer->append(st);
      }
    }
    const ActivationStats stats = activation_stats(std::span<const double>(act.data(), static_cast<std::size_t>(act.size())));
    summary["activated_nodes"] = stats.activated;
    summary["nodes"] = mesh.point_count();
    summary["total_activation_time_ms"] = stats.total_ms;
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
    std::cout << "simulate-heart: " << ep_model_name(scene.ep_model);
    if (scene.ep_model == EpModelKind::eikonal)
      std::cout << ", CV " << setup.cv_mm_per_ms << " / " << setup.cv_across_mm_per_ms << " mm/ms along / across: ";
    else
      std::cout << " " << summary.value("scheme", std::string()) << ", dt " << scene.dt_ms << " ms, "
                << setup.ms_per_unit << " ms/unit, d0 " << summary.value("d0_mm2_per_unit", 0.0) << " mm^2/unit, r "
                << summary.value("r", 0.0) << ", CV target " << setup.cv_mm_per_ms << " / "
                << setup.cv_across_mm_per_ms << " mm/ms: ";
    std::cout << stats.activated << "/" << mesh.point_count() << " nodes activated, total activation time "
              << summary["total_activation_time_ms"].get<double>() << " ms -> " << out_h5.string() << '\n';
    return 0;
  });
}
