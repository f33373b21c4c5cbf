// The EP scene schema (ep/scene.h, core/scene_json.h): defaults, every wrong JSON type and
// impossible value as an InputError naming the scene and the exact key path,
// and what a scene resolves to on the synthetic ventricles, each against a truth
// computed here independently (brute-force sphere selections, the analytic d0, label tests).
// The loader and the getters themselves: tests/core/test_scene_json.cpp.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/scene_json.h"
#include "ep/aliev_panfilov.h"
#include "ep/scene.h"
#include "synthetic_ventricles.h"
#include "test_support.h"

namespace proheart {
namespace {

using nlohmann::json;
const std::string kSrc = "scene.json";

using test::input_error;

void expect_field(const std::string& text, const std::string& field) {
  SCOPED_TRACE(text);
  const InputError e = input_error([&] { parse_ep_scene(parse_scene_text(text, kSrc), kSrc); }, text);
  EXPECT_EQ(e.file(), kSrc) << e.what();
  EXPECT_EQ(e.field(), field) << e.what();
  const std::string w = e.what();
  EXPECT_NE(w.find(kSrc + ": " + field), std::string::npos) << w;  // the message names both
}

TEST(EpScene, EmptySceneHasTheDocumentedDefaults) {
  const EpScene s = parse_ep_scene(json::object(), kSrc);
  EXPECT_EQ(s.ep_model, EpModelKind::aliev_panfilov);
  EXPECT_EQ(s.scheme, EpScheme::strang);
  EXPECT_EQ(s.dt_ms, 0.5);
  EXPECT_EQ(s.duration_ms, 500);
  EXPECT_EQ(s.apd_ms, 300);
  EXPECT_FALSE(s.ms_per_unit);
  EXPECT_EQ(s.cv_mm_per_ms, 0.6);
  EXPECT_EQ(s.r, 0.25);
  EXPECT_DOUBLE_EQ(s.cv_across_mm_per_ms, 0.6 * std::sqrt(0.25));
  EXPECT_TRUE(s.calibrate);
  EXPECT_FALSE(s.d0_mm2_per_unit);
  EXPECT_EQ(s.linear_solver, EpLinearSolver::cg);
  EXPECT_TRUE(s.default_sites);
  EXPECT_TRUE(s.stimuli.empty());
  EXPECT_TRUE(s.pathologies.empty());
  EXPECT_EQ(s.save_interval_ms, 5);
  // ms per unit from the APD: the 0D model's APD50 times it is the target.
  const AlievPanfilovParams ap;
  EXPECT_NEAR(ep_ms_per_unit(s) * apd50_model_units(ap), 300, 1e-9);
}

TEST(EpScene, EveryKeyIsRead) {
  const EpScene s = parse_ep_scene(parse_scene_text(R"({
    "ep_model": "eikonal", "scheme": "imex", "dt_ms": 0.25, "duration_ms": 120, "ms_per_unit": 2,
    "cv_mm_per_ms": 0.8, "cv_across_mm_per_ms": 0.2, "r": 0.3, "calibrate": false, "d0": 1.5,
    "linear_solver": "cholmod", "default_sites": false,
    "stimuli": [{"name": "s1", "nodes": [3, 1], "onset_ms": 10, "duration_ms": 2, "amplitude": 2,
                 "period_ms": 300, "count": 3},
                {"center": [1, 2, 3.5], "radius_mm": 7}],
    "pathologies": [{"type": "scar", "labels": [4, 5], "conductivity_factor": 0.3},
                    {"type": "ablation", "center": [0, 1, 2]},
                    {"type": "ectopic", "center": [4, 5, 6], "radius_mm": 3, "onset_ms": 20,
                     "duration_ms": 5, "amplitude": 0.5},
                    {"type": "lbbb"}, {"type": "rbbb"}],
    "outputs": {"save_interval_ms": 0}})", kSrc), kSrc);
  EXPECT_EQ(s.ep_model, EpModelKind::eikonal);
  EXPECT_EQ(s.scheme, EpScheme::semi_implicit);
  EXPECT_EQ(s.dt_ms, 0.25);
  EXPECT_EQ(s.duration_ms, 120);
  ASSERT_TRUE(s.ms_per_unit);
  EXPECT_EQ(*s.ms_per_unit, 2);
  EXPECT_EQ(ep_ms_per_unit(s), 2);
  EXPECT_EQ(s.cv_mm_per_ms, 0.8);
  EXPECT_EQ(s.cv_across_mm_per_ms, 0.2);
  EXPECT_EQ(s.r, 0.3);
  EXPECT_FALSE(s.calibrate);
  EXPECT_EQ(*s.d0_mm2_per_unit, 1.5);
  EXPECT_EQ(s.linear_solver, EpLinearSolver::cholmod);
  EXPECT_FALSE(s.default_sites);
  EXPECT_EQ(s.save_interval_ms, 0);
  ASSERT_EQ(s.stimuli.size(), 2u);
  EXPECT_EQ(s.stimuli[0].name, "s1");
  EXPECT_TRUE(s.stimuli[0].has_nodes);
  EXPECT_EQ(s.stimuli[0].nodes, (std::vector<int>{3, 1}));
  EXPECT_EQ(s.stimuli[0].onset_ms, 10);
  EXPECT_EQ(s.stimuli[0].duration_ms, 2);
  EXPECT_EQ(s.stimuli[0].amplitude, 2);
  EXPECT_EQ(s.stimuli[0].period_ms, 300);
  EXPECT_EQ(s.stimuli[0].count, 3);
  EXPECT_EQ(s.stimuli[1].name, "stimuli[1]");
  EXPECT_FALSE(s.stimuli[1].has_nodes);
  EXPECT_EQ(s.stimuli[1].center_mm, Vec3(1, 2, 3.5));
  EXPECT_EQ(s.stimuli[1].radius_mm, 7);
  EXPECT_EQ(s.stimuli[1].onset_ms, 0);
  EXPECT_EQ(s.stimuli[1].duration_ms, 4);
  EXPECT_EQ(s.stimuli[1].count, 1);
  ASSERT_EQ(s.pathologies.size(), 5u);
  EXPECT_EQ(s.pathologies[0].type, PathologyType::scar);
  EXPECT_TRUE(s.pathologies[0].has_labels);
  EXPECT_EQ(s.pathologies[0].labels, (std::vector<int>{4, 5}));
  EXPECT_EQ(s.pathologies[0].conductivity_factor, 0.3);
  EXPECT_EQ(s.pathologies[1].type, PathologyType::ablation);
  EXPECT_EQ(s.pathologies[1].radius_mm, 5);
  EXPECT_EQ(s.pathologies[1].conductivity_factor, 0);
  EXPECT_EQ(s.pathologies[2].type, PathologyType::ectopic);
  EXPECT_EQ(s.pathologies[2].center_mm, Vec3(4, 5, 6));
  EXPECT_EQ(s.pathologies[2].radius_mm, 3);
  EXPECT_EQ(s.pathologies[2].onset_ms, 20);
  EXPECT_EQ(s.pathologies[2].duration_ms, 5);
  EXPECT_EQ(s.pathologies[2].amplitude, 0.5);
  EXPECT_EQ(s.pathologies[3].type, PathologyType::lbbb);
  EXPECT_EQ(s.pathologies[4].type, PathologyType::rbbb);
  EXPECT_EQ(s.pathologies[4].path, "pathologies[4]");
}

TEST(EpScene, WrongJsonTypesNameTheKeyPath) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"stimuli": [{"nodes": "1,2"}]})", "stimuli[0].nodes"},
      {R"({"stimuli": [{"nodes": [1, "2"]}]})", "stimuli[0].nodes[1]"},
      {R"({"stimuli": [{"nodes": [1, 2.5]}]})", "stimuli[0].nodes[1]"},
      {R"({"stimuli": [{"nodes": [1], "name": 3}]})", "stimuli[0].name"},
      {R"({"stimuli": [{"nodes": [1], "onset_ms": "0"}]})", "stimuli[0].onset_ms"},
      {R"({"stimuli": [{"nodes": [1]}, {"nodes": [1], "count": "2"}]})", "stimuli[1].count"},
      {R"({"stimuli": [{"nodes": [1], "count": 2.5}]})", "stimuli[0].count"},
      {R"({"stimuli": [{"nodes": [1], "duration_ms": null}]})", "stimuli[0].duration_ms"},
      {R"({"stimuli": [{"nodes": [1], "amplitude": [1]}]})", "stimuli[0].amplitude"},
      {R"({"stimuli": [{"nodes": [1], "period_ms": {}}]})", "stimuli[0].period_ms"},
      {R"({"stimuli": [{"center": [1, 2]}]})", "stimuli[0].center"},
      {R"({"stimuli": [{"center": "origin"}]})", "stimuli[0].center"},
      {R"({"stimuli": [{"center": [1, "2", 3]}]})", "stimuli[0].center[1]"},
      {R"({"stimuli": [{"center": [1, 2, 3], "radius_mm": "4"}]})", "stimuli[0].radius_mm"},
      {R"({"stimuli": [{}]})", "stimuli[0].center"},
      {R"({"stimuli": [5]})", "stimuli[0]"},
      {R"({"stimuli": {"nodes": [1]}})", "stimuli"},
      {R"({"pathologies": [{"type": "scar", "labels": "3"}]})", "pathologies[0].labels"},
      {R"({"pathologies": [{"type": "scar", "labels": [3, "4"]}]})", "pathologies[0].labels[1]"},
      {R"({"pathologies": [{"type": "scar", "center": [0, 0]}]})", "pathologies[0].center"},
      {R"({"pathologies": [{"type": "scar", "center": [0, 0, 0], "conductivity_factor": "0"}]})",
       "pathologies[0].conductivity_factor"},
      {R"({"pathologies": [{"type": "ectopic", "center": [0, 0, 0], "onset_ms": "5"}]})",
       "pathologies[0].onset_ms"},
      {R"({"pathologies": [{"type": "lbbb"}, {"type": 3}]})", "pathologies[1].type"},
      {R"({"pathologies": [{}]})", "pathologies[0].type"},
      {R"({"pathologies": ["lbbb"]})", "pathologies[0]"},
      {R"({"pathologies": "lbbb"})", "pathologies"},
      {R"({"ep_model": 3})", "ep_model"},
      {R"({"scheme": ["rk4"]})", "scheme"},
      {R"({"linear_solver": true})", "linear_solver"},
      {R"({"dt_ms": "0.5"})", "dt_ms"},
      {R"({"duration_ms": true})", "duration_ms"},
      {R"({"apd_ms": null})", "apd_ms"},
      {R"({"ms_per_unit": "2"})", "ms_per_unit"},
      {R"({"cv_mm_per_ms": [0.6]})", "cv_mm_per_ms"},
      {R"({"cv_across_mm_per_ms": "0.3"})", "cv_across_mm_per_ms"},
      {R"({"r": "0.25"})", "r"},
      {R"({"d0": "1"})", "d0"},
      {R"({"calibrate": 1})", "calibrate"},
      {R"({"default_sites": "yes"})", "default_sites"},
      {R"({"outputs": [5]})", "outputs"},
      {R"({"outputs": {"save_interval_ms": "5"}})", "outputs.save_interval_ms"},
      {R"([1, 2])", ""},
      {R"("scene")", ""}};
  for (const auto& [text, field] : cases) expect_field(text, field);
}

