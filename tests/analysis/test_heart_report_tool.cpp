// The heart-report tool end to end: inputs written by h5py in the heart-model and time-series
// layouts of lib/io (an independent writer), outputs read back by Python.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "synthetic_lv.h"
#include "test_support.h"

namespace proheart {
namespace {
namespace fs = std::filesystem;

template <class M>
void dump(const M& m, const fs::path& p) {
  std::ofstream f(p);
  f.precision(17);
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) f << (j ? " " : "") << m(i, j);
    f << "\n";
  }
}

// Prescribed motion: radial scaling (1 - c f) and rotation f (phi_b + (phi_a - phi_b) xi)
// (CCW seen from the apex, i.e. right-handed about -z), xi = (z_cut - z) / (z_cut + c_in).
struct Case {
  test::ShellSpec s;
  double c = 0.2, phi_b = -4, phi_a = 12;
  std::vector<double> f = {0, 0.5, 1.0, 0.6, 0.2};
};

// Writes the synthetic model and series with h5py; `frames` and `drop_surface` / `drop_node`
// make the bad inputs.
void write_inputs(const Case& cs, const fs::path& dir, std::size_t frames, const std::string& drop_surface,
                  bool drop_node) {
  const test::SyntheticLV lv = test::make_shell(cs.s);
  dump(lv.mesh.points, dir / "points.txt");
  dump(lv.mesh.tets, dir / "tets.txt");
  Eigen::VectorXi aha = Eigen::Map<const Eigen::VectorXi>(lv.aha.data(), static_cast<Eigen::Index>(lv.aha.size()));
  dump(aha, dir / "aha.txt");
  std::string names;
  for (const auto& [n, F] : lv.surfaces) {
    if (n == drop_surface) continue;
    dump(F, dir / ("surf_" + n + ".txt"));
    names += "'" + n + "',";
  }
  const double L = cs.s.z_cut + cs.s.c_in;
  nlohmann::json truth;
  truth["geometry"] = {{"center_mm", {0, 0, 0}},
                       {"long_axis", {0, 0, 1}},
                       {"levels_ed_local_z_mm", {{"apex", -cs.s.c_in}, {"equator", 0.0}, {"base", cs.s.z_cut}}}};
  const double v0 = test::truncated_spheroid_volume(cs.s.a_in, cs.s.c_in, cs.s.z_cut) / 1000;
  auto rot = [&](double z, double f) { return f * (cs.phi_b + (cs.phi_a - cs.phi_b) * (cs.s.z_cut - z) / L); };
  for (std::size_t k = 0; k < frames; ++k) {
    Points U(lv.mesh.points.rows(), 3);
    const double f = cs.f[k];
    for (Eigen::Index i = 0; i < U.rows(); ++i) {
      const Vec3 X = lv.mesh.points.row(i).transpose();
      const double xi = (cs.s.z_cut - X.z()) / L;
      const Vec3 q = test::rotation(Vec3(0, 0, -1), f * (cs.phi_b + (cs.phi_a - cs.phi_b) * xi)) *
                     Vec3(X.x() * (1 - cs.c * f), X.y() * (1 - cs.c * f), X.z());
      U.row(i) = (q - X).transpose();
    }
    dump(U, dir / ("u" + std::to_string(k) + ".txt"));
    const double s = 1 - cs.c * f;
    truth["frames"].push_back({{"time_ms", 100.0 * static_cast<double>(k)},
                               {"lv_volume_ml", s * s * v0},
                               {"rotation_deg", {{"base", rot(cs.s.z_cut, f)}, {"equator", rot(0, f)}, {"apex", rot(-cs.s.c_in, f)}}}});
  }
  std::ofstream(dir / "truth.json") << truth.dump(1);
  const auto r = test::run_python(R"(
import h5py, json, numpy as np, os
d = ')" + dir.string() + R"('
P = np.loadtxt(os.path.join(d, 'points.txt'), ndmin=2)
T = np.loadtxt(os.path.join(d, 'tets.txt'), ndmin=2).astype(np.int32)
aha = np.loadtxt(os.path.join(d, 'aha.txt')).astype(np.int32)
with h5py.File(os.path.join(d, 'model.h5'), 'w') as f:
    f.attrs['format'] = 'proheart-heart-model'
    f.attrs['format_version'] = 1
    f.attrs['metadata'] = json.dumps({'source': 'synthetic shell'})
    f['mesh/points'] = P
    f['mesh/tets'] = T
    f['cells/aha'] = aha
    for n in [)" + names + R"(]:
        f['surfaces/' + n] = np.loadtxt(os.path.join(d, 'surf_' + n + '.txt'), ndmin=2).astype(np.int32)
nframes = )" + std::to_string(frames) + R"(
drop = )" + (drop_node ? "True" : "False") + R"(
n = P.shape[0] - (1 if drop else 0)
with h5py.File(os.path.join(d, 'series.h5'), 'w') as f:
    f.attrs['format'] = 'proheart-time-series'
    f.attrs['format_version'] = 1
    f.attrs['metadata'] = json.dumps({})
    f['mesh/points'] = P[:n]
    f['mesh/tets'] = T if not drop else T[(T < n).all(axis=1)]
    f['times_ms'] = 100.0 * np.arange(nframes)
    for k in range(nframes):
        g = f.create_group('steps/%06d' % k)
        g['displacement'] = np.loadtxt(os.path.join(d, 'u%d.txt' % k), ndmin=2)[:n]
        g.attrs['time_ms'] = 100.0 * k
print('ok')
)");
  ASSERT_EQ(r.status, 0) << r.output;
}

