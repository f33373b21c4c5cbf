// simulate-heart end to end: a synthetic LV/RV model written by h5py (an independent writer of
// the heart-model layout), eikonal and Aliev-Panfilov scenes, outputs read back by h5py, a
// bundle branch block that must delay activation, and scene errors (exit 2, no output left).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

#include "synthetic_ventricles.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

// The synthetic ventricles (synthetic_ventricles.h: LV wall r in [20, 30] mm, z in [0, 60],
// apex closed at z = 0, base z = 60, RV patch on the outer +x side) with circumferential
// fibres; written as text, converted to the .h5 layout by h5py.
test::SyntheticVentricles model_geometry() { return test::synthetic_ventricles(3, 36, 15); }

fs::path write_model(const fs::path& dir) {
  const auto v = model_geometry();
  const TetMesh& m = v.mesh;
  std::ofstream fp(dir / "points.txt"), ft(dir / "tets.txt"), ff(dir / "fibres.txt");
  fp.precision(17);
  for (Eigen::Index i = 0; i < m.point_count(); ++i) fp << m.points.row(i) << '\n';
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) {
    ft << m.tets.row(t) << '\n';
    Vec3 c = Vec3::Zero();
    for (int a = 0; a < 4; ++a) c += m.points.row(m.tets(t, a)).transpose() / 4;
    const double th = std::atan2(c.y(), c.x());
    ff << -std::sin(th) << ' ' << std::cos(th) << " 0\n";
  }
  for (const auto& [name, tris] : v.surfaces) std::ofstream(dir / (name + ".txt")) << tris << '\n';
  fp.close(); ft.close(); ff.close();
  const fs::path h5 = dir / "heart.h5";
  const auto r = test::run_python("import numpy as np, h5py, json\nd='" + dir.string() + "'\n" + R"(
with h5py.File(d + '/heart.h5', 'w') as f:
    f.attrs['format'] = 'proheart-heart-model'
    f.attrs['format_version'] = 1
    f.attrs['metadata'] = json.dumps({'units': {'length': 'mm'}})
    f['mesh/points'] = np.loadtxt(d + '/points.txt')
    f['mesh/tets'] = np.loadtxt(d + '/tets.txt', dtype=np.int32)
    fib = np.loadtxt(d + '/fibres.txt')
    f['cells/fibres'] = fib / np.linalg.norm(fib, axis=1)[:, None]
    for s in ('lv_endo', 'rv_endo', 'base'):
        f['surfaces/' + s] = np.loadtxt(d + '/' + s + '.txt', dtype=np.int32)
)");
  EXPECT_EQ(r.status, 0) << r.output;
  return h5;
}

fs::path scene(const fs::path& dir, const std::string& name, const std::string& json) {
  std::ofstream(dir / name) << json;
  return dir / name;
}

using test::q;

double total_activation(const fs::path& out) {
  const auto r = test::run_python("import json\nprint(json.load(open('" + (out / "summary.json").string() +
                                  "'))['total_activation_time_ms'])");
  EXPECT_EQ(r.status, 0) << r.output;
  return std::stod(r.output);
}