TEST(EpScene, ImpossibleValuesAndCombinationsNameTheKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      // 1e19 steps: beyond the cap (and beyond a long).
      {R"({"duration_ms": 1e7, "dt_ms": 1e-12})", "dt_ms"},
      {R"({"duration_ms": 50000000.5, "dt_ms": 0.5})", "dt_ms"},  // 1e8 + 1 steps
      {R"({"dt_ms": 0})", "dt_ms"},
      {R"({"dt_ms": -0.5})", "dt_ms"},
      {R"({"apd_ms": 0})", "apd_ms"},
      {R"({"ms_per_unit": -2})", "ms_per_unit"},
      {R"({"apd_ms": 300, "ms_per_unit": 2})", "ms_per_unit"},
      {R"({"cv_mm_per_ms": 0})", "cv_mm_per_ms"},
      {R"({"r": 1.5})", "r"},
      {R"({"r": 0})", "r"},
      {R"({"cv_mm_per_ms": 0.5, "cv_across_mm_per_ms": 0.6})", "cv_across_mm_per_ms"},
      {R"({"d0": 0})", "d0"},
      {R"({"d0": 2, "calibrate": true})", "calibrate"},
      {R"({"ep_model": "bidomain"})", "ep_model"},
      {R"({"scheme": "leapfrog"})", "scheme"},
      {R"({"linear_solver": "lu"})", "linear_solver"},
      {R"({"outputs": {"save_interval_ms": -5}})", "outputs.save_interval_ms"},
      {R"({"outputs": {"every": 3}})", "outputs.every"},
      {R"({"colour": 3})", "colour"},
      {R"({"mechanics": {}})", "mechanics"},  // not an EP key, and no other module claimed it
      {R"({"stimuli": [{"nodes": [-1]}]})", "stimuli[0].nodes[0]"},
      {R"({"stimuli": [{"nodes": [1], "center": [0, 0, 0]}]})", "stimuli[0]"},
      {R"({"stimuli": [{"center": [0, 0, 0], "radius_mm": 0}]})", "stimuli[0].radius_mm"},
      {R"({"stimuli": [{"nodes": [1], "onset_ms": -1}]})", "stimuli[0].onset_ms"},
      {R"({"stimuli": [{"nodes": [1], "duration_ms": 0}]})", "stimuli[0].duration_ms"},
      {R"({"stimuli": [{"nodes": [1], "amplitude": -1}]})", "stimuli[0].amplitude"},
      {R"({"stimuli": [{"nodes": [1], "period_ms": -300}]})", "stimuli[0].period_ms"},
      {R"({"stimuli": [{"nodes": [1], "period_ms": 3, "duration_ms": 4}]})", "stimuli[0].period_ms"},
      {R"({"stimuli": [{"nodes": [1], "count": 0}]})", "stimuli[0].count"},
      {R"({"stimuli": [{"nodes": [1], "count": 1e3}]})", "stimuli[0].count"},  // a float
      {R"({"stimuli": [{"nodes": [1], "count": 99999999999}]})", "stimuli[0].count"},
      {R"({"stimuli": [{"nodes": [1], "colour": 1}]})", "stimuli[0].colour"},
      {R"({"pathologies": [{"type": "fibrosis"}]})", "pathologies[0].type"},
      {R"({"pathologies": [{"type": "scar", "center": [0, 0, 0], "conductivity_factor": -0.1}]})",
       "pathologies[0].conductivity_factor"},
      {R"({"pathologies": [{"type": "scar", "center": [0, 0, 0], "radius_mm": -3}]})", "pathologies[0].radius_mm"},
      {R"({"pathologies": [{"type": "scar", "labels": [1], "center": [0, 0, 0]}]})", "pathologies[0]"},
      {R"({"pathologies": [{"type": "ablation", "center": [0, 0, 0], "conductivity_factor": 0.5}]})",
       "pathologies[0].conductivity_factor"},  // an ablation has no factor: it does not conduct
      {R"({"pathologies": [{"type": "lbbb", "center": [0, 0, 0]}]})", "pathologies[0].center"},
      {R"({"pathologies": [{"type": "ectopic", "labels": [1]}]})", "pathologies[0].labels"},
      {R"({"pathologies": [{"type": "ectopic", "center": [0, 0, 0], "onset_ms": -5}]})", "pathologies[0].onset_ms"},
  };
  for (const auto& [text, field] : cases) expect_field(text, field);
  // A number beyond a double is refused by the parser itself (nlohmann's out_of_range.406).
  for (const char* text : {R"({"duration_ms": 1e400})", R"({"duration_ms": -1e400})"}) {
    const InputError e = input_error([&] { parse_scene_text(text, kSrc); }, text);
    EXPECT_EQ(e.file(), kSrc);
    EXPECT_NE(std::string(e.what()).find("number overflow"), std::string::npos) << e.what();
  }
  // NaN cannot be written in JSON, but a scene built in code (the Python module) can hold it.
  for (const char* key : {"dt_ms", "duration_ms", "apd_ms", "cv_mm_per_ms", "r", "d0"}) {
    const json j = {{key, std::numeric_limits<double>::quiet_NaN()}};
    const InputError e = input_error([&] { parse_ep_scene(j, kSrc); }, key);
    EXPECT_EQ(e.field(), key) << e.what();
  }
  json stim = json::object();
  stim["center"] = json::array({0.0, std::numeric_limits<double>::infinity(), 0.0});
  json inf_center = json::object();
  inf_center["stimuli"] = json::array({stim});
  EXPECT_EQ(input_error([&] { parse_ep_scene(inf_center, kSrc); }, "inf center").field(), "stimuli[0].center[1]");
}

