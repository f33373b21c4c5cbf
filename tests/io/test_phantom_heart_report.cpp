// End to end on the biventricular phantom: mesh its ED labels (mesh-from-image), move the mesh
// nodes with the phantom's exact motion (make-phantom --motion-of), measure (heart-report), and
// compare with the phantom's analytic truth.

#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace proheart {

TEST(PhantomHeartReport, MeshedPhantomMotionGivesTheTrueEfAndTwist) {
  const auto dir = test::temp_dir();
  const std::string d = dir.string();
  auto r = test::mesh_phantom_ed(dir, "1.5 1.5 1.5", "--no-fibres", "mesh");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("make-phantom", "--out " + d + "/motion --modality labels --frames 12 --spacing 4 4 4 "
                                     "--no-surfaces -q --motion-of " + d + "/mesh/heart.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("heart-report", d + "/mesh/heart.h5 " + d + "/motion/series.h5 --out " + d + "/report --truth " +
                                         d + "/motion/truth.json -q");
  ASSERT_EQ(r.status, 0) << r.output;

  const auto truth = nlohmann::json::parse(std::ifstream(dir / "motion" / "truth.json"));
  const auto report = nlohmann::json::parse(std::ifstream(dir / "report" / "report.json"));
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
  const auto& c = report["truth_comparison"];
  EXPECT_NEAR(c["peak_twist_deg"]["measured"].get<double>(), c["peak_twist_deg"]["truth"].get<double>(), 1.0);
  EXPECT_GT(c["rotation_es_apex_deg"]["measured"].get<double>(), 0);  // apex counter-clockwise seen from the apex
  EXPECT_LT(c["rotation_es_base_deg"]["measured"].get<double>(), 0);  // base clockwise
}

}  // namespace proheart