// The prescribed motion's own truth (volumes and rotations per frame, in the phantom's format but
// without a phantom's "parameters"): the cycle's errors against it, exact for the twist; the
// per-frame comparison with the exact surfaces needs the parameters, so it is left out with a
// warning (tests/io/test_phantom_heart_report.cpp has it on the phantom).
TEST(HeartReportTool, ReportOfAPrescribedMotionWithTruth) {
  const fs::path dir = test::temp_dir();
  Case cs;
  write_inputs(cs, dir, cs.f.size(), "", false);
  const auto out = dir / "report";
  const auto r = test::run_tool("heart-report", "'" + (dir / "model.h5").string() + "' '" + (dir / "series.h5").string() +
                                                    "' --out '" + out.string() + "' --truth '" +
                                                    (dir / "truth.json").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  // A truth without the phantom's parameters: the cycle's errors, and a warning that the
  // per-frame comparison with the exact surfaces needs them.
  EXPECT_NE(r.output.find("no \"parameters\""), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("EF"), std::string::npos);
  EXPECT_NE(r.output.find("peak twist"), std::string::npos);
  EXPECT_NE(r.output.find("truth"), std::string::npos);
  const auto py = test::run_python(R"(
import json, os, csv
d = ')" + out.string() + R"('
j = json.load(open(os.path.join(d, 'report.json')))
tc = j['truth_comparison']
print('ef_err', tc['lv_ef_percent']['error'])
print('twist_err', tc['peak_twist_deg']['error'])
print('twist', j['summary']['peak_twist_deg'])
print('base_es', j['motion']['epi']['levels']['base']['rotation_deg'][2])
print('apex_es', j['motion']['epi']['levels']['apex']['rotation_deg'][2])
print('ed', j['ed_frame'], 'es', j['es_frame'])
print('opts', j['metadata']['made_by']['options']['levels'])
assert 'truth_frames' not in j
for f in ['report.html', 'volumes.png', 'rotation.png', 'radial.png', 'thickness.png', 'strain.png',
          'volumes.csv', 'rotation.csv', 'radial.csv', 'thickness.csv', 'strain.csv']:
    assert os.path.getsize(os.path.join(d, f)) > 0, f
print('files ok')
)");
  ASSERT_EQ(py.status, 0) << py.output;
  std::istringstream in(py.output);
  std::string k;
  double ef_err = 1e9, tw_err = 1e9, tw = 0, base = 0, apex = 0;
  while (in >> k) {
    if (k == "ef_err") in >> ef_err;
    if (k == "twist_err") in >> tw_err;
    if (k == "twist") in >> tw;
    if (k == "base_es") in >> base;
    if (k == "apex_es") in >> apex;
  }
  // EF: within the coarse polyhedron's twist discretisation (exact without twist, see
  // test_motion_analysis); rotations exact (linear in z); base clockwise, apex counter-clockwise.
  EXPECT_LT(std::abs(ef_err), 0.2);
  EXPECT_LT(std::abs(tw_err), 1e-6);
  EXPECT_GT(tw, 5);
  EXPECT_LT(base, 0);
  EXPECT_GT(apex, 0);
  EXPECT_NE(py.output.find("files ok"), std::string::npos);
}

void expect_bad(const fs::path& dir, const std::string& what) {
  const auto out = dir / "report";
  const auto r = test::run_tool("heart-report", "'" + (dir / "model.h5").string() + "' '" +
                                                    (dir / "series.h5").string() + "' --out '" + out.string() + "'");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(what), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out)) << "no output on bad input";
}

TEST(HeartReportTool, SeriesNodeCountDiffersFromModel) {
  const fs::path dir = test::temp_dir();
  Case cs;
  cs.s.n_theta = 8, cs.s.n_v = 4, cs.s.n_layers = 1;
  write_inputs(cs, dir, 3, "", true);
  expect_bad(dir, "series.h5");
}

TEST(HeartReportTool, ModelWithoutLVEndocardium) {
  const fs::path dir = test::temp_dir();
  Case cs;
  cs.s.n_theta = 8, cs.s.n_v = 4, cs.s.n_layers = 1;
  write_inputs(cs, dir, 3, "lv_endo", false);
  expect_bad(dir, "lv_endo");
}

TEST(HeartReportTool, SingleFrame) {
  const fs::path dir = test::temp_dir();
  Case cs;
  cs.s.n_theta = 8, cs.s.n_v = 4, cs.s.n_layers = 1;
  write_inputs(cs, dir, 1, "", false);
  expect_bad(dir, "single frame");
}

}  // namespace
}  // namespace proheart
