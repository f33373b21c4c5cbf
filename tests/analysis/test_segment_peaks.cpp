// Per-AHA-segment peaks for the bull's-eye plots: the physiological direction of each strain,
// thickening from ED, times from the first frame, "no data" for segments the model lacks.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "analysis/motion_analysis.h"
#include "synthetic_lv.h"

namespace proheart {
namespace {

const double kNan = std::numeric_limits<double>::quiet_NaN();

TEST(DirectedPeak, MaximumOrMinimumOfTheSignedCurve) {
  const std::vector<double> t = {10, 20, 30, 40, 50, 60};
  const std::vector<double> v = {0.1, 0.0, 0.3, kNan, -0.5, 0.2};
  const Peak hi = directed_peak(v, t, 1, +1);
  EXPECT_EQ(hi.frame, 2);
  EXPECT_DOUBLE_EQ(hi.value, 0.3);
  EXPECT_DOUBLE_EQ(hi.time_ms, 30);
  EXPECT_DOUBLE_EQ(hi.time_to_peak_ms, 10);  // from ED (frame 1)
  const Peak lo = directed_peak(v, t, 1, -1);
  EXPECT_EQ(lo.frame, 4);
  EXPECT_DOUBLE_EQ(lo.value, -0.5);
  // With an offset (thickness change from ED): max of v - 0.1.
  const Peak off = directed_peak(v, t, 0, +1, 0.1);
  EXPECT_EQ(off.frame, 2);
  EXPECT_NEAR(off.value, 0.2, 1e-15);
  const Peak none = directed_peak({kNan, kNan}, {0, 1}, 0, -1);
  EXPECT_EQ(none.frame, -1);
  EXPECT_TRUE(std::isnan(none.value));
}

// Homogeneous motion of the synthetic LV shell (axis z): x, y scaled by s = 1 - c f, z by
// l = 1 + e f. F = diag(s, s, l) in every tet, so E_rr = E_cc = (s^2 - 1)/2 and E_ll = (l^2 - 1)/2
// exactly, in every segment. ED (f = 0) is frame 1, not the first frame.
TEST(AhaSegmentPeaks, HomogeneousMotionPhysiologicalDirectionsAndTimesFromTheFirstFrame) {
  test::ShellSpec spec;
  spec.n_theta = 24, spec.n_v = 9, spec.n_layers = 2;
  const test::SyntheticLV lv = test::make_shell(spec);
  const double c = 0.2, e = -0.1;
  const std::vector<double> f = {0.2, 0.0, 0.3, 0.7, 1.0, 0.6};
  HeartMotion m;
  m.mesh = lv.mesh;
  m.aha = lv.aha;
  for (auto& s : m.aha)
    if (s == 5) s = 0;  // segment 5 absent from the model
  m.surfaces = lv.surfaces;
  for (std::size_t k = 0; k < f.size(); ++k) {
    m.times_ms.push_back(40.0 + 100.0 * static_cast<double>(k));
    Points U = Points::Zero(lv.mesh.points.rows(), 3);
    U.col(0) = -c * f[k] * lv.mesh.points.col(0);
    U.col(1) = -c * f[k] * lv.mesh.points.col(1);
    U.col(2) = e * f[k] * lv.mesh.points.col(2);
    m.displacements.push_back(U);
  }
  const MotionAnalysis a = analyse_motion(m);
  ASSERT_EQ(a.ed_frame, 1);
  const AhaSegmentPeaks p = aha_segment_peaks(a);
  ASSERT_TRUE(p.any());
  const double s1 = 1 - c, l1 = 1 + e;
  for (int n = 1; n <= 17; ++n) {
    const auto i = static_cast<std::size_t>(n - 1);
    SCOPED_TRACE("segment " + std::to_string(n));
    if (n == 5) {
      for (int q = 0; q < 3; ++q) EXPECT_TRUE(std::isnan(p.strain[static_cast<std::size_t>(q)][i]));
      EXPECT_TRUE(std::isnan(p.thickening_percent[i]));
      continue;
    }
    // Radial strain is negative here at every frame but ED: its maximum is 0, at ED (t0 + 100 ms).
    EXPECT_NEAR(p.strain[0][i], 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(p.strain_time_ms[0][i], 100.0);
    // Circumferential and longitudinal: the minimum, at f = 1 (frame 4, 400 ms after the first frame).
    EXPECT_NEAR(p.strain[1][i], (s1 * s1 - 1) / 2, 1e-12);
    EXPECT_DOUBLE_EQ(p.strain_time_ms[1][i], 400.0);
    EXPECT_NEAR(p.strain[2][i], (l1 * l1 - 1) / 2, 1e-12);
    EXPECT_DOUBLE_EQ(p.strain_time_ms[2][i], 400.0);
    EXPECT_TRUE(std::isfinite(p.thickening_percent[i]));
  }
  // The JSON carries them in percent, null for the absent segment.
  const nlohmann::json j = to_json(a);
  ASSERT_TRUE(j.contains("aha_segments"));
  const auto& s7 = j["aha_segments"]["segments"]["7"];
  EXPECT_EQ(s7["name"], "mid anterior");
  EXPECT_NEAR(s7["peak_circumferential_strain_percent"].get<double>(), 100 * (s1 * s1 - 1) / 2, 1e-10);
  EXPECT_DOUBLE_EQ(s7["time_to_peak_circumferential_strain_ms"].get<double>(), 400.0);
  EXPECT_TRUE(j["aha_segments"]["segments"]["5"]["peak_radial_strain_percent"].is_null());
}

TEST(AhaSegmentPeaks, ThickeningIsTheLargestGainOverEndDiastole) {
  MotionAnalysis a;
  a.times_ms = {0, 50, 100, 150, 200};
  a.ed_frame = 1;
  a.thickness_by_aha = true;
  GroupCurve g3{"3", 12, {10, 9, 12, 14, 11}, {}};
  GroupCurve g17{"17", 4, {8, 8, 7.5, 7, 8}, {}};  // thins: its largest value is ED's
  a.thickness_mm = {g3, g17};
  const AhaSegmentPeaks p = aha_segment_peaks(a);
  EXPECT_NEAR(p.thickening_percent[2], 100.0 * (14 - 9) / 9, 1e-12);
  EXPECT_DOUBLE_EQ(p.thickening_time_ms[2], 150);
  EXPECT_DOUBLE_EQ(p.thickness_ed_mm[2], 9);
  EXPECT_NEAR(p.thickening_percent[16], 0.0, 1e-12);
  EXPECT_TRUE(std::isnan(p.thickening_percent[0]));
  // Per level (no AHA labels): nothing per segment.
  a.thickness_by_aha = false;
  a.thickness_mm = {GroupCurve{"base", 3, {1, 1, 2, 2, 1}, {}}};
  EXPECT_FALSE(aha_segment_peaks(a).any());
}

TEST(AhaSegmentName, AhaOrder) {
  EXPECT_EQ(aha_segment_name(1), "basal anterior");
  EXPECT_EQ(aha_segment_name(3), "basal inferoseptal");
  EXPECT_EQ(aha_segment_name(12), "mid anterolateral");
  EXPECT_EQ(aha_segment_name(14), "apical septal");
  EXPECT_EQ(aha_segment_name(17), "apex");
}

}  // namespace
}  // namespace proheart
