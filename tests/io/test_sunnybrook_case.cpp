// The real case end to end with the tools (issue 12): Sunnybrook SCD0000301's DICOM cine and
// expert contours -> contours-to-labels -> mesh-from-image on the experts' ED label (LV-only,
// thick slices) -> segment-sequence on the DICOM folder from ED -> heart-report against the
// expert contours. The truth here is the experts' ED contours, which the model was meshed from:
// at ED the model's contour on every slice must lie on them within the mesh's own approximation
// error; at ES the comparison must be made on every contoured slice (its values are the
// benchmark's, scripts/bench/bench_sunnybrook.sh, not asserted). Skipped without the data.

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

const fs::path kCase = [] {
  const fs::path beside = test::source_dir().parent_path() / "shared" / "data" / "sunnybrook-SCD0000301";
  return fs::exists(beside) ? beside : fs::path("/work/shared/data/sunnybrook-SCD0000301");
}();

using test::read_json;

}  // namespace

TEST(SunnybrookCase, SegmentedFromEdAndReportedAgainstTheExperts) {
  if (!fs::exists(kCase / "dicom")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const fs::path d = test::temp_dir();
  const std::string q = d.string(), dicom = (kCase / "dicom").string(), contours = (kCase / "contours").string();
  auto ok = [](const test::CommandResult& r) {
    ASSERT_EQ(r.status, 0) << r.output;
  };
  ok(test::run_tool("contours-to-labels", "'" + dicom + "' '" + contours + "' -o '" + q + "/labels' -q"));
  // The coarse segmentation model of scripts/run_sample.sh, from the experts' ED label.
  const double facet_distance_mm = 1.0;
  ok(test::run_tool("mesh-from-image", "'" + q + "/labels/labels_phase19.nii.gz' --labels 2 --lv-label 1 --cell-size 7 "
                                           "--facet-size 6 --facet-distance 1 --decimate-faces 3000 --out '" + q + "/m' -q"));
  ok(test::run_tool("segment-sequence", "'" + q + "/m/heart.h5' '" + dicom + "' -o '" + q + "/seg' --ed-frame 19 --no-surfaces"));
  ok(test::run_tool("heart-report", "'" + q + "/m/heart.h5' '" + q + "/seg/series.h5' -o '" + q + "/report' --dicom '" + dicom +
                                        "' --contours '" + contours + "' -q"));
  // The cycle turned at ED: frame 0 is the DICOM's phase 20, and the times run on from 0.
  const nlohmann::json s = read_json(d / "seg" / "summary.json");
  ASSERT_EQ(s["source_frames"].size(), 20u);
  EXPECT_EQ(s["source_frames"][0].get<int>(), 19);
  EXPECT_EQ(s["source_frames"][1].get<int>(), 0);
  EXPECT_EQ(s["frames_record"][0]["time_ms"].get<double>(), 0.0);
  for (std::size_t k = 1; k < 20; ++k)
    EXPECT_GT(s["frames_record"][k]["time_ms"].get<double>(), s["frames_record"][k - 1]["time_ms"].get<double>());

  const nlohmann::json c = read_json(d / "report" / "contours.json");
  const nlohmann::json labels = read_json(d / "labels" / "contours.json");
  int ed_slices = 0, es_slices = 0;
  for (const auto& r : c["slices"]) {
    const int phase = r["phase"].get<int>();
    EXPECT_TRUE(r["model_present"].get<bool>()) << r.dump();
    EXPECT_TRUE(std::isfinite(r["mean_mm"].get<double>())) << r.dump();
    if (phase == 19) {
      ++ed_slices;
      EXPECT_EQ(r["series_frame"].get<int>(), 0);
      // The model was meshed from these contours: its contour lies on them within the mesher's
      // surface approximation error (facet distance).
      EXPECT_LT(r["mean_mm"].get<double>(), facet_distance_mm) << r.dump();
    } else {
      EXPECT_EQ(phase, 6);
      EXPECT_EQ(r["kind"].get<std::string>(), "endo");
      EXPECT_EQ(r["series_frame"].get<int>(), 7);  // phase 7 is 8 frames after phase 20 in the cycle
      ++es_slices;
    }
  }
  EXPECT_EQ(ed_slices, 20);  // endo and epi on 10 slices
  EXPECT_EQ(es_slices, 10);
  // The model's closed cavity at ED against the experts' slice summation of the same contours.
  double expert_ed = 0;
  for (const auto& p : labels["phases"])
    if (p["phase"].get<int>() == 19) expert_ed = p["cavity_ml"].get<double>();
  for (const auto& v : c["volumes"]) {
    if (v["phase"].get<int>() == 19) {
      EXPECT_NEAR(v["model_lv_ml"].get<double>(), expert_ed, 0.05 * expert_ed);
    }
  }

  // The overlays, read back: each contoured slice has one, with the experts' contours (blue) and
  // the model's (orange) drawn (their geometry is tested in ContourOverlay.*).
  for (int k = 0; k < 10; ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "contours_slice_%02d.png", k);
    const fs::path png = d / "report" / name;
    ASSERT_TRUE(fs::exists(png)) << png;
    const auto py = test::run_python("import matplotlib.image as mi, numpy as np\n"
                                     "im = (mi.imread('" + png.string() + "')[..., :3] * 255).round()\n" + R"(
count = lambda rgb: int(np.all(np.abs(im - np.array(rgb)) < 40, axis=2).sum())
print(count((0, 114, 178)), count((230, 159, 0)))
)");
    ASSERT_EQ(py.status, 0) << py.output;
    std::istringstream in(py.output);
    int blue = 0, orange = 0;
    in >> blue >> orange;
    EXPECT_GT(blue, 100) << name;
    EXPECT_GT(orange, 100) << name;
  }
}

}  // namespace proheart
