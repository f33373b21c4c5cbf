// End to end on the biventricular phantom: mesh its ED labels (mesh-from-image), move the mesh
// nodes with the phantom's exact motion (make-phantom --motion-of), measure (heart-report), and
// compare with the phantom's analytic truth: the cycle's figures (EF, twist) and, per frame, the
// distances of the model's surfaces to the phantom's exact ones and the LV Dice.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "analysis/surface_distance.h"
#include "phantom/phantom_comparison.h"
#include "phantom/phantom_surfaces.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

// The phantom's ED labels at 1.5 mm meshed by mesh-from-image's defaults, and the phantom's
// exact motion of its nodes over 6 frames (series.h5, truth.json), made once per build tree.
fs::path phantom_motion_case() {
  return test::shared_case("phantom-motion-case-v2", {"make-phantom", "mesh-from-image"}, [](const fs::path& d) {
    auto r = test::mesh_phantom_ed(d, "1.5 1.5 1.5", "--no-fibres", "mesh");
    ASSERT_EQ(r.status, 0) << r.output;
    r = test::run_tool("make-phantom", "--out '" + d.string() + "/motion' --modality labels --frames 6 --spacing 4 4 4 "
                                       "--no-surfaces -q --motion-of '" + d.string() + "/mesh/heart.h5'");
    ASSERT_EQ(r.status, 0) << r.output;
  });
}

using test::read_json;

TEST(PhantomHeartReport, MeshedPhantomMotionGivesTheTrueEfAndTwist) {
  const fs::path c = phantom_motion_case(), dir = test::temp_dir();
  const auto r = test::run_tool("heart-report", "'" + (c / "mesh/heart.h5").string() + "' '" +
                                                    (c / "motion/series.h5").string() + "' --out '" + dir.string() +
                                                    "/report' --truth '" + (c / "motion/truth.json").string() + "' -q");
  ASSERT_EQ(r.status, 0) << r.output;

  const auto truth = read_json(c / "motion" / "truth.json");
  const auto report = read_json(dir / "report" / "report.json");
  double vmax = 0, vmin = 1e300;
  for (const auto& f : truth["frames"]) {
    vmax = std::max(vmax, f["lv_volume_ml"].get<double>());
    vmin = std::min(vmin, f["lv_volume_ml"].get<double>());
  }
  const double ef_truth = 100 * (vmax - vmin) / vmax;
  const auto& s = report["summary"];
  std::printf("phantom: EF %.2f %% (truth %.2f), peak twist %.3f deg\n", s["lv_ef_percent"].get<double>(), ef_truth,
              s["peak_twist_deg"].get<double>());
  EXPECT_NEAR(s["lv_ef_percent"].get<double>(), ef_truth, 1.0);
  const auto& cmp = report["truth_comparison"];
  EXPECT_NEAR(cmp["peak_twist_deg"]["measured"].get<double>(), cmp["peak_twist_deg"]["truth"].get<double>(), 1.0);
  EXPECT_GT(cmp["rotation_es_apex_deg"]["measured"].get<double>(), 0);  // apex counter-clockwise seen from the apex
  EXPECT_LT(cmp["rotation_es_base_deg"]["measured"].get<double>(), 0);  // base clockwise
}

