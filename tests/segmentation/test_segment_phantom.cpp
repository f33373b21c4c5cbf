// Segmentation of a cine-MRI-like phantom sequence (1.5 x 1.5 x 8 mm voxels, Rician noise SNR
// 25, 10 frames over one 1000 ms cycle) with a coarse model meshed from the phantom's ED label
// image, against the phantom's EXACT truth (truth.json: LV volume of every frame, EF):
//   - the pro-active model follows the LV volume frame by frame and recovers the EF;
//   - it beats the passive model at end-systole (the seed's figure 14), in volume and in the
//     distance of its LV endocardium to the true one, and the model alone (no image force)
//     contracts but does not follow the image's volumes;
//   - on the same heart ejecting 40 %, the images correct the model's prior (its 60 %);
//   - on a SPECT-like sequence the faint RV gets no force and the pro-active model still wins;
//   - segment-sequence's series is a valid input of heart-report, whose EF and ES volume agree
//     with the segmentation's own and with the truth.

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "image/image_io.h"
#include "io/heart_model_io.h"
#include "phantom/phantom.h"
#include "phantom/phantom_surfaces.h"
#include "segmentation/segment.h"
#include "surface/triangle_distance.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

using test::read_json;

/// The phantom's ED labels meshed coarsely and its MRI-like sequence, made once per build tree
/// and shared by the test processes (test::shared_case).
struct PhantomCase {
  fs::path dir, model_path, sequence_path, truth_path, ed_labels_path;
  fs::path spect_path, spect_truth_path;  ///< SPECT-like: 4.5 mm voxels, psf 5 mm, faint RV wall
  fs::path ef40_path, ef40_truth_path;    ///< the same heart ejecting 40 % (LV and RV), cine MRI
};

const PhantomCase& phantom_case() {
  static const PhantomCase c = [] {
    const fs::path final_dir = test::shared_case("segment-phantom-case-v3", {"mesh-from-image", "make-phantom"},
                                                 [](const fs::path& mine) {
      const auto m = test::mesh_phantom_ed(mine, "2 2 2", "--cell-size 7 --facet-size 6 --facet-distance 1 --decimate-faces 3000");
      EXPECT_EQ(m.status, 0) << m.output;
      const auto s = test::run_tool("make-phantom", "--out '" + (mine / "cine").string() +
                                                        "' --modality mri --spacing 1.5 1.5 8 --frames 10 --snr 25 --seed 3 "
                                                        "--no-surfaces -q");
      EXPECT_EQ(s.status, 0) << s.output;
      const auto sp = test::run_tool("make-phantom", "--out '" + (mine / "spect").string() +
                                                         "' --modality spect --spacing 4.5 4.5 4.5 --frames 10 --no-surfaces -q");
      EXPECT_EQ(sp.status, 0) << sp.output;
      std::ofstream(mine / "ef40.json") << R"({"lv_ef": 0.4, "rv_ef": 0.4})";
      const auto e40 = test::run_tool("make-phantom", "--out '" + (mine / "ef40").string() + "' --params '" +
                                                          (mine / "ef40.json").string() +
                                                          "' --modality mri --spacing 1.5 1.5 8 --frames 10 --snr 25 "
                                                          "--seed 7 --no-surfaces -q");
      EXPECT_EQ(e40.status, 0) << e40.output;
    });
    PhantomCase c;
    c.dir = final_dir;
    c.model_path = final_dir / "m" / "heart.h5";
    c.sequence_path = final_dir / "cine" / "image.nii.gz";
    c.truth_path = final_dir / "cine" / "truth.json";
    c.ed_labels_path = final_dir / "ed" / "labels.nii.gz";
    c.spect_path = final_dir / "spect" / "image.nii.gz";
    c.spect_truth_path = final_dir / "spect" / "truth.json";
    c.ef40_path = final_dir / "ef40" / "image.nii.gz";
    c.ef40_truth_path = final_dir / "ef40" / "truth.json";
    return c;
  }();
  return c;
}

