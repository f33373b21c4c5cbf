// The bull's-eye values of heart-report against the phantom's analytic truth: the phantom's ED
// labels meshed by mesh-from-image, its nodes moved by the phantom's exact motion (make-phantom
// --motion-of), heart-report; the truth per AHA segment (the model's own labels) from the
// phantom's map itself, not from the analysis:
// - strain: E = (J^T J - I)/2 with J = dx/dX of the phantom's map at each LV tet's ED centroid,
//   projected on the phantom's own radial / circumferential / longitudinal directions, ED-volume
//   weighted per segment, per frame; its peak (max radial, min circumferential and
//   longitudinal) and the time of the circumferential one;
// - thickening: each outer-wall vertex's distance to the model's LV endocardium moved by the
//   phantom's map (each triangle sampled ~0.7 mm apart, every sample moved exactly), averaged
//   per segment, per frame; 100 (max - ED) / ED.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include "core/point_grid.h"
#include "io/heart_model_io.h"
#include "phantom/phantom.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

TEST(BullseyePhantom, SegmentPeaksMatchThePhantomsExactMotion) {
  const fs::path dir = test::temp_dir();
  const std::string d = dir.string();
  auto r = test::mesh_phantom_ed(dir, "1.5 1.5 1.5", "--no-fibres", "mesh");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("make-phantom", "--out " + d + "/motion --modality labels --frames 12 --spacing 4 4 4 "
                                     "--no-surfaces -q --motion-of " + d + "/mesh/heart.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("heart-report", d + "/mesh/heart.h5 " + d + "/motion/series.h5 --out " + d + "/report -q");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto report = nlohmann::json::parse(std::ifstream(dir / "report" / "report.json"));
  const auto truth_json = nlohmann::json::parse(std::ifstream(dir / "motion" / "truth.json"));
  ASSERT_TRUE(report.contains("aha_segments"));
  const auto& segs = report["aha_segments"]["segments"];
  for (const char* q : {"radial_strain", "circumferential_strain", "longitudinal_strain", "thickening", "time_to_peak"})
    EXPECT_GT(fs::file_size(dir / "report" / ("bullseye_" + std::string(q) + ".png")), 10000u) << q;
  std::ifstream html(dir / "report" / "report.html");
  const std::string page((std::istreambuf_iterator<char>(html)), std::istreambuf_iterator<char>());
  EXPECT_NE(page.find("<img src=\"bullseye_circumferential_strain.png\""), std::string::npos);
  EXPECT_NE(page.find("<h2>AHA 17-segment bull"), std::string::npos);

  // The truth, from the phantom (default parameters, as both make-phantom runs used).
  const Phantom ph;
  const HeartModel model = read_heart_model(dir / "mesh" / "heart.h5");
  std::vector<double> times;
  for (const auto& f : truth_json["frames"]) times.push_back(f["time_ms"].get<double>());
  const std::size_t T = times.size();
  ASSERT_EQ(T, 12u);
  const Points& X = model.mesh.points;
  const Vec3 e = ph.long_axis(), c0 = ph.center();  // apex -> base
  const double L = (ph.base_center(0) - ph.apex_endo(0)).norm();
  // Strain per segment and frame.
  std::array<std::array<std::vector<double>, 3>, 18> E;  // [segment][component][frame]
  std::array<std::array<double, 3>, 18> W{};
  for (auto& s : E)
    for (auto& v : s) v.assign(T, 0.0);
  for (Eigen::Index t = 0; t < model.mesh.tets.rows(); ++t) {
    const int s = model.aha[static_cast<std::size_t>(t)];
    if (s <= 0) continue;
    Vec3 c = Vec3::Zero();
    Mat3 D;
    for (int k = 0; k < 4; ++k) c += X.row(model.mesh.tets(t, k)).transpose() / 4.0;
    for (int k = 0; k < 3; ++k) D.col(k) = (X.row(model.mesh.tets(t, k + 1)) - X.row(model.mesh.tets(t, 0))).transpose();
    const double w = std::abs(D.determinant()) / 6;
    Vec3 rad = (c - c0) - (c - c0).dot(e) * e;
    const bool off_axis = rad.norm() >= 0.05 * L;
    rad.normalize();
    const std::array<Vec3, 3> n = {rad, e.cross(rad), e};
    for (int q = 0; q < 3; ++q)
      if (q == 2 || off_axis) W[static_cast<std::size_t>(s)][static_cast<std::size_t>(q)] += w;
    for (std::size_t k = 0; k < T; ++k) {
      // dx/dX by forward differences of the phantom's map (the tet lies inside one smooth piece).
      Mat3 J;
      const Vec3 x0 = ph.forward(c, times[k]);
      for (int q = 0; q < 3; ++q) J.col(q) = (ph.forward(c + 1e-4 * Vec3::Unit(q), times[k]) - x0) / 1e-4;
      const Mat3 G = 0.5 * (J.transpose() * J - Mat3::Identity());
      for (int q = 0; q < 3; ++q)
        if (q == 2 || off_axis)
          E[static_cast<std::size_t>(s)][static_cast<std::size_t>(q)][k] +=
              w * n[static_cast<std::size_t>(q)].dot(G * n[static_cast<std::size_t>(q)]);
    }
  }
  // Thickness: outer-wall vertices (epi, RV side of the septum; not on lv_endo) of each segment
  // (the label most of their LV tets carry), to the exact moving LV endocardium.
  std::vector<std::array<int, 18>> votes(static_cast<std::size_t>(X.rows()));
  for (auto& v : votes) v.fill(0);
  for (Eigen::Index t = 0; t < model.mesh.tets.rows(); ++t)
    if (const int s = model.aha[static_cast<std::size_t>(t)]; s > 0)
      for (int k = 0; k < 4; ++k) ++votes[static_cast<std::size_t>(model.mesh.tets(t, k))][static_cast<std::size_t>(s)];
  std::set<int> endo, outer;
  for (Eigen::Index f = 0; f < model.surfaces.at("lv_endo").rows(); ++f)
    for (int k = 0; k < 3; ++k) endo.insert(model.surfaces.at("lv_endo")(f, k));
  for (const char* name : {"epi", "rv_endo"})
    for (Eigen::Index f = 0; f < model.surfaces.at(name).rows(); ++f)
      for (int k = 0; k < 3; ++k)
        if (!endo.count(model.surfaces.at(name)(f, k))) outer.insert(model.surfaces.at(name)(f, k));
  std::vector<std::pair<int, int>> outer_seg;  // (vertex, segment)
  for (int v : outer) {
    int best = 0;
    for (int s = 1; s <= 17; ++s)
      if (votes[static_cast<std::size_t>(v)][static_cast<std::size_t>(s)] > votes[static_cast<std::size_t>(v)][static_cast<std::size_t>(best)]) best = s;
    if (votes[static_cast<std::size_t>(v)][static_cast<std::size_t>(best)] > 0) outer_seg.emplace_back(v, best);
  }
  // The model's LV endocardium, each triangle sampled on a barycentric grid (~0.7 mm apart),
  // moved by the phantom's map.
  const Triangles& F = model.surfaces.at("lv_endo");
  const int nb = 4;
  std::vector<Vec3> samples;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int i = 0; i <= nb; ++i)
      for (int j = 0; i + j <= nb; ++j) {
        const double u = double(i) / nb, v = double(j) / nb;
        samples.push_back((1 - u - v) * X.row(F(f, 0)).transpose() + u * X.row(F(f, 1)).transpose() +
                          v * X.row(F(f, 2)).transpose());
      }
  std::array<std::vector<double>, 18> H;
  for (auto& v : H) v.assign(T, 0.0);
  std::array<int, 18> Hn{};
  for (const auto& [v, s] : outer_seg) ++Hn[static_cast<std::size_t>(s)];
  for (std::size_t k = 0; k < T; ++k) {
    Points S(static_cast<Eigen::Index>(samples.size()), 3);
    for (std::size_t i = 0; i < samples.size(); ++i)
      S.row(static_cast<Eigen::Index>(i)) = ph.forward(samples[i], times[k]).transpose();
    const PointGrid grid(S);
    for (const auto& [v, s] : outer_seg)
      H[static_cast<std::size_t>(s)][k] += grid.nearest(ph.forward(X.row(v).transpose(), times[k])).distance;
  }

  // Compare, segment by segment. Strain tolerances: a 35k-tet mesh of 1.5-mm voxels (mean edge
  // ~3 mm) across a 10-mm wall whose strain varies strongly across it (radial: from ~100% at the
  // endocardium to ~40% at the epicardium), so a tet's constant strain differs from the strain at
  // its centroid by a few percent of the value: 4 points of a ~57% radial peak, 1 point of the
  // ~14% and ~17% circumferential and longitudinal ones. Thickening: the truth moves the model's
  // own endocardium (sampled ~0.7 mm apart: nearest-sample error ~0.01 mm) by the exact map, the
  // measure moves its vertices only (P1 between them): 0.5 points of a ~40% thickening. (Against
  // the phantom's exact spheroid instead, the thickening is 2-5 points lower: the meshed
  // endocardium lies a few tenths of a mm inside the phantom's cavity, where the map is the
  // blood's, not the wall's.)
  std::size_t max_frame = 0;
  for (std::size_t k = 0; k < T; ++k)
    if (ph.activation(times[k]) > ph.activation(times[max_frame])) max_frame = k;
  static const char* comp[3] = {"radial", "circumferential", "longitudinal"};
  const std::array<double, 3> tol = {4.0, 1.0, 1.0};  // strain, percentage points
  const double tol_thick = 0.5;                        // thickening, percentage points
  std::array<double, 3> worst{};
  double worst_thick = 0;
  int compared = 0;
  for (int s = 1; s <= 17; ++s) {
    const auto& m = segs[std::to_string(s)];
    SCOPED_TRACE("segment " + std::to_string(s));
    if (W[static_cast<std::size_t>(s)][2] == 0) {
      EXPECT_TRUE(m["peak_circumferential_strain_percent"].is_null());
      continue;
    }
    ++compared;
    for (int q = 0; q < 3; ++q) {
      if (W[static_cast<std::size_t>(s)][static_cast<std::size_t>(q)] == 0) continue;
      std::vector<double> curve(T);
      for (std::size_t k = 0; k < T; ++k)
        curve[k] = 100 * E[static_cast<std::size_t>(s)][static_cast<std::size_t>(q)][k] /
                   W[static_cast<std::size_t>(s)][static_cast<std::size_t>(q)];
      const auto it = q == 0 ? std::max_element(curve.begin(), curve.end()) : std::min_element(curve.begin(), curve.end());
      const double measured = m["peak_" + std::string(comp[q]) + "_strain_percent"].get<double>();
      EXPECT_NEAR(measured, *it, tol[static_cast<std::size_t>(q)]) << comp[q];
      worst[static_cast<std::size_t>(q)] = std::max(worst[static_cast<std::size_t>(q)], std::abs(measured - *it));
      if (q == 1) {
        // The truth's circumferential strain is monotone in the activation: its minimum is at the
        // frame of largest activation, and the measured time to peak is that frame's.
        EXPECT_EQ(static_cast<std::size_t>(it - curve.begin()), max_frame);
        EXPECT_NEAR(m["time_to_peak_circumferential_strain_ms"].get<double>(), times[max_frame] - times[0], 1e-9);
      }
    }
    if (Hn[static_cast<std::size_t>(s)] > 0) {
      const auto& hs = H[static_cast<std::size_t>(s)];
      const double h0 = hs[0] / Hn[static_cast<std::size_t>(s)];  // ED = the first frame (activation 0)
      const double hmax = *std::max_element(hs.begin(), hs.end()) / Hn[static_cast<std::size_t>(s)];
      const double thick = 100 * (hmax - h0) / h0;
      const double measured = m["peak_thickening_percent"].get<double>();
      EXPECT_NEAR(measured, thick, tol_thick);
      worst_thick = std::max(worst_thick, std::abs(measured - thick));
    }
  }
  EXPECT_EQ(compared, 17) << "the meshed phantom has every AHA segment";
  std::printf("bull's-eye vs phantom truth, largest |error| (percentage points): radial %.2f, circumferential %.2f, "
              "longitudinal %.2f, thickening %.2f; time to peak Ecc %.1f ms in every segment\n",
              worst[0], worst[1], worst[2], worst_thick, times[max_frame] - times[0]);
}

}  // namespace
}  // namespace proheart
