// An LV-only scene, as short-axis cine contours give it (issue 12: no RV; LV fibres by rule;
// LV early-activation sites; AHA segments from the LV alone), through meshing, simulation and
// segmentation, with the tools a user runs, against the exact truth of the LV-only phantom
// (make-phantom with "lv_only": true: the biventricular phantom's LV, its motion unchanged).
//
// The phantom is placed as a heart lies in scanner coordinates (RAS: the long axis from the apex
// at the patient's left, front and below toward the base at the right, back and above; the RV
// toward the patient's right and front), so the septum the anatomy takes from its prior
// (lib/anatomy/lv_axes.h, kSeptumPriorRas) is the phantom's own septal direction.

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include <nlohmann/json.hpp>

#include "io/heart_model_io.h"
#include "io/time_series.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

using test::read_json;

// Apex -> base, as in the Sunnybrook cine (its slice normal, base to apex, is
// (-0.63, 0.66, -0.41)); the RV toward the patient's right and front.
constexpr const char* kParams = R"({"lv_only": true, "long_axis": [0.63, -0.66, 0.41], "rv_direction": [1, 1, 0]})";

struct LvCase {
  fs::path dir, model, fine_model, cine, truth;
};

// Made once per build tree and shared by the tests of this file.
const LvCase& lv_case() {
  static const LvCase c = [] {
    const fs::path dir = test::shared_case("lv-only-case-v1", {"mesh-from-image", "make-phantom"}, [](const fs::path& mine) {
      const std::string d = mine.string();
      std::ofstream(mine / "lv.json") << kParams;
      auto ok = [](const test::CommandResult& r) { EXPECT_EQ(r.status, 0) << r.output; };
      ok(test::run_tool("make-phantom", "--out '" + d + "/ed' --params '" + d +
                                            "/lv.json' --modality labels --static --spacing 2 2 2 --no-surfaces -q"));
      ok(test::run_tool("make-phantom", "--out '" + d + "/cine' --params '" + d +
                                            "/lv.json' --modality mri --spacing 1.5 1.5 8 --frames 10 --snr 25 --seed 5 "
                                            "--no-surfaces -q"));
      // LV blood is label 2 of the phantom's label image, the myocardium 1.
      ok(test::run_tool("mesh-from-image", "'" + d + "/ed/labels.nii.gz' --labels 1 --lv-label 2 --cell-size 7 "
                                               "--facet-size 6 --facet-distance 1 --decimate-faces 3000 --out '" + d +
                                               "/m' -q"));
      ok(test::run_tool("mesh-from-image", "'" + d + "/ed/labels.nii.gz' --labels 1 --lv-label 2 --out '" + d + "/fine' -q"));
    });
    LvCase c;
    c.dir = dir;
    c.model = dir / "m" / "heart.h5";
    c.fine_model = dir / "fine" / "heart.h5";
    c.cine = dir / "cine" / "image.nii.gz";
    c.truth = dir / "cine" / "truth.json";
    return c;
  }();
  return c;
}

double angle_deg(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

}  // namespace