TEST(SimulateHeart, EikonalAndAlievPanfilovScenes) {
  const fs::path d = test::temp_dir();
  const fs::path model = write_model(d);
  // Eikonal, normal and LBBB.
  const auto eik = scene(d, "eik.json", R"({"ep_model": "eikonal", "cv_mm_per_ms": 0.6, "r": 0.25})");
  auto r = test::run_tool("simulate-heart", q(model) + " --scene " + q(eik) + " --out " + q(d / "eik"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("total activation time"), std::string::npos) << r.output;
  const auto lbbb = scene(d, "lbbb.json", R"({"ep_model": "eikonal", "pathologies": [{"type": "lbbb"}]})");
  r = test::run_tool("simulate-heart", q(model) + " --scene " + q(lbbb) + " --out " + q(d / "lbbb"));
  ASSERT_EQ(r.status, 0) << r.output;
  const double t_normal = total_activation(d / "eik"), t_lbbb = total_activation(d / "lbbb");
  std::printf("  eikonal total activation: normal %.1f ms, LBBB %.1f ms\n", t_normal, t_lbbb);
  EXPECT_GT(t_lbbb, t_normal + 5);
  // Aliev-Panfilov, semi-implicit, with u(t) frames; read back by h5py. The conductivity is
  // calibrated on cables of the model's mean edge (~4.6 mm) for 0.6 / 0.3 mm/ms.
  const auto ap = scene(d, "ap.json", R"({"ep_model": "aliev-panfilov", "scheme": "semi_implicit", "dt_ms": 0.25,
    "duration_ms": 200, "apd_ms": 300, "cv_mm_per_ms": 0.6, "cv_across_mm_per_ms": 0.3,
    "outputs": {"save_interval_ms": 40}})");
  r = test::run_tool("simulate-heart", q(model) + " --scene " + q(ap) + " --out " + q(d / "ap"));
  ASSERT_EQ(r.status, 0) << r.output;
  std::printf("  %s", r.output.substr(r.output.rfind("simulate-heart:")).c_str());
  {
    const auto c = test::run_python("import json\nc = json.load(open('" + (d / "ap" / "summary.json").string() +
                                    "'))['calibration']\nprint(c['cv_along'], c['cv_across'], c['r'])");
    ASSERT_EQ(c.status, 0) << c.output;
    std::istringstream is(c.output);
    double along = 0, across = 0, rc = 0;
    is >> along >> across >> rc;
    EXPECT_NEAR(along, 0.6, 0.6 * 0.005 + 1e-9);  // the calibration's tolerance
    EXPECT_NEAR(across, 0.3, 0.3 * 0.005 + 1e-9);
    EXPECT_GT(rc, 0.25);  // a coarse mesh needs more transverse conductivity than the continuum
  }
  EXPECT_NE(r.output.find("built: aliev-panfilov"), std::string::npos) << r.output;
  const auto py = test::run_python("import h5py, numpy as np\nf = h5py.File('" + (d / "ap" / "ep.h5").string() + "')\n" + R"(
a = f['static/activation_time_ms'][...]
t = f['times_ms'][...]
u = [f['steps/%06d/u' % k][...] for k in range(len(t))]
v = f['steps/%06d/V_mV' % (len(t) - 1)][...]
print(len(t), t[-1], (a >= 0).mean(), a[a >= 0].min(), np.isfinite(np.array(u)).all(), abs(v - (100 * u[-1] - 80)).max())
)");
  ASSERT_EQ(py.status, 0) << py.output;
  std::istringstream is(py.output);
  double nsteps, tlast, frac, amin, vdiff;
  std::string finite;
  is >> nsteps >> tlast >> frac >> amin >> finite >> vdiff;
  EXPECT_EQ(nsteps, 6);  // 0, 40, ..., 200 ms
  EXPECT_NEAR(tlast, 200, 1e-9);
  EXPECT_GT(frac, 0.99);  // the whole model activated within 200 ms
  EXPECT_LT(amin, 2.0);   // sites fire at once
  EXPECT_EQ(finite, "True");
  EXPECT_LT(vdiff, 1e-4);
}

TEST(SimulateHeart, SceneErrorsExit2WithoutOutput) {
  const fs::path d = test::temp_dir();
  const fs::path model = write_model(d);
  struct Bad { std::string json, needle; };
  const std::vector<Bad> bad = {
      {R"({"ep_model": "eikonal", "colour": 3})", "colour"},
      {R"({"ep_model": "bidomain"})", "ep_model"},
      {R"({"scheme": "leapfrog"})", "scheme"},
      {R"({"dt_ms": -1})", "dt_ms"},
      {R"({"scheme": "rk4", "dt_ms": 5, "d0": 2})", "dt_ms"},
      {R"({"ep_model": "eikonal", "pathologies": [{"type": "scar", "center": [0, 0], "radius_mm": 3}]})", "center"},
      {R"({"ep_model": "eikonal", "pathologies": [{"type": "lbbb"}, {"type": "rbbb"}]})", "stimuli"},
      {R"({"outputs": {"every": 3}})", "outputs.every"},
      {"{not json", "JSON"}};
  for (std::size_t i = 0; i < bad.size(); ++i) {
    const auto s = scene(d, "bad" + std::to_string(i) + ".json", bad[i].json);
    const fs::path out = d / ("out" + std::to_string(i));
    const auto r = test::run_tool("simulate-heart", q(model) + " --scene " + q(s) + " --out " + q(out));
    EXPECT_EQ(r.status, 2) << bad[i].json << "\n" << r.output;
    EXPECT_NE(r.output.find(bad[i].needle), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out / "ep.h5")) << bad[i].json;
    EXPECT_FALSE(fs::exists(out / "summary.json")) << bad[i].json;
  }
}