TEST(EpScene, StepCapAndOtherModulesKeys) {
  // Exactly 1e8 steps is allowed; the cap applies to the time-stepped model only.
  EXPECT_NO_THROW(parse_ep_scene(parse_scene_text(R"({"duration_ms": 5e7, "dt_ms": 0.5})", kSrc), kSrc));
  EXPECT_NO_THROW(parse_ep_scene(
      parse_scene_text(R"({"ep_model": "eikonal", "duration_ms": 1e7, "dt_ms": 1e-12})", kSrc), kSrc));
  // Keys another module owns pass the EP parser when it is told so, and only then.
  const json j = parse_scene_text(R"({"ep_model": "eikonal", "mechanics": {"x": 1}, "cycle": 3})", kSrc);
  EXPECT_NO_THROW(parse_ep_scene(j, kSrc, {"mechanics", "cycle"}));
  EXPECT_EQ(input_error([&] { parse_ep_scene(j, kSrc, {"mechanics"}); }, "cycle").field(), "cycle");
  EXPECT_TRUE(ep_scene_keys().count("stimuli"));
  EXPECT_FALSE(ep_scene_keys().count("mechanics"));
}

// --- resolve and build on the synthetic ventricles (LV wall r in [20, 30] mm, z in [0, 60]) ---