// The exact motion of a model meshed from the 1.5 mm ED labels: at every frame the only error is
// the model's own meshing error at ED, carried by the exact motion. mesh-from-image places the
// surface at the labels' half-level within a fraction of a voxel, so the bound asserted is
// sub-voxel: a mean distance below half a voxel (0.75 mm) and a 95th percentile below one voxel
// (1.5 mm) for each surface at every frame, and an
// LV Dice above 1 - (S/V) * 0.75 mm / 2 * 2 = 0.96 (S/V ~ 0.1 /mm for the LV cavity with its cap:
// a symmetric difference of S times the mean distance, doubled for the caps and the curvature).
// Then the same series translated by 2 mm at ED gives the translation back: the Hausdorff
// distance within the unperturbed one of 2 mm (Hausdorff is a metric, translation-invariant; the
// truncated spheroid's distance to its 2 mm translate is 2 mm), the Dice of the analytic
// truncated spheroid with its translate within the unperturbed run's symmetric difference, the
// mean distance within the unperturbed mean of the phantom's own LV endocardium against its
// translate (each model point is its own error away from the truth point it stands for), the
// same volumes, and every other frame unchanged. (The Hausdorff distance itself is not bounded
// by the meshing error: it finds the worst-tagged triangle, e.g. a few base-plane triangles of
// the model tagged epi, 31 mm from the true epicardium, while 95 % of the surface is within
// 0.5 mm; so the p95 is asserted, not the Hausdorff distance.)
TEST(PhantomHeartReport, PerFrameSurfaceErrorIsTheMeshingErrorAndAPerturbationComesBack) {
  const fs::path c = phantom_motion_case(), dir = test::temp_dir();
  const std::string model = (c / "mesh/heart.h5").string(), truth_path = (c / "motion/truth.json").string();
  auto r = test::run_tool("heart-report", "'" + model + "' '" + (c / "motion/series.h5").string() + "' --out '" +
                                              dir.string() + "/exact' --truth '" + truth_path + "' --no-strain --no-thickness");
  ASSERT_EQ(r.status, 0) << r.output;
  std::printf("%s", r.output.c_str());
  EXPECT_NE(r.output.find("vs truth at ED (frame 0"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("vs truth at ES"), std::string::npos);
  EXPECT_NE(r.output.find("EF error"), std::string::npos);
  EXPECT_NE(r.output.find("peak twist error"), std::string::npos);
  for (const char* f : {"truth_frames.csv", "truth_frames_distance.png", "truth_frames_dice.png"})
    EXPECT_TRUE(fs::exists(dir / "exact" / f)) << f;
  const auto exact = read_json(dir / "exact" / "report.json")["truth_frames"];
  const auto truth = read_json(truth_path);
  ASSERT_EQ(exact["frames"].size(), truth["frames"].size());
  EXPECT_EQ(exact["es_frame"].get<int>(), truth["summary"]["es_frame"].get<int>());
  EXPECT_EQ(exact["surfaces"], nlohmann::json({"lv_endo", "rv_endo", "epi"}));
  for (const auto& f : exact["frames"]) {
    for (const char* s : {"lv_endo", "rv_endo", "epi"}) {
      EXPECT_LT(f[s]["mean_mm"].get<double>(), 0.75) << s << " " << f["frame"];
      EXPECT_LT(f[s]["p95_mm"].get<double>(), 1.5) << s << " " << f["frame"];
    }
    EXPECT_GT(f["lv_dice"].get<double>(), 0.96) << f["frame"];
    EXPECT_LT(std::abs(f["lv_volume_error_percent"].get<double>()), 5.0) << f["frame"];
  }
  // The HTML page shows the table.
  std::stringstream html;
  html << std::ifstream(dir / "exact" / "report.html").rdbuf();
  EXPECT_NE(html.str().find("Per-frame error against the phantom"), std::string::npos);

  // Translate every node by 2 mm along x (across the long axis) at ED.
  const double d = 2.0;
  fs::copy_file(c / "motion/series.h5", dir / "shifted.h5");
  r = test::run_python("import h5py\nwith h5py.File('" + (dir / "shifted.h5").string() +
                       "', 'r+') as f:\n    u = f['steps/000000/displacement']\n    u[:, 0] += " + std::to_string(d) + "\n");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("heart-report", "'" + model + "' '" + (dir / "shifted.h5").string() + "' --out '" + dir.string() +
                                         "/shifted' --truth '" + truth_path + "' --no-strain --no-thickness -q");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto shifted = read_json(dir / "shifted" / "report.json")["truth_frames"];
  const auto& e0 = exact["frames"][0];
  const auto& s0 = shifted["frames"][0];
  const double h0 = e0["lv_endo"]["hausdorff_mm"].get<double>();
  const double hs = s0["lv_endo"]["hausdorff_mm"].get<double>();
  // Analytic Dice of the truncated spheroid with its translate by d: the lens of each disc.
  const auto& P = truth["parameters"];
  const double a = P["lv_endo_radius_mm"].get<double>(), cz = P["lv_endo_half_length_mm"].get<double>(),
               hb = P["base_height_mm"].get<double>();
  double inter = 0, vol = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double z = -cz + (hb + cz) * (i + 0.5) / n, dz = (hb + cz) / n;
    const double rr = a * std::sqrt(1 - z * z / (cz * cz));
    vol += M_PI * rr * rr * dz;
    if (2 * rr > d) inter += (2 * rr * rr * std::acos(d / (2 * rr)) - 0.5 * d * std::sqrt(4 * rr * rr - d * d)) * dz;
  }
  const double dice_t = inter / vol;
  // |A'xB| - |AxB| <= |AxA'| (x: symmetric difference): A = truth + d, A' = model + d, B = truth.
  const auto sym = [](const nlohmann::json& f) {
    const auto& g = f["lv_overlap_grid"];
    return 1000 * (g["model_ml"].get<double>() + g["truth_ml"].get<double>() - 2 * g["intersection_ml"].get<double>());
  };
  const double sym_shift = sym(s0), sym_model = sym(e0), sym_truth = 2 * vol * (1 - dice_t);
  std::printf("shifted %.1f mm at ED: lv_endo Hausdorff %.3f mm (unperturbed %.3f), mean %.3f (%.3f); Dice %.4f "
              "(unperturbed %.4f, analytic truth vs its translate %.4f); symmetric difference %.2f ml (truth vs "
              "translate %.2f, bound +- %.2f)\n",
              d, hs, h0, s0["lv_endo"]["mean_mm"].get<double>(), e0["lv_endo"]["mean_mm"].get<double>(),
              s0["lv_dice"].get<double>(), e0["lv_dice"].get<double>(), dice_t, sym_shift / 1000, sym_truth / 1000,
              sym_model / 1000);
  EXPECT_GE(hs, d - h0);
  EXPECT_LE(hs, d + h0);
  // The phantom's own ED LV endocardium against its translate by d (the library's distances,
  // checked against offset spheres in tests/analysis).
  const Phantom ph = phantom_from_truth(truth, truth_path);
  TriMesh endo = phantom_surfaces(ph, 0, {1.0}).lv_endo, moved = endo;
  for (Eigen::Index v = 0; v < moved.V.rows(); ++v) moved.V(v, 0) += d;
  const double mean_t = surface_distance_stats(moved, endo).mean_mm;
  const double m0 = e0["lv_endo"]["mean_mm"].get<double>(), ms = s0["lv_endo"]["mean_mm"].get<double>();
  std::printf("shifted: lv_endo mean %.3f mm, the truth against its translate %.3f, unperturbed %.3f\n", ms, mean_t, m0);
  EXPECT_NEAR(ms, mean_t, m0);
  EXPECT_NEAR(sym_shift, sym_truth, sym_model + 1e-3 * vol);  // + the 0.5 mm columns (1e-3 of the volume)
  EXPECT_NEAR(s0["lv_volume_model_ml"].get<double>(), e0["lv_volume_model_ml"].get<double>(), 1e-6);
  for (std::size_t k = 1; k < exact["frames"].size(); ++k) {
    EXPECT_DOUBLE_EQ(shifted["frames"][k]["lv_dice"].get<double>(), exact["frames"][k]["lv_dice"].get<double>());
    EXPECT_DOUBLE_EQ(shifted["frames"][k]["epi"]["mean_mm"].get<double>(), exact["frames"][k]["epi"]["mean_mm"].get<double>());
  }
}