TEST(LvOnly, TheModelHasNoRvAndItsSeptalSegmentsFaceThePhantomsSeptum) {
  const LvCase& c = lv_case();
  const HeartModel m = read_heart_model(c.fine_model);
  EXPECT_EQ(m.surfaces.count("rv_endo"), 0u);
  for (const char* s : {"lv_endo", "epi", "base"}) {
    ASSERT_TRUE(m.surfaces.count(s)) << s;
    EXPECT_GT(m.surfaces.at(s).rows(), 0) << s;
  }
  const auto& axes = m.metadata["anatomy"]["lv_axes"];
  EXPECT_FALSE(axes["has_rv"].get<bool>());
  EXPECT_NE(axes["septum"].get<std::string>().find("prior"), std::string::npos);
  // The phantom's frame: long axis apex -> base, rv_direction orthogonalised to it.
  const nlohmann::json truth = read_json(c.truth);
  const auto& g = truth["geometry"];
  const Vec3 la(g["long_axis"][0].get<double>(), g["long_axis"][1].get<double>(), g["long_axis"][2].get<double>());
  const Vec3 rv(g["rv_direction"][0].get<double>(), g["rv_direction"][1].get<double>(), g["rv_direction"][2].get<double>());
  const Vec3 centre(g["center_mm"][0].get<double>(), g["center_mm"][1].get<double>(), g["center_mm"][2].get<double>());
  // Every segment 1..17 is present (no RV free wall to leave out: none is 0).
  std::vector<double> vol(18, 0.0);
  std::vector<Vec3> centroid(18, Vec3::Zero());
  for (Eigen::Index t = 0; t < m.mesh.tet_count(); ++t) {
    const Vec3 p0 = m.mesh.points.row(m.mesh.tets(t, 0)), p1 = m.mesh.points.row(m.mesh.tets(t, 1)),
               p2 = m.mesh.points.row(m.mesh.tets(t, 2)), p3 = m.mesh.points.row(m.mesh.tets(t, 3));
    const double v = std::abs((p1 - p0).cross(p2 - p0).dot(p3 - p0)) / 6;
    const int s = m.aha[static_cast<std::size_t>(t)];
    vol[static_cast<std::size_t>(s)] += v;
    centroid[static_cast<std::size_t>(s)] += v * (p0 + p1 + p2 + p3) / 4;
  }
  EXPECT_EQ(vol[0], 0.0) << "an LV-only model has no RV free wall";
  for (int s = 1; s <= 17; ++s) EXPECT_GT(vol[static_cast<std::size_t>(s)], 0.0) << "segment " << s;
  // The septal segments (2, 3, 8, 9 and apical 14) lie toward the phantom's RV direction, the
  // lateral ones (5, 6, 11, 12, 16) away from it, the anterior (1, 7, 13) at +90 degrees.
  auto direction = [&](std::initializer_list<int> segs) {
    Vec3 c0 = Vec3::Zero();
    double v = 0;
    for (int s : segs) c0 += centroid[static_cast<std::size_t>(s)], v += vol[static_cast<std::size_t>(s)];
    const Vec3 d = c0 / v - centre;
    return Vec3(d - d.dot(la) * la);
  };
  const double septal = angle_deg(direction({2, 3, 8, 9, 14}), rv);
  const double lateral = angle_deg(direction({5, 6, 11, 12, 16}), -rv);
  const Vec3 anterior = rv.cross(-la);  // rv_direction x (base -> apex axis)
  const double ant = angle_deg(direction({1, 7, 13}), anterior);
  std::printf("septal segments %.1f deg from the phantom's septum, lateral %.1f deg from its opposite, anterior %.1f deg\n",
              septal, lateral, ant);
  // A sector's centroid is off its centre line by the mesh's asymmetry only: a few degrees.
  EXPECT_LT(septal, 10.0);
  EXPECT_LT(lateral, 10.0);
  EXPECT_LT(ant, 10.0);
}

