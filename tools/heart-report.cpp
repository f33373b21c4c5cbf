// heart-report: the cardiac function of a moving heart model, as a clinician or modeller reads
// it (Sermesant's thesis, section 4.2): LV and RV cavity volumes (endocardium closed at the base),
// EDV, ESV, SV and EF with ED/ES found from the LV volume curve; the LV long axis from the
// inertia of the closed LV cavity at ED; rotation about it at base, equator and apex (degrees,
// counter-clockwise seen from the apex positive), twist and torsion; radial contraction; wall
// thickness per AHA segment; Green-Lagrange strain (radial, circumferential, longitudinal),
// global and per segment, with time to peak; the AHA 17-segment bull's-eye plots of peak strain,
// peak wall thickening and time to peak circumferential strain.
//
// Input: a heart model (.h5, from the meshing/anatomy tools) and a time series of its node
// displacements (.h5, from simulate-heart, the segmentation, or make-phantom). Output folder:
// report.json (all measures with units and conventions), volumes/rotation/radial/thickness/
// strain .csv, the matching .png plots, aha_segments.csv and bullseye_<quantity>.png (with AHA
// labels) and report.html. With --truth (make-phantom's
// truth.json) the errors are printed beside the values and stored in report.json, and each frame
// is compared with the phantom's exact surfaces at its time (lib/phantom/phantom_comparison.h):
// truth_frames.csv, truth_frames_distance.png, truth_frames_dice.png, an HTML section, and the
// ED/ES distances and Dice with the EF and peak twist errors printed. With
// --contours (expert contours, Sunnybrook text files) and --dicom (the cine series they were
// drawn on, also the images of the overlays): the model's contour distance to the experts' on
// every contoured slice and phase, the LV volumes beside the experts' slice summation
// (contours.json, contours.csv, an HTML section) and overlays contours_slice_KK.png.
//
// Sample runs:
//   mesh-from-image sample_data/static/labels.nii.gz --labels 1 --decimate-faces 3000 --cell-size 6
//       --facet-size 6 --facet-distance 1 -o m                        (a coarse heart, ~7k tets)
//   make-phantom -o motion --modality labels --frames 6 --spacing 3 3 3 --no-surfaces --motion-of m/heart.h5
//   heart-report m/heart.h5 motion/series.h5 -o report
//   heart-report m/heart.h5 motion/series.h5 -o report-truth --truth motion/truth.json
//   heart-report m/heart.h5 motion/series.h5 -o report-levels --levels 0.25 0.75 --twist-surface lv_endo
//   heart-report lv.h5 seg/series.h5 -o report --dicom SCD0000301/dicom --contours SCD0000301/contours
//       (not run: the Sunnybrook case of ../shared/data, README "Scanner data")
//
// Exit status: 0 done, 2 bad input (node counts differ, no lv_endo, a single frame, ...).

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "analysis/motion_analysis.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "core/output_set.h"
#include "image/contours.h"
#include "image/image_io.h"
#include "io/contour_report.h"
#include "io/heart_model_io.h"
#include "io/report.h"
#include "io/time_series.h"
#include "cli.h"

namespace fs = std::filesystem;
using namespace proheart;

