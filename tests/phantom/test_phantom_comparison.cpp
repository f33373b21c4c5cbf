// The per-frame comparison with the phantom's exact truth (phantom_comparison.h), against models
// whose error is known: the phantom's own surfaces moved by its exact motion (zero error), the
// same translated (the translation back as Hausdorff distance, the analytic overlap of a shifted
// truncated spheroid as Dice) and scaled about the LV centre (the nested-solid Dice), and bad
// inputs.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "phantom/phantom.h"
#include "phantom/phantom_comparison.h"
#include "phantom/phantom_surfaces.h"
#include "phantom/phantom_truth.h"
#include "test_support.h"

namespace proheart {
namespace {


// A "model" made of the phantom's ED surfaces (edge `edge_mm`): its nodes are the surfaces'
// vertices, its surfaces their triangles, and frame k's displacement is the phantom's exact
// motion to times[k] followed by `perturb` (applied to the moved point).
template <class Perturb>
HeartMotion phantom_model(const Phantom& ph, double edge_mm, const std::vector<double>& times, Perturb&& perturb) {
  const PhantomSurfaces s = phantom_surfaces(ph, 0, {edge_mm});
  HeartMotion m;
  std::vector<std::pair<std::string, const TriMesh*>> parts = {{"lv_endo", &s.lv_endo}, {"epi", &s.epi}};
  if (!ph.params().lv_only) parts.emplace_back("rv_endo", &s.rv_endo);
  Eigen::Index n = 0;
  for (const auto& [name, t] : parts) n += t->V.rows();
  m.mesh.points.resize(n, 3);
  Eigen::Index off = 0;
  for (const auto& [name, t] : parts) {
    m.mesh.points.middleRows(off, t->V.rows()) = t->V;
    m.surfaces[name] = (t->F.array() + static_cast<int>(off)).matrix();
    off += t->V.rows();
  }
  m.times_ms = times;
  for (std::size_t k = 0; k < times.size(); ++k) {
    Points u(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Vec3 X = m.mesh.points.row(i).transpose();
      u.row(i) = (perturb(k, ph.forward(X, times[k])) - X).transpose();
    }
    m.displacements.push_back(u);
  }
  m.model_file = "model.h5";
  m.series_file = "series.h5";
  return m;
}

HeartMotion phantom_model(const Phantom& ph, double edge_mm, const std::vector<double>& times) {
  return phantom_model(ph, edge_mm, times, [](std::size_t, const Vec3& x) { return x; });
}

TEST(PhantomComparison, ThePhantomsOwnSurfacesHaveNoError) {
  const Phantom ph;
  const std::vector<double> times = {0, ph.es_time_ms(), 700};
  PhantomComparisonParams p;
  p.truth_edge_mm = 1.5;  // the model's own edge: the same vertices, moved by the same map
  const PhantomFrameComparison c = compare_with_phantom_frames(phantom_model(ph, 1.5, times), ph, p);
  ASSERT_EQ(c.frames.size(), 3u);
  EXPECT_EQ(c.surfaces, (std::vector<std::string>{"lv_endo", "rv_endo", "epi"}));
  EXPECT_EQ(c.ed_frame, 0);
  EXPECT_EQ(c.es_frame, 1);
  for (const auto& f : c.frames) {
    for (const auto& s : f.surfaces) {
      EXPECT_LT(s.d.hausdorff_mm, 1e-6) << s.surface << " at " << f.time_ms << " ms";
      EXPECT_LT(s.d.mean_mm, 1e-6);
    }
    // The fan cap over the planar base rim and the phantom's base disc are the same polygon.
    EXPECT_GT(f.lv_dice, 1 - 1e-6) << f.time_ms;
    EXPECT_EQ(f.lv_overlap.open_columns, 0);
    // The volume error is the polyhedron's chord deficit alone (< 0.5 % at 1.5 mm edges: see
    // tests/phantom/test_phantom_images.cpp), the model inside the smooth truth.
    EXPECT_LT(f.lv_volume_error_ml, 0);
    EXPECT_GT(f.lv_volume_error_percent, -0.5);
    EXPECT_NEAR(f.lv_volume_truth_ml, ph.lv_volume_ml(f.time_ms), 1e-12);
  }
  std::printf("own surfaces: ES LV volume error %.4f mL (%.3f %%)\n", c.frames[1].lv_volume_error_ml,
              c.frames[1].lv_volume_error_percent);
  // A coarser model (2.5 mm edges) against the truth meshed at the default 1.5 mm: chords only.
  // Each one's largest sagitta is about edge^2 / (8 rho), rho >= 14 mm (the LV apex, a^2 / c at
  // ED): together < 0.08 mm, and the mean a fraction of that.
  const PhantomFrameComparison coarse = compare_with_phantom_frames(phantom_model(ph, 2.5, {0, ph.es_time_ms()}), ph);
  for (const auto& f : coarse.frames) {
    const SurfaceFrameError* lv = f.find("lv_endo");
    ASSERT_TRUE(lv);
    std::printf("2.5 mm model at %.0f ms: lv_endo mean %.4f p95 %.4f hausdorff %.4f mm, dice %.5f\n", f.time_ms,
                lv->d.mean_mm, lv->d.p95_mm, lv->d.hausdorff_mm, f.lv_dice);
    EXPECT_LT(lv->d.hausdorff_mm, (2.5 * 2.5 + 1.5 * 1.5) / (8 * 14.0) + 0.01);
    EXPECT_LT(lv->d.mean_mm, 0.03);
    EXPECT_GT(f.lv_dice, 0.995);
  }
}

// At ED the LV cavity is the truncated spheroid q/a^2 + z^2/c^2 <= 1, z <= h (local z = world z
// for the default placement). Shifted by d across the long axis, each cross-section is a disc of
// radius r(z) overlapping its copy in the lens 2 r^2 acos(d / 2r) - (d/2) sqrt(4r^2 - d^2).
TEST(PhantomComparison, ATranslatedModelGivesTheTranslationBack) {
  const Phantom ph;
  const double d = 2.0;
  const std::vector<double> times = {0, ph.es_time_ms()};
  const HeartMotion m = phantom_model(ph, 1.0, times, [&](std::size_t k, const Vec3& x) {
    return k == 0 ? Vec3(x + Vec3(d, 0, 0)) : x;
  });
  const PhantomFrameComparison c = compare_with_phantom_frames(m, ph);
  const PhantomFrameComparison ref = compare_with_phantom_frames(phantom_model(ph, 1.0, times), ph);
  const auto& P = ph.params();
  const double a = P.lv_endo_radius_mm, cz = P.lv_endo_half_length_mm, h = P.base_height_mm;
  double inter = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double z = -cz + (h + cz) * (i + 0.5) / n;
    const double r = a * std::sqrt(1 - z * z / (cz * cz));
    if (2 * r > d) inter += (2 * r * r * std::acos(d / (2 * r)) - 0.5 * d * std::sqrt(4 * r * r - d * d)) * (h + cz) / n;
  }
  const double V = 1000 * ph.lv_edv_ml();
  const double dice = inter / V;
  const PhantomFrameError& f = c.frames[0];
  const SurfaceFrameError* lv = f.find("lv_endo");
  std::printf("translated %.1f mm: lv_endo mean %.3f p95 %.3f hausdorff %.4f mm; dice %.5f (analytic %.5f)\n", d,
              lv->d.mean_mm, lv->d.p95_mm, lv->d.hausdorff_mm, f.lv_dice, dice);
  // The spheroid's equator points facing the shift are exactly d from the truth; chords 0.005 mm.
  EXPECT_NEAR(lv->d.hausdorff_mm, d, 0.02);
  EXPECT_NEAR(f.find("epi")->d.hausdorff_mm, d, 0.05);
  EXPECT_GT(lv->d.mean_mm, 0.2 * d);
  EXPECT_LT(lv->d.p95_mm, d + 0.02);
  // Dice: the polyhedra's chord deficit (< 0.2 % of the volume at 1 mm) and the 0.5 mm columns.
  EXPECT_NEAR(f.lv_dice, dice, 3e-3);
  // A translation keeps the volume; the other frame is untouched.
  EXPECT_NEAR(f.lv_volume_error_ml, ref.frames[0].lv_volume_error_ml, 1e-9);
  EXPECT_DOUBLE_EQ(c.frames[1].lv_dice, ref.frames[1].lv_dice);
  EXPECT_DOUBLE_EQ(c.frames[1].find("lv_endo")->d.hausdorff_mm, ref.frames[1].find("lv_endo")->d.hausdorff_mm);
}

// Scaled by s < 1 about the LV spheroids' centre: the cavity (star-shaped about it) shrinks
// inside the true one, so Dice = 2 s^3 / (1 + s^3) and the volume error is (s^3 - 1) V; every
// point moves by (1 - s) |x - centre| <= (1 - s) * (largest centre distance) toward the centre.
TEST(PhantomComparison, AScaledModelGivesTheNestedDiceAndVolume) {
  PhantomParams pp;
  pp.lv_only = true;  // and the LV-only variant: no rv_endo to compare
  const Phantom ph(pp);
  const double s = 0.95, t = ph.es_time_ms();
  const Vec3 c0 = ph.center();
  const HeartMotion m = phantom_model(ph, 1.0, {t}, [&](std::size_t, const Vec3& x) { return Vec3(c0 + s * (x - c0)); });
  const PhantomFrameComparison c = compare_with_phantom_frames(m, ph);
  EXPECT_EQ(c.surfaces, (std::vector<std::string>{"lv_endo", "epi"}));
  const PhantomFrameError& f = c.frames[0];
  const double s3 = s * s * s;
  std::printf("scaled %.2f at ES: dice %.5f (analytic %.5f), volume error %.3f %% (analytic %.3f %%)\n", s, f.lv_dice,
              2 * s3 / (1 + s3), f.lv_volume_error_percent, 100 * (s3 - 1));
  EXPECT_NEAR(f.lv_dice, 2 * s3 / (1 + s3), 1e-3);
  EXPECT_NEAR(f.lv_volume_error_percent, 100 * (s3 - 1), 0.5);  // the chord deficit
  EXPECT_NEAR(f.lv_overlap.intersection_mm3, f.lv_overlap.volume_a_mm3, 1e-3 * f.lv_overlap.volume_a_mm3);
  const double far = (ph.apex_epi() - c0).norm();
  for (const auto& e : f.surfaces) {
    EXPECT_LT(e.d.hausdorff_mm, (1 - s) * far + 0.01) << e.surface;
    EXPECT_GT(e.d.mean_mm, 0.2 * (1 - s) * ph.params().lv_endo_radius_mm) << e.surface;
  }
}

TEST(PhantomComparison, BadTruthAndSeriesAreInputErrors) {
  const Phantom ph;
  nlohmann::json truth = phantom_truth_json(ph, {0, 500});
  EXPECT_NO_THROW(phantom_from_truth(truth, "truth.json"));
  nlohmann::json no_params = truth;
  no_params.erase("parameters");
  InputError e = test::input_error([&] { phantom_from_truth(no_params, "truth.json"); }, "no parameters");
  EXPECT_EQ(e.file(), "truth.json");
  EXPECT_EQ(e.field(), "parameters");
  nlohmann::json other = truth;
  other["parameters"]["lv_endo_radius_mm"] = 30;  // not the phantom of this truth's summary
  e = test::input_error([&] { phantom_from_truth(other, "truth.json"); }, "mismatched parameters");
  EXPECT_EQ(e.field(), "summary/lv_edv_ml");
  nlohmann::json bad = truth;
  bad["parameters"]["lv_wall_mm"] = -1;
  EXPECT_EQ(test::input_error([&] { phantom_from_truth(bad, "truth.json"); }, "bad parameter").file(), "truth.json");

  HeartMotion m = phantom_model(ph, 3.0, {0, 1200});
  e = test::input_error([&] { compare_with_phantom_frames(m, ph); }, "time outside the cycle");
  EXPECT_EQ(e.file(), "series.h5");
  EXPECT_EQ(e.field(), "times_ms");
  m.times_ms[1] = 500;
  m.surfaces.erase("lv_endo");
  e = test::input_error([&] { compare_with_phantom_frames(m, ph); }, "no lv_endo");
  EXPECT_EQ(e.file(), "model.h5");
  EXPECT_EQ(e.field(), "surfaces/lv_endo");
}

}  // namespace
}  // namespace proheart
