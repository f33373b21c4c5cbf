// segment-sequence: the pro-active deformable model on a 4D image sequence (Sermesant's thesis,
// section 6). A heart model placed at end-diastole (frame 0; e.g. mesh-from-image on the ED
// frame or its label) is moved through the sequence by image forces and, in the pro-active
// model, by its own electromechanical contraction (lib/segmentation/segment.h).
//
//   1. read the model (.h5) and the sequence (4D NIfTI: frame times from pixdim[4]; .h5; or a
//      DICOM cine folder); with --ed-frame K the cycle is turned to start at frame K (its ED)
//   2. read the parameters (--params JSON: image forces per region, dt, sigma0, ...); frame
//      times from the sequence or --frame-interval-ms
//   3. segment: passive | proactive | model-only, a progress line on stderr
//   4. write OUT/series.h5 + series.xdmf (displacement at every frame time: heart-report's input),
//      OUT/volumes.csv (time, LV/RV volume mL, mean active stress, force confidence, wall time),
//      OUT/summary.json (model, parameters, intensities, ES time, time per frame),
//      OUT/surfaces/frame_NNN_<surface>.vtp (the model's tagged surfaces at each frame)
// Everything is computed before the first file is written; each file is written atomically.
// Long runs: --checkpoint-interval-ms T saves the state to OUT/checkpoint.h5 at the end of a
// frame every T ms of sequence time, and --resume goes on from it after a kill (io/run_checkpoint.h).
//
// Sample runs:
//   make-phantom -o cine --modality mri --spacing 3 3 8 --frames 6 --snr 25 --seed 3 --no-surfaces
//   mesh-from-image sample_data/static/labels.nii.gz --labels 1 --decimate-faces 3000 --cell-size 6
//       --facet-size 6 --facet-distance 1 -o m                        (a coarse heart, ~7k tets)
//   segment-sequence m/heart.h5 cine/image.nii.gz -o seg
//   segment-sequence m/heart.h5 cine/image.nii.gz -o seg-passive --model passive --no-surfaces
//       --params sample_data/scenes/segment_regions.json     (the RV endocardium's forces off)
//   heart-report m/heart.h5 seg/series.h5 -o seg/report --truth cine/truth.json
//   segment-sequence lv.h5 SCD0000301_4d.nii.gz -o sb --ed-frame 19   (not run: Sunnybrook, ED is the last phase)
//
// Exit status: 0 done, 2 bad input (named file and field), 3 numerical failure.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "core/output_set.h"
#include "image/cine.h"
#include "image/image_io.h"
#include "io/heart_model_io.h"
#include "io/report.h"
#include "io/run_checkpoint.h"
#include "io/time_series.h"
#include "segmentation/segment.h"
#include "surface/surface_io.h"
#include "cli.h"

namespace fs = std::filesystem;
using namespace proheart;

namespace {

nlohmann::json read_params_file(const std::string& path) {
  std::ifstream in(path);
  PROHEART_REQUIRE(in, path, "", "cannot open the parameter file");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, "", std::string("not valid JSON: ") + e.what());
  }
}