struct Errors {
  double max_abs_ml = 0;    ///< largest |V - V_true| over the frames (mL)
  double es_abs_ml = 0;     ///< at the truth's ES frame (mL)
  double ef_points = 0;     ///< EF - EF_true over the frames (percentage points)
  double ef = 0;
};

Errors lv_errors(const SegmentationResult& R, const nlohmann::json& truth) {
  const auto& tf = truth["frames"];
  EXPECT_EQ(tf.size(), R.frames.size());
  Errors e;
  double vmax = 0, vmin = 1e300, tmax = 0, tmin = 1e300;
  std::size_t es = 0;
  for (std::size_t k = 0; k < R.frames.size(); ++k) {
    EXPECT_NEAR(tf[k]["time_ms"].get<double>(), R.frames[k].time_ms, 1e-6);
    const double vt = tf[k]["lv_volume_ml"].get<double>(), v = R.frames[k].lv_volume_ml;
    e.max_abs_ml = std::max(e.max_abs_ml, std::abs(v - vt));
    vmax = std::max(vmax, v);
    vmin = std::min(vmin, v);
    tmax = std::max(tmax, vt);
    if (vt < tmin) {
      tmin = vt;
      es = k;
    }
  }
  e.es_abs_ml = std::abs(R.frames[es].lv_volume_ml - tf[es]["lv_volume_ml"].get<double>());
  e.ef = 100 * (vmax - vmin) / vmax;
  e.ef_points = e.ef - 100 * (tmax - tmin) / tmax;
  return e;
}

/// Distances (mm) from the model's LV endocardial nodes to the phantom's exact LV endocardium at
/// the truth's ES frame: mean and largest (one-sided Hausdorff, model -> truth).
struct SurfaceErrors {
  double mean_mm = 0, max_mm = 0;
};

SurfaceErrors lv_endo_distance_at_es(const SegmentationResult& R, const HeartModel& model, const nlohmann::json& truth) {
  const Phantom ph(phantom_params_from_json(truth["parameters"], "truth.json"));
  const std::size_t es = truth["summary"]["es_frame"].get<std::size_t>();
  const double t = R.frames[es].time_ms;
  PhantomMeshParams mp;
  mp.edge_mm = 1.0;
  const TriangleDistance dist(phantom_surfaces(ph, t, mp).lv_endo);
  std::vector<char> seen(static_cast<std::size_t>(model.mesh.point_count()), 0);
  const Triangles& T = model.surfaces.at("lv_endo");
  SurfaceErrors e;
  long n = 0;
  for (Eigen::Index f = 0; f < T.rows(); ++f)
    for (int v = 0; v < 3; ++v) {
      const int id = T(f, v);
      if (seen[static_cast<std::size_t>(id)]) continue;
      seen[static_cast<std::size_t>(id)] = 1;
      const Vec3 x = (model.mesh.points.row(id) + R.frames[es].displacement.row(id)).transpose();
      const double d = dist.distance(x);
      e.mean_mm += d;
      e.max_mm = std::max(e.max_mm, d);
      ++n;
    }
  e.mean_mm /= static_cast<double>(n);
  return e;
}

/// Segments `seq` (read from `seq_path`) with the default parameters of model kind `m`, starting
/// from `model` (read from `model_path`).
SegmentationResult segment(const HeartModel& model, const fs::path& model_path, const Sequence4& seq,
                           const fs::path& seq_path, SegmentationModel m) {
  SegmentationModelInput in;
  in.mesh = &model.mesh;
  in.surfaces = model.surfaces;
  in.fibres = model.fibres;
  in.labels = model.labels;
  in.source = model_path.string();
  SegmentationParams p;
  p.model = m;
  return segment_sequence(in, seq.frames, seq.times_ms, p, seq_path.string());
}