// An explicit step above the stability bound is refused with a step that works: the conductivity
// is calibrated for the step, so the bound the first refusal reports moves with the step (the
// advised 0.43 ms of a 2 ms forward-Euler scene used to be refused in turn, at 0.36 ms). The
// advice is run as given and must pass.
TEST(SimulateHeart, TheAdvisedExplicitStepIsAStepThatWorks) {
  const fs::path d = test::temp_dir();
  const fs::path model = write_model(d);
  const auto s = scene(d, "fe.json", R"({"scheme": "forward_euler", "dt_ms": 2, "duration_ms": 20})");
  auto r = test::run_tool("simulate-heart", q(model) + " --scene " + q(s) + " -o " + q(d / "fe"));
  ASSERT_EQ(r.status, 2) << r.output;
  const std::string key = "dt_ms = ";
  const auto at = r.output.rfind(key);
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_NE(r.output.find(s.string() + ": dt_ms: "), std::string::npos) << r.output;  // names the scene, not "cable"
  const double advice = std::stod(r.output.substr(at + key.size()));
  EXPECT_GT(advice, 0.0);
  EXPECT_LT(advice, 2.0);
  const auto s2 = scene(d, "fe2.json", R"({"scheme": "forward_euler", "duration_ms": 20, "dt_ms": )" +
                                          std::to_string(advice) + "}");
  r = test::run_tool("simulate-heart", q(model) + " --scene " + q(s2) + " -o " + q(d / "fe2") + " -q");
  EXPECT_EQ(r.status, 0) << "advised dt_ms " << advice << ":\n" << r.output;
}

// Two hard cases that used to mislead: a stimulus of absurd amplitude blew up and the message
// blamed the step (exit 3 now names the stimulus and says a smaller step does not help); a
// scar over the whole heart ran to exit 0 with only the stimulated nodes active (still exit 0,
// a valid scene, but the run says so on stderr and in summary.json's "built").
TEST(SimulateHeart, AHugeStimulusIsNamedAndAWholeHeartScarIsSaid) {
  const fs::path d = test::temp_dir();
  const fs::path model = write_model(d);
  const auto big = scene(d, "big.json", R"({"duration_ms": 10, "default_sites": false,
      "stimuli": [{"name": "huge", "nodes": [0, 1, 2, 3], "amplitude": 1000, "duration_ms": 4}]})");
  auto r = test::run_tool("simulate-heart", q(model) + " --scene " + q(big) + " -o " + q(d / "big"));
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_NE(r.output.find("stimulus huge"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("a smaller step does not help"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "big" / "ep.h5"));
  const auto scar = scene(d, "scar.json", R"({"duration_ms": 60,
      "pathologies": [{"type": "scar", "center": [0, 0, 0], "radius_mm": 10000, "conductivity_factor": 0}]})");
  r = test::run_tool("simulate-heart", q(model) + " --scene " + q(scar) + " -o " + q(d / "scar"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("only the stimulated nodes will activate"), std::string::npos) << r.output;
  std::ifstream f(d / "scar" / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(f);
  bool said = false;
  for (const auto& b : summary["built"]) said = said || b.get<std::string>().find("no conduction") != std::string::npos;
  EXPECT_TRUE(said) << summary["built"].dump();
  EXPECT_LT(summary["activated_nodes"].get<double>(), 0.5 * summary["nodes"].get<double>());
}

// Values of the wrong JSON type anywhere in the scene (a raw json type_error, exit 1, before the
// schema moved to lib/ep/scene.h), a step count beyond the cap and a scene nested 300,000 deep
// (a stack overflow before the loader's depth cap): exit 2 naming the scene and the key path.
TEST(SimulateHeart, WrongSceneTypesExit2NamingTheKey) {
  const fs::path d = test::temp_dir();
  const fs::path model = write_model(d);
  struct Bad { std::string json, needle; };
  const std::vector<Bad> bad = {
      {R"({"stimuli": [{"nodes": "1,2"}]})", "stimuli[0].nodes"},
      {R"({"stimuli": [{"nodes": [1], "name": 3}]})", "stimuli[0].name"},
      {R"({"stimuli": [{"nodes": [1], "onset_ms": "0"}]})", "stimuli[0].onset_ms"},
      {R"({"stimuli": [{"nodes": [1], "count": "2"}]})", "stimuli[0].count"},
      {R"({"stimuli": [{"nodes": [1], "count": 2.5}]})", "stimuli[0].count"},
      {R"({"pathologies": [{"type": "scar", "labels": "3"}]})", "pathologies[0].labels"},
      {R"({"pathologies": [{"type": "ectopic", "center": [-25, 0, 40], "onset_ms": "5"}]})", "pathologies[0].onset_ms"},
      {R"({"stimuli": [{"center": [0, 25]}]})", "stimuli[0].center"},
      {R"({"duration_ms": 1e7, "dt_ms": 1e-12})", "dt_ms"},
      {std::string(300000, '[') + std::string(300000, ']'), "nested deeper than"}};
  for (std::size_t i = 0; i < bad.size(); ++i) {
    const auto s = scene(d, "bad" + std::to_string(i) + ".json", bad[i].json);
    const fs::path out = d / ("out" + std::to_string(i));
    const auto r = test::run_tool("simulate-heart", q(model) + " --scene " + q(s) + " --out " + q(out));
    EXPECT_EQ(r.status, 2) << bad[i].json.substr(0, 80) << "\n" << r.output;
    std::string want = s.string();  // "file: key"
    want += ": ";
    want += bad[i].needle;
    EXPECT_NE(r.output.find(want), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out)) << "output folder made for a bad scene: " << bad[i].json.substr(0, 80);
  }
}