struct Model {
  test::SyntheticVentricles v = test::synthetic_ventricles(3, 36, 15);
  std::vector<int> labels;
  Points fibres;
  Model() {
    labels.resize(static_cast<std::size_t>(v.mesh.tet_count()));
    fibres.resize(v.mesh.tet_count(), 3);
    for (Eigen::Index t = 0; t < v.mesh.tet_count(); ++t) {
      labels[static_cast<std::size_t>(t)] = static_cast<int>(t % 3);
      fibres.row(t) << 0, 0, 1;
    }
  }
  Vec3 centroid(Eigen::Index t) const {
    Vec3 c = Vec3::Zero();
    for (int a = 0; a < 4; ++a) c += v.mesh.points.row(v.mesh.tets(t, a)).transpose() / 4;
    return c;
  }
  std::vector<int> nodes_within(const Vec3& c, double r) const {
    std::vector<int> out;
    for (Eigen::Index i = 0; i < v.mesh.point_count(); ++i)
      if ((v.mesh.points.row(i).transpose() - c).norm() <= r) out.push_back(static_cast<int>(i));
    return out;
  }
};

EpScene scene_of(const std::string& text) { return parse_ep_scene(parse_scene_text(text, kSrc), kSrc); }

TEST(EpSceneResolve, StimuliAndPathologiesOnTheMesh) {
  const Model M;
  const TetMesh& mesh = M.v.mesh;
  const Vec3 c(25, 0, 30);
  const EpScene s = scene_of(R"({"default_sites": false,
    "pathologies": [{"type": "scar", "center": [0, 25, 30], "radius_mm": 8, "conductivity_factor": 0.5},
                    {"type": "scar", "labels": [1], "conductivity_factor": 0.5},
                    {"type": "ectopic", "center": [-25, 0, 40], "radius_mm": 6, "onset_ms": 12}],
    "stimuli": [{"name": "s1", "nodes": [0, 5, 7], "onset_ms": 3, "period_ms": 300, "count": 2},
                {"center": [25, 0, 30], "radius_mm": 6}]})");
  const EpStimuli R = resolve_ep_stimuli(s, mesh, M.v.surfaces, M.labels, "heart.h5");
  // Order: (no sites), the scene's stimuli, the ectopic focus.
  ASSERT_EQ(R.stimuli.size(), 3u);
  EXPECT_EQ(R.stimuli[0].name, "s1");
  EXPECT_EQ(R.stimuli[0].nodes, (std::vector<int>{0, 5, 7}));
  EXPECT_EQ(R.stimuli[0].onset_ms, 3);
  EXPECT_EQ(R.stimuli[0].period_ms, 300);
  EXPECT_EQ(R.stimuli[0].count, 2);
  EXPECT_EQ(R.stimuli[1].name, "stimuli[1]");
  auto sorted = [](std::vector<int> v) { std::sort(v.begin(), v.end()); return v; };
  EXPECT_EQ(sorted(R.stimuli[1].nodes), M.nodes_within(c, 6));
  EXPECT_FALSE(R.stimuli[1].nodes.empty());
  EXPECT_EQ(R.stimuli[2].name, "ectopic");
  EXPECT_EQ(R.stimuli[2].onset_ms, 12);
  EXPECT_EQ(sorted(R.stimuli[2].nodes), M.nodes_within(Vec3(-25, 0, 40), 6));
  // Conductivity: 0.5 in the sphere, 0.5 on label 1, 0.25 where both, 1 elsewhere.
  ASSERT_EQ(R.tet_scale.size(), static_cast<std::size_t>(mesh.tet_count()));
  int in_sphere = 0, both = 0;
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    const bool sph = (M.centroid(t) - Vec3(0, 25, 30)).norm() <= 8, lab = M.labels[static_cast<std::size_t>(t)] == 1;
    in_sphere += sph;
    both += sph && lab;
    EXPECT_DOUBLE_EQ(R.tet_scale[static_cast<std::size_t>(t)], (sph ? 0.5 : 1.0) * (lab ? 0.5 : 1.0)) << t;
  }
  EXPECT_GT(in_sphere, 10);
  EXPECT_GT(both, 0);
  ASSERT_EQ(R.built.size(), 5u);
  EXPECT_EQ(R.built[0], "scar (" + std::to_string(in_sphere) + " tets, conductivity x0.500000)");
  EXPECT_EQ(R.built[3], "stimulus s1");
  EXPECT_EQ(R.built[4], "stimulus stimuli[1]");
}

