// simulate-heart end to end: a synthetic LV/RV model written by h5py (an independent writer of
// the heart-model layout), eikonal and Aliev-Panfilov scenes, outputs read back by h5py, a
// bundle branch block that must delay activation, and scene errors (exit 2, no output left).

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "tetmesh/structured.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

// Thick cylinder (LV wall r in [20, 30] mm, z in [0, 60]), RV patch on its outer +x side,
// circumferential fibres; written as text, converted to the .h5 layout by h5py.
fs::path write_model(const fs::path& dir) {
  StructuredBoxParams bp;
  bp.cells = Vec3i(3, 36, 15);
  bp.spacing = Vec3(10.0 / 3, 2 * M_PI / 36, 4.0);
  bp.origin = Vec3(20, -M_PI, 0);
  TetMesh m = structured_box(bp);
  std::ofstream fp(dir / "points.txt"), ft(dir / "tets.txt"), ff(dir / "fibres.txt"), fl(dir / "lv.txt"),
      fr(dir / "rv.txt");
  fp.precision(17);
  for (Eigen::Index i = 0; i < m.point_count(); ++i) {
    const double r = m.points(i, 0), th = m.points(i, 1), z = m.points(i, 2);
    fp << r * std::cos(th) << ' ' << r * std::sin(th) << ' ' << z << '\n';
  }
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) {
    ft << m.tets.row(t) << '\n';
    double th = 0;
    for (int a = 0; a < 4; ++a) th += m.points(m.tets(t, a), 1) / 4;
    ff << -std::sin(th) << ' ' << std::cos(th) << " 0\n";
  }
  for (int k = 0; k < bp.cells.z(); ++k)
    for (int j = 0; j < bp.cells.y(); ++j) {
      const double th = -M_PI + (j + 0.5) * bp.spacing.y();
      for (int i : {0, 3}) {
        if (i == 3 && std::abs(th) >= M_PI / 3) continue;
        std::ofstream& f = i == 0 ? fl : fr;
        const auto a = structured_index(bp.cells, i, j, k), b = structured_index(bp.cells, i, j + 1, k),
                   c = structured_index(bp.cells, i, j + 1, k + 1), d = structured_index(bp.cells, i, j, k + 1);
        f << a << ' ' << b << ' ' << c << '\n' << a << ' ' << c << ' ' << d << '\n';
      }
    }
  fp.close(); ft.close(); ff.close(); fl.close(); fr.close();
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
    f['surfaces/lv_endo'] = np.loadtxt(d + '/lv.txt', dtype=np.int32)
    f['surfaces/rv_endo'] = np.loadtxt(d + '/rv.txt', dtype=np.int32)
)");
  EXPECT_EQ(r.status, 0) << r.output;
  return h5;
}

fs::path scene(const fs::path& dir, const std::string& name, const std::string& json) {
  std::ofstream(dir / name) << json;
  return dir / name;
}

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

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
  // Aliev-Panfilov, semi-implicit, with u(t) frames; read back by h5py. This model's ~5 mm edges
  // are too coarse for CV calibration (the front blocks at every d0 the cable tries: the
  // tool says so, exit 2), so the scene gives d0 itself.
  const auto ap = scene(d, "ap.json", R"({"ep_model": "aliev-panfilov", "scheme": "semi_implicit", "dt_ms": 0.25,
    "duration_ms": 200, "apd_ms": 300, "cv_mm_per_ms": 0.6, "d0": 8, "outputs": {"save_interval_ms": 40}})");
  r = test::run_tool("simulate-heart", q(model) + " --scene " + q(ap) + " --out " + q(d / "ap"));
  ASSERT_EQ(r.status, 0) << r.output;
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

}  // namespace
}  // namespace proheart