// The activation map a run wrote (static/activation_time_ms, -1 = never activated), read by h5py.
std::vector<double> activation_map(const fs::path& out) {
  const auto r = test::run_python("import h5py\nf = h5py.File('" + (out / "ep.h5").string() +
                                  "')\nprint(' '.join(repr(float(x)) for x in f['static/activation_time_ms'][...]))");
  EXPECT_EQ(r.status, 0) << r.output;
  std::istringstream is(r.output);
  std::vector<double> a;
  for (double x; is >> x;) a.push_back(x);
  return a;
}

// An ectopic focus on the LV free wall (opposite the septal sites) and an RF ablation lesion on
// the anterior wall, through the tool, against geometric truths: the focus's nodes activate at
// its onset (eikonal: exactly; Aliev-Panfilov: after the upstroke's latency), a source never
// delays anything and nothing travels faster than the along-fibre velocity from it; the nodes
// whose tets all lie in the lesion never activate, everything clear of it does (the front goes
// around), and the lesion never makes a node earlier.
TEST(SimulateHeart, EctopicFocusAndAblationLesion) {
  const fs::path d = test::temp_dir();
  const fs::path model = write_model(d);
  const auto geo = model_geometry();
  const Points& P = geo.mesh.points;
  const auto n = static_cast<std::size_t>(P.rows());
  auto dist = [&](std::size_t i, const Vec3& c) { return (P.row(static_cast<Eigen::Index>(i)).transpose() - c).norm(); };
  // The lesion is the tets whose centroid lies in its sphere: a node is inside when all its
  // tets are, clear of it when none is.
  const Vec3 lesion(0, 25, 30);          // anterior wall, theta = 90 deg, mid-wall
  const double lesion_r = 10;            // transmural: the wall is r in [20, 30]
  std::vector<int> tets_in(n, 0), tets_all(n, 0);
  for (Eigen::Index t = 0; t < geo.mesh.tet_count(); ++t) {
    Vec3 c = Vec3::Zero();
    for (int a = 0; a < 4; ++a) c += P.row(geo.mesh.tets(t, a)).transpose() / 4;
    for (int a = 0; a < 4; ++a) {
      ++tets_all[static_cast<std::size_t>(geo.mesh.tets(t, a))];
      if ((c - lesion).norm() <= lesion_r) ++tets_in[static_cast<std::size_t>(geo.mesh.tets(t, a))];
    }
  }
  auto run = [&](const std::string& name, const std::string& json) {
    const auto sc = scene(d, name + ".json", json);
    const auto r = test::run_tool("simulate-heart", q(model) + " --scene " + q(sc) + " --out " + q(d / name));
    EXPECT_EQ(r.status, 0) << json << "\n" << r.output;
    const auto a = activation_map(d / name);
    EXPECT_EQ(a.size(), n);
    return a;
  };
  const double cv = 0.6, onset = 10, focus_r = 6;
  const Vec3 focus(-25, 0, 40);          // LV free wall, theta = 180 deg, mid-wall
  // The plain eikonal (the default, no curvature correction): its map is a minimum over paths,
  // so an extra source can only make nodes earlier and a lesion only later, exactly (the
  // corrected map, ep/eikonal.h, speeds fronts up where they are concave, as around a lesion).
  const std::string eik = R"("ep_model": "eikonal", "cv_mm_per_ms": 0.6, "r": 0.25)";
  const std::string focus_json = R"({"type": "ectopic", "center": [-25, 0, 40], "radius_mm": 6, "onset_ms": 10})";
  const std::string lesion_json = R"({"type": "ablation", "center": [0, 25, 30], "radius_mm": 10})";

  // Eikonal.
  const auto t0 = run("eik_normal", "{" + eik + "}");
  const auto te = run("eik_ectopic", "{" + eik + R"(, "pathologies": [)" + focus_json + "]}");
  const auto ta = run("eik_ablation", "{" + eik + R"(, "pathologies": [)" + lesion_json + "]}");
  ASSERT_EQ(t0.size(), n);
  ASSERT_EQ(te.size(), n);
  ASSERT_EQ(ta.size(), n);
  int focus_nodes = 0, earlier = 0, inside = 0, outside = 0, delayed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_GE(t0[i], 0) << i;
    ASSERT_GE(te[i], 0) << i;
    EXPECT_LE(te[i], t0[i] + 1e-9) << i;  // an extra source never delays
    const double df = dist(i, focus);
    if (df <= focus_r) {
      ++focus_nodes;
      EXPECT_GT(t0[i], onset + 30) << i;  // without the focus, this wall activates late
      EXPECT_NEAR(te[i], onset, 1e-9) << i;
    } else if (te[i] < t0[i] - 1e-9) {
      // Reached from the focus: no faster than the along-fibre velocity in a straight line.
      EXPECT_GE(te[i], onset + (df - focus_r) / cv - 1e-9) << i;
    }
    if (df <= 10 && te[i] < t0[i] - 10) ++earlier;
    if (tets_in[i] == tets_all[i]) {  // every tet around the node is inside the lesion
      ++inside;
      EXPECT_EQ(ta[i], -1.0) << i;
    } else if (tets_in[i] == 0) {
      ++outside;
      EXPECT_GE(ta[i], t0[i] - 1e-9) << i;  // a lesion never makes a node earlier
      if (ta[i] > t0[i] + 2) ++delayed;
    }
  }
  std::printf("  eikonal: %d focus nodes at %.0f ms, %d nodes within 10 mm > 10 ms earlier; lesion: %d nodes inside never "
              "activated, %d clear of it all activated, %d of them delayed > 2 ms\n",
              focus_nodes, onset, earlier, inside, outside, delayed);
  EXPECT_GT(focus_nodes, 2);
  EXPECT_GT(earlier, focus_nodes);
  EXPECT_GT(inside, 2);
  EXPECT_GT(delayed, 10);  // the front goes around the lesion

  // Aliev-Panfilov (the same scenes), Strang, d0 given (the truths here do not depend on it).
  const std::string ap = R"("ep_model": "aliev-panfilov", "scheme": "strang", "dt_ms": 0.5, "duration_ms": 260,
    "apd_ms": 300, "d0": 8, "r": 0.25, "outputs": {"save_interval_ms": 0})";
  const auto u0 = run("ap_normal", "{" + ap + "}");
  const auto ue = run("ap_ectopic", "{" + ap + R"(, "pathologies": [)" + focus_json + "]}");
  const auto ua = run("ap_ablation", "{" + ap + R"(, "pathologies": [)" + lesion_json + "]}");
  ASSERT_EQ(u0.size(), n);
  ASSERT_EQ(ue.size(), n);
  ASSERT_EQ(ua.size(), n);
  double latest_focus = 0;
  int ap_inside = 0;
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_GE(u0[i], 0) << i;
    if (dist(i, focus) <= focus_r) {
      EXPECT_GE(ue[i], onset) << i;          // not before the focus fires
      EXPECT_LE(ue[i], onset + 4.0) << i;    // within the 4 ms pulse (the upstroke's latency)
      EXPECT_GT(u0[i], onset + 30) << i;
      latest_focus = std::max(latest_focus, ue[i]);
    }
    if (tets_in[i] == tets_all[i]) {
      ++ap_inside;
      EXPECT_EQ(ua[i], -1.0) << i;
    } else if (tets_in[i] == 0) {
      EXPECT_GE(ua[i], 0) << i;  // the front goes around
    }
  }
  std::printf("  aliev-panfilov: focus nodes activated by %.2f ms (onset %.0f ms); %d lesion nodes never activated\n",
              latest_focus, onset, ap_inside);
  EXPECT_EQ(ap_inside, inside);
}

}  // namespace
}  // namespace proheart