TEST(EpSceneResolve, DefaultSitesAndBundleBranchBlocks) {
  const Model M;
  auto names = [&](const std::string& text) {
    std::vector<std::string> n;
    for (const auto& s : resolve_ep_stimuli(scene_of(text), M.v.mesh, M.v.surfaces, M.labels, "heart.h5").stimuli)
      n.push_back(s.name);
    return n;
  };
  EXPECT_EQ(names("{}"), (std::vector<std::string>{"lv_septal", "lv_anterior_paraseptal", "lv_posterior_paraseptal",
                                                   "rv_anterior"}));
  EXPECT_EQ(names(R"({"pathologies": [{"type": "lbbb"}]})"), (std::vector<std::string>{"rv_anterior"}));
  EXPECT_EQ(names(R"({"pathologies": [{"type": "rbbb"}]})"),
            (std::vector<std::string>{"lv_septal", "lv_anterior_paraseptal", "lv_posterior_paraseptal"}));
  EXPECT_EQ(names(R"({"pathologies": [{"type": "lbbb"}, {"type": "rbbb"}], "stimuli": [{"nodes": [1]}]})"),
            (std::vector<std::string>{"stimuli[0]"}));
}

TEST(EpSceneResolve, ErrorsNameTheSceneOrTheModel) {
  const Model M;
  const TetMesh& mesh = M.v.mesh;
  struct Case { std::string text, file, field; bool labels = true; };
  const std::vector<Case> cases = {
      {R"({"default_sites": false})", kSrc, "stimuli"},
      {R"({"pathologies": [{"type": "lbbb"}, {"type": "rbbb"}]})", kSrc, "stimuli"},
      {R"({"stimuli": [{"nodes": [)" + std::to_string(mesh.point_count()) + "]}]}", kSrc, "stimuli[0].nodes"},
      {R"({"stimuli": [{"nodes": []}]})", kSrc, "stimuli[0]"},
      {R"({"stimuli": [{"center": [500, 0, 0], "radius_mm": 1}]})", kSrc, "stimuli[0]"},
      {R"({"pathologies": [{"type": "scar", "center": [0, 0, 30], "radius_mm": 5}]})", kSrc, "pathologies[0]"},
      {R"({"pathologies": [{"type": "scar", "labels": [7]}]})", kSrc, "pathologies[0]"},
      {R"({"pathologies": [{"type": "ablation", "labels": [1]}]})", "heart.h5", "labels", false},
      {R"({"pathologies": [{"type": "ectopic", "center": [0, 0, 30], "radius_mm": 2}]})", kSrc, "pathologies[0]"}};
  const std::vector<int> no_labels;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const EpScene s = scene_of(c.text);
    const InputError e = input_error(
        [&] { resolve_ep_stimuli(s, mesh, M.v.surfaces, c.labels ? M.labels : no_labels, "heart.h5"); }, c.text);
    EXPECT_EQ(e.file(), c.file) << e.what();
    EXPECT_EQ(e.field(), c.field) << e.what();
  }
  // Default sites need the endocardial surfaces.
  const InputError e = input_error([&] { resolve_ep_stimuli(scene_of("{}"), mesh, {}, M.labels, "heart.h5"); }, "no surfaces");
  EXPECT_EQ(e.file(), "heart.h5");
}