void print(const char* name, const SegmentationResult& R, const Errors& e, const nlohmann::json& truth) {
  std::printf("%-10s EF %.1f %% (error %+.1f points), LV volume error max %.1f mL, at ES %.1f mL, %.2f s\n", name,
              e.ef, e.ef_points, e.max_abs_ml, e.es_abs_ml, R.wall_ms / 1000);
  for (std::size_t k = 0; k < R.frames.size(); ++k)
    std::printf("  t %6.1f ms  LV %6.1f mL (truth %6.1f)  RV %6.1f mL (truth %6.1f)  sigma %5.1f kPa  conf %.2f\n",
                R.frames[k].time_ms, R.frames[k].lv_volume_ml, truth["frames"][k]["lv_volume_ml"].get<double>(),
                R.frames[k].rv_volume_ml, truth["frames"][k]["rv_volume_ml"].get<double>(), R.frames[k].mean_sigma_kPa,
                R.frames[k].force_confidence);
}

TEST(SegmentPhantom, ProactiveFollowsTheTruthAndBeatsPassiveAtEndSystole) {
  const PhantomCase& c = phantom_case();
  const HeartModel model = read_heart_model(c.model_path);
  const Sequence4 seq = read_sequence(c.sequence_path);
  const nlohmann::json truth = read_json(c.truth_path);
  std::printf("model: %ld nodes, %ld tets; sequence %zu frames\n", static_cast<long>(model.mesh.point_count()),
              static_cast<long>(model.mesh.tet_count()), seq.size());
  auto run = [&](SegmentationModel m) { return segment(model, c.model_path, seq, c.sequence_path, m); };
  const SegmentationResult pro = run(SegmentationModel::proactive), pas = run(SegmentationModel::passive),
                           alone = run(SegmentationModel::model_only);
  const Errors ep = lv_errors(pro, truth), es = lv_errors(pas, truth), ea = lv_errors(alone, truth);
  print("proactive", pro, ep, truth);
  print("passive", pas, es, truth);
  print("model-only", alone, ea, truth);
  const SurfaceErrors sp = lv_endo_distance_at_es(pro, model, truth), ss = lv_endo_distance_at_es(pas, model, truth),
                      sa = lv_endo_distance_at_es(alone, model, truth);
  std::printf("LV endocardium to the true one at ES (mean / max mm): proactive %.2f / %.2f, passive %.2f / %.2f, "
              "model-only %.2f / %.2f\n", sp.mean_mm, sp.max_mm, ss.mean_mm, ss.max_mm, sa.mean_mm, sa.max_mm);

  // The ED model itself (frame 0): its LV volume is the coarse mesh's of the 2 mm label image
  // (measured 131.9 mL against the analytic 137.4 mL); every later error includes this one.
  const double ed_error = std::abs(pro.frames[0].lv_volume_ml - truth["frames"][0]["lv_volume_ml"].get<double>());
  EXPECT_LT(ed_error, 8.0);
  // The pro-active model follows the volume curve and recovers the EF (truth 60 %) and the ES
  // volume (measured: EF 54.5 %, ES error 4.6 mL, largest frame error 6.7 mL).
  EXPECT_LT(std::abs(ep.ef_points), 8.0);
  EXPECT_LT(ep.es_abs_ml, 8.0);
  EXPECT_LT(ep.max_abs_ml, 10.0);
  // It beats the passive model at end-systole by far (measured 4.6 against 24.2 mL): the image
  // forces only correct a motion the model already makes (seed 6.2).
  EXPECT_LT(ep.es_abs_ml, es.es_abs_ml - 10.0);
  EXPECT_LT(std::abs(ep.ef_points), std::abs(es.ef_points));
  // The same at the surface: the pro-active LV endocardium is nearer the true one at ES.
  EXPECT_LT(sp.mean_mm, ss.mean_mm);
  EXPECT_LT(sp.mean_mm, 2.0);  // measured 1.04 mm (passive 3.59 mm)
  // The model alone contracts (its EF is its contractility's) but does not follow the image's
  // timing: its volume curve is far from the truth's at some frame.
  EXPECT_GT(ea.ef, 30.0);
  EXPECT_LT(ep.max_abs_ml, ea.max_abs_ml);
}