// A truth without the phantom's parameters, and a series whose frames lie outside the truth's
// cycle (a truth of a 500 ms cycle for a 1000 ms series): exit 2 naming the file and the field.
// A truth without the phantom's parameters gives the cycle's errors and no per-frame comparison
// (a warning says why); a series outside the truth's cycle exits 2 before writing anything.
TEST(PhantomHeartReport, TruthWithoutParametersWarnsAndOutsideItsCycleExitsTwo) {
  const fs::path c = phantom_motion_case(), dir = test::temp_dir();
  auto truth = read_json(c / "motion/truth.json");
  const std::string args = "'" + (c / "mesh/heart.h5").string() + "' '" + (c / "motion/series.h5").string() +
                           "' --no-strain --no-thickness --truth ";
  auto t1 = truth;
  t1.erase("parameters");
  std::ofstream(dir / "no_params.json") << t1.dump();
  auto r = test::run_tool("heart-report", args + "'" + (dir / "no_params.json").string() + "' -o '" +
                                              (dir / "cycle_only").string() + "'");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("no_params.json: no \"parameters\""), std::string::npos) << r.output;
  const auto cycle_only = read_json(dir / "cycle_only" / "report.json");
  EXPECT_TRUE(cycle_only.contains("truth_comparison"));
  EXPECT_FALSE(cycle_only.contains("truth_frames"));
  EXPECT_FALSE(fs::exists(dir / "cycle_only" / "truth_frames.csv"));
  auto t2 = truth;
  t2["parameters"]["period_ms"] = 500;
  t2["summary"]["period_ms"] = 500;
  std::ofstream(dir / "short.json") << t2.dump();
  r = test::run_tool("heart-report", args + "'" + (dir / "short.json").string() + "' -o '" + (dir / "report").string() + "'");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("series.h5: times_ms"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("outside the truth's cycle"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "report" / "report.json"));
}

}  // namespace
}  // namespace proheart