TEST(EpSceneBuild, EikonalParameters) {
  const Model M;
  const EpScene s = scene_of(R"({"ep_model": "eikonal", "cv_mm_per_ms": 0.8, "cv_across_mm_per_ms": 0.2, "r": 0.3,
    "pathologies": [{"type": "ablation", "labels": [2]}], "stimuli": [{"nodes": [4], "onset_ms": 9}]})");
  const EpSetup S = build_ep_setup(s, M.v.mesh, M.v.surfaces, M.labels, M.fibres, "heart.h5");
  EXPECT_EQ(S.ep_model, EpModelKind::eikonal);
  EXPECT_EQ(S.eikonal.cv_mm_per_ms, 0.8);
  EXPECT_DOUBLE_EQ(S.eikonal.r, 0.0625);  // (0.2 / 0.8)^2: the velocities, not the scene's r
  EXPECT_EQ(S.r, 0.3);
  EXPECT_EQ(S.eikonal.fibres, M.fibres);
  ASSERT_EQ(S.eikonal.tet_scale.size(), M.labels.size());
  for (std::size_t t = 0; t < M.labels.size(); ++t) EXPECT_EQ(S.eikonal.tet_scale[t], M.labels[t] == 2 ? 0.0 : 1.0);
  ASSERT_EQ(S.eikonal.sources.size(), 5u);  // four sites and the stimulus
  EXPECT_EQ(S.eikonal.sources[4].nodes, std::vector<int>{4});
  EXPECT_EQ(S.eikonal.sources[4].time_ms, 9);
  EXPECT_EQ(S.eikonal.sources[3].time_ms, 5);  // the RV site starts 5 ms late
  const json sum = ep_setup_summary(S);
  EXPECT_EQ(sum["ep_model"], "eikonal");
  EXPECT_EQ(sum["r"].get<double>(), 0.3);
  EXPECT_EQ(sum["cv_across_target_mm_per_ms"].get<double>(), 0.2);
  EXPECT_EQ(sum["built"].size(), 6u);
  EXPECT_FALSE(sum.contains("d0_mm2_per_unit"));
  // The curvature correction is off unless asked for; asked for, the scene's d is used as is.
  EXPECT_EQ(S.eikonal.curvature_mm2_per_ms, 0.0);
  EXPECT_EQ(sum["eikonal_curvature_mm2_per_ms"].get<double>(), 0.0);
  const EpSetup curved = build_ep_setup(scene_of(R"({"ep_model": "eikonal", "eikonal_curvature_mm2_per_ms": 0.44})"),
                                        M.v.mesh, M.v.surfaces, M.labels, M.fibres, "heart.h5");
  EXPECT_EQ(curved.eikonal.curvature_mm2_per_ms, 0.44);
}