TEST(SegmentPhantom, ImagesCorrectTheModelsPriorOnAWeakerHeart) {
  // The same anatomy ejecting 40 % instead of 60 %: the model's contraction (sigma0 60 kPa) alone
  // still ejects ~60 %; with the image forces the pro-active model finds the 40 %: the images
  // correct the prior, the prior is not the answer.
  const PhantomCase& c = phantom_case();
  const HeartModel model = read_heart_model(c.model_path);
  const Sequence4 seq = read_sequence(c.ef40_path);
  const nlohmann::json truth = read_json(c.ef40_truth_path);
  auto run = [&](SegmentationModel m) { return segment(model, c.model_path, seq, c.ef40_path, m); };
  const SegmentationResult pro = run(SegmentationModel::proactive), alone = run(SegmentationModel::model_only);
  const Errors ep = lv_errors(pro, truth), ea = lv_errors(alone, truth);
  print("proactive", pro, ep, truth);
  print("model-only", alone, ea, truth);
  // Measured: proactive EF 39.1 % (error -0.7 points), ES error 2.4 mL; model alone EF 59.9 %.
  EXPECT_LT(std::abs(ep.ef_points), 5.0);
  EXPECT_LT(ep.es_abs_ml, 8.0);
  EXPECT_GT(std::abs(ea.ef_points), 10.0);
  EXPECT_LT(ep.es_abs_ml, ea.es_abs_ml);
}

TEST(SegmentPhantom, SpectFaintRightVentricleGetsNoForceAndProactiveStillWins) {
  // SPECT-like: bright LV wall on dark blood (the endocardium's polarity found reversed from the
  // images), the RV wall faint (35 against the LV's 100, blurred by a 5 mm PSF): the regions that
  // the modality does not show get no force, and the pro-active model still follows the LV.
  const PhantomCase& c = phantom_case();
  const HeartModel model = read_heart_model(c.model_path);
  const Sequence4 seq = read_sequence(c.spect_path);
  const nlohmann::json truth = read_json(c.spect_truth_path);
  auto run = [&](SegmentationModel m) { return segment(model, c.model_path, seq, c.spect_path, m); };
  const SegmentationResult pro = run(SegmentationModel::proactive), pas = run(SegmentationModel::passive);
  const Errors ep = lv_errors(pro, truth), es = lv_errors(pas, truth);
  print("proactive", pro, ep, truth);
  print("passive", pas, es, truth);
  const auto& regions = pro.summary["image_forces"]["regions"];
  EXPECT_EQ(regions["lv_endo"]["polarity_used"], -1);  // dark blood inside a bright wall
  EXPECT_TRUE(regions["lv_endo"]["usable"].get<bool>());
  EXPECT_FALSE(regions["rv_endo"]["usable"].get<bool>());
  // Measured: proactive ES error 2.8 mL, EF 55.9 %; passive 26.3 mL, EF 38.8 %.
  EXPECT_LT(ep.es_abs_ml, es.es_abs_ml - 10.0);
  EXPECT_LT(std::abs(ep.ef_points), 8.0);
  EXPECT_GT(std::abs(es.ef_points), std::abs(ep.ef_points));
}