int main(int argc, char** argv) {
  cli::Tool tool{"heart-report", "Cardiac function report (volumes, EF, twist, radial contraction, thickness, strain) of a "
               "heart model's motion"};
  std::string model_path, series_path, out_dir, truth_path;
  std::vector<double> levels{1.0 / 3.0, 2.0 / 3.0};
  std::string twist_surface = "epi", radial_surface = "lv_endo";
  double min_radius_fraction = 0.05;
  bool no_strain = false, no_thickness = false;
  tool.input("model", model_path, "Heart model (.h5) with surfaces lv_endo [, rv_endo, epi] and AHA labels");
  tool.input("series", series_path, "Time series (.h5) of node displacements of that model (>= 2 frames)");
  tool.output(out_dir, "Output folder (created if missing)");
  tool.option("--truth", truth_path, "Phantom ground truth (truth.json from make-phantom): print errors");
  tool.option("--levels", levels,
                 "Level bounds on the axial coordinate (0 base, 1 apex): base|equator and equator|apex")
      ->expected(2);
  tool.option("--twist-surface", twist_surface, "Surface of the headline twist")
      ->check(CLI::IsMember({"epi", "lv_endo", "rv_endo", "myocardium"}));
  tool.option("--radial-surface", radial_surface, "Surface of the headline radial contraction");
  tool.option("--min-radius", min_radius_fraction,
                 "Points closer to the axis than this fraction of the base-apex length are left out of rotation")
      ->check(CLI::Range(0.0, 1.0));
  tool.flag("--no-strain", no_strain, "Skip the strain");
  tool.flag("--no-thickness", no_thickness, "Skip the wall thickness");
  std::string dicom_dir, contours_dir;
  auto* o_dicom = tool.option("--dicom", dicom_dir, "DICOM cine folder the --contours were drawn on (and the overlays' images)");
  auto* o_contours = tool.option("--contours", contours_dir, "Expert contours (Sunnybrook text files, searched recursively)");
  o_contours->needs(o_dicom);
  o_dicom->needs(o_contours);

  return tool.run(argc, argv, [&] {
    // 1. Effective options.
    const nlohmann::json options = tool.record();

    // 2. Inputs.
    check_output_folder(out_dir);  // before the work, not after it
    const HeartModel model = read_heart_model(model_path);
    const TimeSeries series = read_time_series(series_path);
    PROHEART_REQUIRE(series.mesh.points.rows() == model.mesh.points.rows(), series_path, "/mesh/points",
                     "the series has " << series.mesh.points.rows() << " nodes, the model " << model_path << " has "
                                       << model.mesh.points.rows());
    PROHEART_REQUIRE(!series.displacement.empty(), series_path, "/steps/*/displacement",
                     "the series has no displacement");
    nlohmann::json truth;
    if (!truth_path.empty()) {
      std::ifstream in(truth_path);
      PROHEART_REQUIRE(in, truth_path, "", "cannot open the truth JSON");
      try {
        in >> truth;
      } catch (const nlohmann::json::exception& e) {
        throw InputError(truth_path, "", std::string("not valid JSON: ") + e.what());
      }
    }
    HeartMotion motion;
    motion.mesh = model.mesh;
    motion.aha = model.aha;
    motion.surfaces = model.surfaces;
    motion.times_ms = series.times_ms;
    motion.displacements = series.displacement;
    motion.model_file = model_path;
    motion.series_file = series_path;
    MotionAnalysisParams params;
    params.level_bounds = {levels[0], levels[1]};
    params.twist_surface = twist_surface;
    params.radial_surface = radial_surface;
    params.min_radius_fraction = min_radius_fraction;
    params.strain = !no_strain;
    params.thickness = !no_thickness;

    // The expert contours and their series, read and checked before any work.
    std::vector<ExpertContour> contours;
    DicomSeriesInfo dicom;
    if (!contours_dir.empty()) {
      dicom = read_dicom_series_info(dicom_dir);
      contours = read_sunnybrook_contours(dicom, contours_dir);
    }

    // 3. Analysis (all validation happens here, before anything is written).
    const MotionAnalysis a = analyse_motion(motion, params);
    ContourComparison cc;
    std::vector<ExpertVolumeRow> expert_volumes;
    if (!contours.empty()) {
      const int frames = static_cast<int>(dicom.times_ms.size());
      cc = compare_with_contours(model, series, dicom.geometry, frames, contours);
      expert_volumes = expert_volume_rows(contoured_phases(dicom, contours), a.lv_volume_mm3,
                                          series_frame_of_phase(series, frames));
    }
    TruthComparison tc;
    PhantomFrameComparison fc;  // per frame: the model's surfaces against the phantom's exact ones
    if (!truth_path.empty()) {
      // The per-frame comparison needs the phantom's parameters (make-phantom writes them); a
      // truth of volumes and rotations alone still gives the cycle's errors.
      if (truth.contains("parameters"))
        fc = compare_with_phantom_frames(motion, phantom_from_truth(truth, truth_path));
      else
        PROHEART_WARN(truth_path << ": no \"parameters\" (the phantom's): the cycle's errors only, no per-frame "
                                    "comparison with the exact surfaces");
      tc = compare_with_phantom_truth(a, truth, truth_path);
    }

    // 4. Outputs.
    const fs::path dir(out_dir);
    std::vector<fs::path> inputs{model_path, series_path};
    if (!truth_path.empty()) inputs.emplace_back(truth_path);
    for (const char* f : {"report.json", "report.html", "volumes.csv", "rotation.csv", "radial.csv", "thickness.csv",
                          "strain.csv", "volumes.png", "rotation.png", "radial.png", "thickness.png", "strain.png",
                          "strain_segments.png", "pv_loop.png", "pressure_volume.csv", "aha_segments.csv", "contours.json",
                          "truth_frames.csv", "truth_frames_distance.png", "truth_frames_dice.png"})
      require_not_an_input(dir / f, inputs);
    for (const auto& q : bullseye_quantities()) require_not_an_input(dir / ("bullseye_" + q + ".png"), inputs);
    OutputSet set(dir, "report.json");  // one set (core/output_set.h), report.json (listing it) last
    HeartReportOptions o;
    o.inputs = {{"Model", model_path}, {"Series", series_path}, {"Frames", std::to_string(a.times_ms.size())}};
    if (!truth_path.empty()) o.inputs.push_back({"Truth", truth_path});
    o.metadata = {{"tool", "heart-report"}, {"proheart_version", version()}, {"made_by", options},
                  {"model_metadata", model.metadata}, {"series_metadata", series.metadata}};
    if (!truth_path.empty()) {
      o.truth = &truth;
      o.truth_file = truth_path;
      if (!fc.frames.empty()) o.truth_frames = &fc;
    }
    if (series.metadata.contains("cycle")) o.cycle = &series.metadata["cycle"];  // simulate-heart's cardiac cycle
    if (!contours.empty()) {
      const std::vector<fs::path> overlays = write_contour_overlays(model, series, read_sequence(dicom_dir), contours, set.staging());
      o.extra_sections.push_back(contour_report_section(cc, expert_volumes, overlays));
      nlohmann::json vj = nlohmann::json::array();
      for (const auto& r : expert_volumes)
        vj.push_back({{"phase", r.phase}, {"series_frame", r.series_frame}, {"expert_lv_ml", r.expert_ml},
                      {"model_lv_ml", std::isfinite(r.model_ml) ? nlohmann::json(r.model_ml) : nlohmann::json()}});
      nlohmann::json cj = to_json(cc);
      cj["volumes"] = vj;
      cj["dicom"] = dicom_dir;
      cj["contours"] = contours_dir;
      o.extra_json["expert_contours"] = cj;
      write_json_file(cj, set.staged("contours.json"));
      for (const auto& p : cc.phases)
        std::printf("heart-report: %s contours at phase %d: mean distance %.2f mm over %d of %d slices (largest Hausdorff %.2f mm)\n",
                    contour_kind_name(p.kind), p.phase + 1, p.mean_mm, p.slices_with_model, p.slices, p.max_hausdorff_mm);
      for (const auto& r : expert_volumes)
        std::printf("heart-report: LV cavity at phase %d: model %.1f ml, experts %.1f ml\n", r.phase + 1, r.model_ml, r.expert_ml);
    }
    write_heart_report(a, set.staging(), o);
    set.commit();

    // 5. Summary.
    const LevelCurves* tw = a.level_curves(a.twist_surface);
    auto err = [&](const char* key) -> std::string {
      if (!tc.json.contains(key)) return "";
      char b[96];
      std::snprintf(b, sizeof b, " (truth %.2f, error %+.2f)", tc.json[key]["truth"].get<double>(),
                    tc.json[key]["error"].get<double>());
      return b;
    };
    std::printf("heart-report: LV EDV %.2f ml%s, ESV %.2f ml%s, EF %.2f %%%s; peak twist %.2f deg%s at %.0f ms "
                "(%s, CCW seen from apex > 0); wrote %s\n",
                a.lv.edv_mm3 / 1000, err("lv_edv_ml").c_str(), a.lv.esv_mm3 / 1000, err("lv_esv_ml").c_str(),
                a.lv.ef_percent, err("lv_ef_percent").c_str(), tw->peak_twist.value, err("peak_twist_deg").c_str(),
                tw->peak_twist.time_ms, a.twist_surface.c_str(), (dir / "report.html").c_str());
    if (!truth_path.empty())
      for (const auto& line : truth_headlines(fc, tc)) std::printf("heart-report: %s\n", line.c_str());
    return 0;
  });
}