TEST(LvOnly, ElectrophysiologyStartsAtTheThreeLvSitesAndActivatesTheWholeWall) {
  const LvCase& c = lv_case();
  const fs::path d = test::temp_dir();
  std::ofstream(d / "ep.json") << "{}";
  const auto r = test::run_tool("simulate-heart", "'" + c.fine_model.string() + "' --scene '" + (d / "ep.json").string() +
                                                      "' --out '" + (d / "run").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json s = read_json(d / "run" / "summary.json");
  int sites = 0;
  for (const auto& b : s["built"]) sites += b.get<std::string>().rfind("site ", 0) == 0;
  EXPECT_EQ(sites, 3) << s["built"].dump();
  EXPECT_EQ(s["activated_nodes"].get<long>(), s["nodes"].get<long>());
  // The sites are septal and paraseptal: the wall activates from the septum outward, so the
  // last tenth of the nodes to activate lies on the lateral wall, opposite the phantom's septum.
  const TimeSeries ts = read_time_series(d / "run" / "ep.h5");
  ASSERT_TRUE(ts.static_point_fields.count("activation_time_ms"));
  const Eigen::VectorXd& at = ts.static_point_fields.at("activation_time_ms");
  std::vector<double> sorted(at.data(), at.data() + at.size());
  std::sort(sorted.begin(), sorted.end());
  const double late = sorted[sorted.size() * 9 / 10];
  const nlohmann::json truth = read_json(c.truth);
  const auto& g = truth["geometry"];
  auto v3 = [](const nlohmann::json& a) { return Vec3(a[0].get<double>(), a[1].get<double>(), a[2].get<double>()); };
  const Vec3 la = v3(g["long_axis"]), rv = v3(g["rv_direction"]), centre = v3(g["center_mm"]);
  Vec3 sum = Vec3::Zero();
  for (Eigen::Index i = 0; i < at.size(); ++i)
    if (at[i] >= late) {
      const Vec3 d0 = ts.mesh.points.row(i).transpose() - centre;
      sum += (d0 - d0.dot(la) * la).normalized();
    }
  const double from_lateral = angle_deg(sum, -rv);
  std::printf("total activation %.1f ms; the last 10 %% of nodes lie %.1f deg from the lateral direction\n",
              s["total_activation_time_ms"].get<double>(), from_lateral);
  EXPECT_LT(from_lateral, 45.0);
}

TEST(LvOnly, AHeartbeatEjectsFromTheLvAlone) {
  const LvCase& c = lv_case();
  const fs::path d = test::temp_dir();
  std::ofstream(d / "beat.json") << R"({"ep_model": "eikonal", "mechanics": "active"})";
  const auto r = test::run_tool("simulate-heart", "'" + c.fine_model.string() + "' --scene '" + (d / "beat.json").string() +
                                                      "' --out '" + (d / "run").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  std::printf("%s", r.output.c_str());
  const nlohmann::json s = read_json(d / "run" / "summary.json");
  const auto& mech = s["mechanics"];
  EXPECT_FALSE(mech.contains("rv")) << mech.dump();
  const double ef = mech["lv"]["ef_percent"].get<double>();
  std::printf("LV-only beat: EF %.1f %%\n", ef);
  // The same contraction law and loads as the biventricular default (EF 55 %): an LV alone,
  // with the same wall, ejects in the same physiological range.
  EXPECT_GT(ef, 40.0);
  EXPECT_LT(ef, 70.0);
}

TEST(LvOnly, SegmentSequenceFollowsTheLvVolumesOfTheCine) {
  const LvCase& c = lv_case();
  const fs::path d = test::temp_dir();
  const auto r = test::run_tool("segment-sequence", "'" + c.model.string() + "' '" + c.cine.string() + "' -o '" +
                                                        (d / "seg").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  std::printf("%s", r.output.c_str());
  const nlohmann::json s = read_json(d / "seg" / "summary.json");
  const nlohmann::json truth = read_json(c.truth);
  const auto& fr = s["frames_record"];
  const auto& tf = truth["frames"];
  ASSERT_EQ(fr.size(), tf.size());
  double vmax = 0, vmin = 1e300, tmax = 0, tmin = 1e300, worst = 0;
  for (std::size_t k = 0; k < fr.size(); ++k) {
    const double v = fr[k]["lv_volume_ml"].get<double>(), vt = tf[k]["lv_volume_ml"].get<double>();
    std::printf("frame %zu: LV %.1f mL (truth %.1f)\n", k, v, vt);
    vmax = std::max(vmax, v), vmin = std::min(vmin, v), tmax = std::max(tmax, vt), tmin = std::min(tmin, vt);
    worst = std::max(worst, std::abs((v - fr[0]["lv_volume_ml"].get<double>()) - (vt - tf[0]["lv_volume_ml"].get<double>())));
  }
  const double ef = 100 * (vmax - vmin) / vmax, ef_true = 100 * (tmax - tmin) / tmax;
  std::printf("LV-only segmentation: EF %.1f %% (truth %.1f), worst stroke-volume error %.1f mL\n", ef, ef_true, worst);
  // The biventricular case's pro-active error on the same coarse mesh is -5.2 points.
  EXPECT_NEAR(ef, ef_true, 7.0);
}

}  // namespace proheart