TEST(SegmentSequenceTool, SeriesIsAValidInputOfHeartReport) {
  const PhantomCase& c = phantom_case();
  const fs::path d = test::temp_dir();
  const std::string q = "'" + d.string() + "'";
  const auto r = test::run_tool("segment-sequence", "'" + c.model_path.string() + "' '" + c.sequence_path.string() +
                                                        "' -o " + q + "/seg");
  ASSERT_EQ(r.status, 0) << r.output;
  std::printf("%s", r.output.c_str());
  for (const char* f : {"series.h5", "series.xdmf", "volumes.csv", "summary.json", "surfaces/frame_000_lv_endo.vtp",
                        "surfaces/frame_009_epi.vtp"})
    EXPECT_TRUE(fs::exists(d / "seg" / f)) << f;
  const nlohmann::json s = read_json(d / "seg" / "summary.json");
  EXPECT_EQ(s["model"], "proactive");
  ASSERT_EQ(s["frames_record"].size(), 10u);
  EXPECT_GT(s["wall_ms_per_frame"].get<double>(), 0);
  // heart-report reads the series and compares with the truth.
  const auto h = test::run_tool("heart-report", "'" + c.model_path.string() + "' " + q + "/seg/series.h5 -o " + q +
                                                    "/report --truth '" + c.truth_path.string() + "'");
  ASSERT_EQ(h.status, 0) << h.output;
  std::printf("%s", h.output.c_str());
  const nlohmann::json rep = read_json(d / "report" / "report.json");
  const nlohmann::json& tc = rep["truth_comparison"];
  ASSERT_TRUE(tc.contains("lv_ef_percent")) << rep.dump().substr(0, 2000);
  // The report measures the segmentation's own volumes (same cavity closure), so its ESV is the
  // smallest LV volume of summary.json's frames.
  double vmin = 1e300;
  for (const auto& f : s["frames_record"]) vmin = std::min(vmin, f["lv_volume_ml"].get<double>());
  EXPECT_NEAR(tc["lv_esv_ml"]["measured"].get<double>(), vmin, 0.05);
  EXPECT_LT(std::abs(tc["lv_ef_percent"]["error"].get<double>()), 6.0);
}

TEST(SegmentSequenceTool, BadInputsAreClearErrors) {
  const PhantomCase& c = phantom_case();
  const fs::path d = test::temp_dir();
  const std::string q = "'" + d.string() + "'";
  const std::string model = "'" + c.model_path.string() + "'";
  // A sequence of one frame (the ED label image is 3D).
  auto r = test::run_tool("segment-sequence", model + " '" + c.ed_labels_path.string() + "' -o " + q + "/one");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("labels.nii.gz"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("at least 2 frames"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "one" / "series.h5"));
  // An unknown model name, a bad parameter file.
  r = test::run_tool("segment-sequence", model + " '" + c.sequence_path.string() + "' -o " + q + "/x --model elastic");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("elastic"), std::string::npos) << r.output;
  std::ofstream(d / "bad.json") << R"({"regions": {"lv_endo": {"search_range_mm": -3}}})";
  r = test::run_tool("segment-sequence", model + " '" + c.sequence_path.string() + "' -o " + q + "/x --params " + q + "/bad.json");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("bad.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("regions.lv_endo.search_range_mm"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "x" / "summary.json"));
  // A model without tagged surfaces, and one placed outside the image.
  HeartModel bare = read_heart_model(c.model_path);
  bare.surfaces.clear();
  write_heart_model(bare, d / "bare.h5");
  r = test::run_tool("segment-sequence", q + "/bare.h5 '" + c.sequence_path.string() + "' -o " + q + "/z");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("bare.h5"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("lv_endo"), std::string::npos) << r.output;
  HeartModel far = read_heart_model(c.model_path);
  far.mesh.points.col(0).array() += 400;
  write_heart_model(far, d / "far.h5");
  r = test::run_tool("segment-sequence", q + "/far.h5 '" + c.sequence_path.string() + "' -o " + q + "/z");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("image.nii.gz"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("inside the image"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "z" / "series.h5"));
  // A bad frame interval.
  r = test::run_tool("segment-sequence", model + " '" + c.sequence_path.string() + "' -o " + q + "/w --frame-interval-ms -5");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--frame-interval-ms"), std::string::npos) << r.output;
  // A missing model file.
  r = test::run_tool("segment-sequence", q + "/none.h5 '" + c.sequence_path.string() + "' -o " + q + "/y");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("none.h5"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace proheart