TEST(EpSceneBuild, AlievPanfilovParameters) {
  const Model M;
  // d0 given: used as is.
  EpSetup S = build_ep_setup(scene_of(R"({"scheme": "rk4", "dt_ms": 0.1, "duration_ms": 50, "ms_per_unit": 2,
    "d0": 3, "r": 0.4, "linear_solver": "cholmod", "outputs": {"save_interval_ms": 10}})"),
                             M.v.mesh, M.v.surfaces, M.labels, M.fibres, "heart.h5");
  EXPECT_EQ(S.monodomain.conductivity.d0, 3);
  EXPECT_EQ(S.monodomain.conductivity.r, 0.4);
  EXPECT_EQ(S.monodomain.conductivity.fibres, M.fibres);
  EXPECT_TRUE(S.monodomain.conductivity.tet_scale.empty());
  EXPECT_EQ(S.monodomain.scheme, EpScheme::rk4);
  EXPECT_EQ(S.monodomain.dt_ms, 0.1);
  EXPECT_EQ(S.monodomain.units.ms_per_unit, 2);
  EXPECT_EQ(S.monodomain.linear_solver, EpLinearSolver::cholmod);
  EXPECT_EQ(S.run.duration_ms, 50);
  EXPECT_EQ(S.run.save_interval_ms, 10);
  EXPECT_EQ(S.run.stimuli.size(), 4u);
  EXPECT_FALSE(S.calibration);
  EXPECT_EQ(S.stimuli.built.back(), "d0 from the scene");
  json sum = ep_setup_summary(S);
  EXPECT_EQ(sum["d0_mm2_per_unit"].get<double>(), 3);
  EXPECT_EQ(sum["d0_mm2_per_ms"].get<double>(), 1.5);
  EXPECT_EQ(sum["scheme"], "rk4");
  EXPECT_EQ(sum["dt_ms"].get<double>(), 0.1);
  // No calibration: the continuum bistable front, c = sqrt(k d0 / 2) (1 - 2a) in model units
  // (k = 8, a = 0.15), so d0 = 2 (cv ms_per_unit / 0.7)^2 / 8.
  S = build_ep_setup(scene_of(R"({"calibrate": false, "ms_per_unit": 2.5, "cv_mm_per_ms": 0.7})"), M.v.mesh,
                     M.v.surfaces, M.labels, M.fibres, "heart.h5");
  const double c = 0.7 * 2.5 / 0.7;
  EXPECT_NEAR(S.monodomain.conductivity.d0, 2 * c * c / 8, 1e-12);
  EXPECT_EQ(S.monodomain.conductivity.r, 0.25);
  EXPECT_EQ(S.stimuli.built.size(), 4u);  // the sites only
  // Fibres are required; ep_model none builds nothing and needs none.
  const InputError e = input_error(
      [&] { build_ep_setup(scene_of("{}"), M.v.mesh, M.v.surfaces, M.labels, Points(), "heart.h5"); }, "fibres");
  EXPECT_EQ(e.file(), "heart.h5");
  EXPECT_EQ(e.field(), "fibres");
  S = build_ep_setup(scene_of(R"({"ep_model": "none"})"), M.v.mesh, M.v.surfaces, {}, Points(), "heart.h5");
  EXPECT_EQ(S.ep_model, EpModelKind::none);
  EXPECT_TRUE(S.stimuli.stimuli.empty());
  EXPECT_TRUE(S.stimuli.built.empty());
}

TEST(EpSceneHelpers, MillivoltsAndActivationStatistics) {
  const ApUnits units;  // -80 + 100 u
  const Eigen::VectorXd v = u_to_mV(frame_vector({0.0f, 1.0f, 0.5f, 0.25f}), units);
  ASSERT_EQ(v.size(), 4);
  EXPECT_DOUBLE_EQ(v[0], -80);
  EXPECT_DOUBLE_EQ(v[1], 20);
  EXPECT_DOUBLE_EQ(v[2], -30);
  EXPECT_DOUBLE_EQ(v[3], -55);
  const std::vector<double> act = {-1, 5, 12.5, 3, -1};
  ActivationStats st = activation_stats(act);
  EXPECT_EQ(st.activated, 3);
  EXPECT_EQ(st.nodes, 5);
  EXPECT_EQ(st.first_ms, 3);
  EXPECT_EQ(st.last_ms, 12.5);
  EXPECT_EQ(st.total_ms, 9.5);
  const std::vector<double> none = {-1, -1};
  st = activation_stats(none);
  EXPECT_EQ(st.activated, 0);
  EXPECT_EQ(st.total_ms, 0);
}

}  // namespace
}  // namespace proheart