// A surface of the model at displacement D, compacted to its own vertices.
TriMesh moved_surface(const Points& X, const Points& D, const Triangles& T) {
  std::vector<int> map(static_cast<std::size_t>(X.rows()), -1);
  TriMesh m;
  m.F.resize(T.rows(), 3);
  std::vector<int> used;
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int v = 0; v < 3; ++v) {
      int& id = map[static_cast<std::size_t>(T(t, v))];
      if (id < 0) {
        id = static_cast<int>(used.size());
        used.push_back(T(t, v));
      }
      m.F(t, v) = id;
    }
  m.V.resize(static_cast<Eigen::Index>(used.size()), 3);
  for (std::size_t i = 0; i < used.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = X.row(used[i]) + D.row(used[i]);
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool{"segment-sequence", "Segments a 4D image sequence with a heart model: image forces + (pro-active) electromechanics"};
  std::string model_path, seq_path, out_dir, params_path, model_name = "proactive";
  bool no_surfaces = false;
  tool.input("model", model_path, "Heart model (.h5) placed at the sequence's ED frame (--ed-frame)");
  tool.input("sequence", seq_path,
             "4D sequence (.nii/.nii.gz with pixdim[4], .h5 with times, or a DICOM cine folder: times from TriggerTime)");
  tool.output(out_dir, "Output folder (created)");
  tool.option("--model", model_name, "Internal energy: passive, proactive or model-only")
      ->check(CLI::IsMember({"passive", "proactive", "model-only"}));
  tool.option("--params", params_path, "Parameters (JSON): image forces per region, dt_ms, sigma0_kPa, ...");
  tool.flag("--no-surfaces", no_surfaces, "Do not write the per-frame surfaces (VTP)");
  double frame_interval_ms = 0;
  tool.option("--frame-interval-ms", frame_interval_ms,
              "Frame k at k * this (ms), instead of the sequence's own times (a NIfTI without pixdim[4]); 0 = theirs")
      ->check(CLI::Range(0.0, 1e6));

  int ed_frame = 0;
  double period_ms = 0;
  tool.option("--ed-frame", ed_frame,
              "Frame (0-based) of end-diastole, where the model is placed: the cycle is turned to start there")
      ->check(CLI::Range(0, 1 << 20));
  tool.option("--period-ms", period_ms,
              "Cycle period (ms) for --ed-frame (0: the last frame time + the median frame interval)")
      ->check(CLI::Range(0.0, 1e6));

  CheckpointOptions ckpt;
  tool.checkpointing(ckpt.interval_ms, ckpt.resume, "sequence", "the same model, sequence and parameters");

  return tool.run(argc, argv, [&] {
    // 1-2. Inputs, parameters and outputs checked before any work.
    SegmentationParams p;
    p.model = parse_segmentation_model(model_name, "--model");
    nlohmann::json params_json = nlohmann::json::object();
    if (!params_path.empty()) {
      params_json = read_params_file(params_path);
      segmentation_params_from_json(params_json, p, params_path);
    }
    p.progress = true;
    const fs::path dir(out_dir);
    const fs::path series_h5 = dir / "series.h5", csv = dir / "volumes.csv", summary_json = dir / "summary.json";
    for (const auto& f : {series_h5, dir / "series.xdmf", csv, summary_json})
      require_not_an_input(f, {model_path, seq_path, params_path});
    check_output_folder(dir);
    const HeartModel model = read_heart_model(model_path);
    Sequence4 seq = read_sequence(seq_path);
    if (frame_interval_ms != 0) {
      PROHEART_REQUIRE(std::isfinite(frame_interval_ms) && frame_interval_ms > 0, "", "--frame-interval-ms",
                       "must be > 0 ms, got " << frame_interval_ms);
      for (std::size_t k = 0; k < seq.times_ms.size(); ++k) seq.times_ms[k] = static_cast<double>(k) * frame_interval_ms;
    }
    std::vector<int> source_frames(seq.size());
    for (std::size_t k = 0; k < seq.size(); ++k) source_frames[k] = static_cast<int>(k);
    if (ed_frame != 0 || period_ms != 0) {
      PROHEART_REQUIRE(period_ms == 0 || (std::isfinite(period_ms) && period_ms > 0), "", "--period-ms",
                       "must be > 0 ms, got " << period_ms);
      PROHEART_REQUIRE(ed_frame >= 0 && ed_frame < static_cast<int>(seq.size()), "", "--ed-frame",
                       "frame " << ed_frame << " is outside the sequence's " << seq.size() << " frames (0-based)");
      if (period_ms == 0) period_ms = cine_period_ms(seq.times_ms);
      seq = start_cycle_at(seq, ed_frame, period_ms, &source_frames, seq_path);
      PROHEART_INFO("the cycle starts at frame " << ed_frame << " (period " << period_ms << " ms)");
    }
    PROHEART_INFO("read " << model_path << ": " << model.mesh.point_count() << " nodes, " << model.mesh.tet_count()
                          << " tets; " << seq_path << ": " << seq.size() << " frames");

    // 3. Segmentation.
    SegmentationModelInput in;
    in.mesh = &model.mesh;
    in.surfaces = model.surfaces;
    in.fibres = model.fibres;
    in.labels = model.labels;
    in.source = model_path;
    SegmentationCheckpoint checkpoint(
        dir, segmentation_inputs(model_path, seq.frames, seq.times_ms, segmentation_model_name(p.model), params_json),
        ckpt, model.mesh);
    const SegmentationResult R = segment_sequence(in, seq.frames, seq.times_ms, p, seq_path, {}, checkpoint.segmentation());

    // 4. Outputs, as one set (core/output_set.h): staged, renamed into place with summary.json
    // (listing them) last.
    OutputSet set(dir, summary_json.filename().string());
    nlohmann::json summary = R.summary;
    summary["tool"] = "segment-sequence";
    summary["made_by"] = tool.record();
    summary["model_file"] = model_path;
    summary["sequence_file"] = seq_path;
    summary["params_file"] = params_path;
    summary["params"] = params_json;
    summary["frame_times_source"] = frame_interval_ms > 0                 ? "--frame-interval-ms"
                                    : fs::is_directory(seq_path)           ? "the DICOM series (mean TriggerTime per phase)"
                                                                           : "the sequence (pixdim[4] or .h5 times)";
    summary["ed_frame"] = ed_frame;
    if (period_ms > 0) summary["period_ms"] = period_ms;
    summary["source_frames"] = source_frames;
    for (std::size_t k = 0; k < R.frames.size(); ++k) {
      const auto& f = R.frames[k];
      summary["frames_record"].push_back({{"time_ms", f.time_ms},
                                          {"source_frame", source_frames[k]},
                                          {"lv_volume_ml", f.lv_volume_ml},
                                          {"rv_volume_ml", f.rv_volume_ml},
                                          {"wall_ms", f.wall_ms}});
    }
    {
      nlohmann::json meta = {{"tool", "segment-sequence"},
                             {"made_by", tool.record()},
                             {"model", model_path},
                             {"sequence", seq_path},
                             {"units", {{"time", "ms"}, {"displacement", "mm"}}},
                             {"source_frames", source_frames},
                             {"segmentation", R.summary}};
      TimeSeriesWriter w(set.staged(series_h5.filename()), model.mesh, meta);
      for (const auto& f : R.frames) {
        TimeStep st;
        st.time_ms = f.time_ms;
        st.displacement = f.displacement;
        w.append(st);
      }
      w.close();
    }
    CsvTable t;
    t.header = {"time_ms", "lv_volume_mL", "rv_volume_mL", "mean_sigma_kPa", "force_confidence", "wall_ms"};
    t.columns.resize(t.header.size());
    for (const auto& f : R.frames) {
      const double row[] = {f.time_ms, f.lv_volume_ml, f.rv_volume_ml, f.mean_sigma_kPa, f.force_confidence, f.wall_ms};
      for (std::size_t c = 0; c < t.columns.size(); ++c) t.columns[c].push_back(row[c]);
    }
    write_csv(t, set.staged(csv.filename()));
    if (!no_surfaces) {
      for (std::size_t k = 0; k < R.frames.size(); ++k)
        for (const auto& [name, tris] : model.surfaces) {
          if (tris.rows() == 0) continue;
          char stem[64];
          std::snprintf(stem, sizeof stem, "frame_%03zu_", k);
          write_surface(moved_surface(model.mesh.points, R.frames[k].displacement, tris),
                        set.staged(fs::path("surfaces") / (stem + name + ".vtp")));
        }
    }
    write_json_file(summary, set.staged(summary_json.filename()));
    set.commit();
    checkpoint.finish();
    double vmax = 0, vmin = 1e300;
    for (const auto& f : R.frames) {
      vmax = std::max(vmax, f.lv_volume_ml);
      vmin = std::min(vmin, f.lv_volume_ml);
    }
    std::cout << "segment-sequence: " << segmentation_model_name(p.model) << ", " << R.frames.size() << " frames, dt "
              << R.dt_ms << " ms, LV EDV " << vmax << " mL, ESV " << vmin << " mL, EF "
              << (vmax > 0 ? 100 * (vmax - vmin) / vmax : 0) << " %, " << R.wall_ms / 1000 << " s ("
              << R.wall_ms / static_cast<double>(R.frames.size() - 1) << " ms per frame) -> " << series_h5.string()
              << '\n';
    return 0;
  });
}
