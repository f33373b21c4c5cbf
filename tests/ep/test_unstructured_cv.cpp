// Conduction velocity on the meshes users make: slabs meshed by mesh-from-image (CGAL Mesh_3 on
// the marching-cubes surface of a label image, --no-anatomy), fibres along the image axes and
// oblique to them, d0 and r calibrated as simulate-heart calibrates them for the default scene
// (ep/scene.h, 0.6 / 0.3 mm/ms) with calibration_mesh "slab". The truth is the requested velocity; the velocity is measured
// here from the activation map of a planar front, by a fit of its own (mean activation time of two
// bands of nodes), not by the calibration's. Also: simulate-heart's activation count, and
// mesh-from-image with small facet and cell sizes on a box (it died of SIGFPE).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "ep/cv_calibration.h"
#include "ep/scene.h"
#include "image/image_io.h"
#include "phantom/box_phantom.h"
#include "tetmesh/quality.h"
#include "tetmesh/structured.h"
#include "tetmesh/vtu_io.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

using test::q;

// Label image (1 mm voxels, label 1) of the box lx x ly x lz mm rotated by angle_deg about z.
void write_slab_image(const fs::path& path, double lx, double ly, double lz, double angle_deg) {
  write_image(box_labels(Vec3(lx, ly, lz), angle_deg), path);
}

// The slab as a user meshes it: mesh-from-image IMAGE --labels 1 --no-anatomy `args`, read back
// from the tool's .vtu.
TetMesh mesh_slab(const fs::path& dir, double lx, double ly, double lz, double angle_deg, const std::string& args) {
  write_slab_image(dir / "slab.nii.gz", lx, ly, lz, angle_deg);
  const auto r = test::run_tool("mesh-from-image", q(dir / "slab.nii.gz") + " --labels 1 --no-anatomy " + args +
                                                       " --out " + q(dir / "m") + " -q");
  EXPECT_EQ(r.status, 0) << r.output;
  return read_vtu(dir / "m" / "heart.vtu");
}

// Front speed (mm/ms) along `axis` from the activation map: the nodes within 2 mm (or one mean
// edge) of the start face are stimulated; speed = distance between the mean positions of the
// nodes in the bands [0.30, 0.40] and [0.60, 0.70] of the extent over the difference of their
// mean activation times. 0 if a band node never fires.
double one_front_speed(const TetMesh& mesh, const MonodomainParams& mp, const Vec3& axis) {
  const Eigen::VectorXd s = mesh.points * axis;
  const double s0 = s.minCoeff(), L = s.maxCoeff() - s0;
  const double depth = std::max(2.0, tet_quality(mesh).mean_edge_mm);
  Stimulus st;
  st.name = "face";
  st.duration_ms = 2 * mp.units.ms_per_unit;
  std::vector<int> b1, b2;
  for (Eigen::Index i = 0; i < mesh.point_count(); ++i) {
    const double x = (s[i] - s0) / L;
    if (x * L <= depth) st.nodes.push_back(static_cast<int>(i));
    if (x >= 0.30 && x <= 0.40) b1.push_back(static_cast<int>(i));
    if (x >= 0.60 && x <= 0.70) b2.push_back(static_cast<int>(i));
  }
  const MonodomainSolver solver(mesh, mp, "slab");
  EpRunSettings rs;
  rs.duration_ms = 400;
  rs.stimuli = {st};
  rs.stop_when_activated = b2;
  const EpResult R = solver.run(rs);
  auto mean = [&](const std::vector<int>& band, double& pos, double& t) {
    pos = t = 0;
    for (int i : band) {
      if (R.activation_ms[i] < 0) return false;
      pos += s[i];
      t += R.activation_ms[i];
    }
    pos /= static_cast<double>(band.size());
    t /= static_cast<double>(band.size());
    return true;
  };
  double p1, t1, p2, t2;
  if (!mean(b1, p1, t1) || !mean(b2, p2, t2)) return 0;
  return (p2 - p1) / (t2 - t1);
}

// The slab's planar-front speed along +-axis: the mean of the fronts from the two opposite faces.
double front_speed(const TetMesh& mesh, const MonodomainParams& mp, const Vec3& axis) {
  return 0.5 * (one_front_speed(mesh, mp, axis) + one_front_speed(mesh, mp, -axis));
}

Points uniform_fibres(const TetMesh& mesh, const Vec3& f) {
  Points F(mesh.tet_count(), 3);
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) F.row(t) = f.transpose();
  return F;
}

// What simulate-heart builds for the default scene (plus `extra` keys) on this mesh and fibres.
EpSetup default_setup(const TetMesh& mesh, const Points& fibres, nlohmann::json extra = nlohmann::json::object()) {
  extra["default_sites"] = false;
  extra["stimuli"] = {{{"nodes", {0}}}};
  return build_ep_setup(parse_ep_scene(extra, "scene"), mesh, {}, {}, fibres, "slab");
}

struct SlabCase {
  const char* what;
  double angle_deg;     ///< slab (and fibre) rotation about z
  double lx, ly, lz;    ///< slab size (mm)
  const char* mesher;   ///< mesh-from-image size options
};

// The default scene on unstructured slabs of mean edge 2-4 mm, fibres along the slab's first
// axis a = (cos, sin, 0): the front from the face normal to a runs along the fibres, the front
// from the face normal to b = (-sin, cos, 0) across them; then the same with the fibres along b
// (each velocity the mean of the fronts from the two opposite faces and of the two fibre
// directions: one slab's fronts differ by +-3 % at 4 mm). Both meet the request within 3 % and
// their ratio is within 0.03 of 0.5. On the coarsest slab the default calibration (Kuhn cables)
// is also run: it is too fast across (the reason for the slab; see ep/cv_calibration.h).
TEST(UnstructuredCv, CalibratedVelocitiesHoldOnMeshFromImageSlabs) {
  const fs::path d = test::temp_dir();
  // --decimate-faces 0: the box's faces are planes, which the decimation keeps (Hausdorff 1e-13
  // mm) at ~10 s a slab; the polyhedral domain is then the marching-cubes surface itself.
  const SlabCase cases[] = {
      {"4 mm, fibres along x", 0, 64, 64, 14, "--cell-size 3 --facet-size 3 --decimate-faces 0"},
      {"4 mm, fibres at 30 deg", 30, 64, 64, 14, "--cell-size 3 --facet-size 3 --decimate-faces 0"},
      {"2.6 mm, fibres along x", 0, 48, 48, 12, "--cell-size 2 --decimate-faces 0"},
      {"2 mm, fibres at 60 deg", 60, 40, 40, 10, "--cell-size 1.5 --facet-size 2 --decimate-faces 0"}};
  const double along = 0.6, across = 0.3;
  for (const SlabCase& c : cases) {
    SCOPED_TRACE(c.what);
    const fs::path dir = d / ("slab" + std::to_string(static_cast<int>(&c - cases)));
    fs::create_directories(dir);
    const TetMesh mesh = mesh_slab(dir, c.lx, c.ly, c.lz, c.angle_deg, c.mesher);
    ASSERT_GT(mesh.tet_count(), 0);
    const double h = tet_quality(mesh).mean_edge_mm;
    const double th = c.angle_deg * kPi / 180;
    const Vec3 a(std::cos(th), std::sin(th), 0), b(-std::sin(th), std::cos(th), 0);
    const Points fibres = uniform_fibres(mesh, a);
    const EpSetup setup = default_setup(mesh, fibres, {{"calibration_mesh", "slab"}});
    ASSERT_TRUE(setup.calibration.has_value());
    // The slab's velocities: fibres along a (fronts along a and b), then along b (fronts along b
    // and a), averaged; the calibration depends only on the mean edge, not on the fibres.
    MonodomainParams mp = setup.monodomain;
    double va = front_speed(mesh, mp, a), vx = front_speed(mesh, mp, b);
    mp.conductivity.fibres = uniform_fibres(mesh, b);
    va = 0.5 * (va + front_speed(mesh, mp, b));
    vx = 0.5 * (vx + front_speed(mesh, mp, a));
    std::printf("  %s: %ld tets, mean edge %.2f mm; slab calibration d0 %.3f r %.3f (%.2f s): %.4f / %.4f mm/ms "
                "(%+.1f %% / %+.1f %%), ratio %.3f\n",
                c.what, static_cast<long>(mesh.tet_count()), h, setup.calibration->d0, setup.calibration->r,
                setup.calibration->wall_ms / 1000, va, vx, 100 * (va / along - 1), 100 * (vx / across - 1), vx / va);
    EXPECT_GE(h, 1.9);
    EXPECT_LE(h, 4.1);
    EXPECT_NEAR(va, along, 0.03 * along);
    EXPECT_NEAR(vx, across, 0.03 * across);
    EXPECT_NEAR(vx / va, across / along, 0.03);
    if (&c == &cases[0]) {
      const EpSetup kuhn = default_setup(mesh, fibres);  // the default: Kuhn cables
      const double ka = front_speed(mesh, kuhn.monodomain, a), kx = front_speed(mesh, kuhn.monodomain, b);
      std::printf("  %s, Kuhn-cable calibration (d0 %.3f r %.3f): %.4f / %.4f mm/ms (%+.1f %% / %+.1f %%)\n", c.what,
                  kuhn.monodomain.conductivity.d0, kuhn.monodomain.conductivity.r, ka, kx, 100 * (ka / along - 1),
                  100 * (kx / across - 1));
      EXPECT_GT(kx, 1.15 * across);
      EXPECT_GT(kuhn.monodomain.conductivity.r, setup.monodomain.conductivity.r);
    }
  }
}


// The scene key: cable by default, slab on request; an unknown mesh, or one with an explicit d0
// (nothing is calibrated then), is an InputError naming calibration_mesh and the scene.
TEST(UnstructuredCv, CalibrationMeshSceneKey) {
  using nlohmann::json;
  EXPECT_EQ(parse_ep_scene(json::object(), "s.json").calibration_mesh, CalibrationMesh::kuhn_cable);
  EXPECT_EQ(parse_ep_scene(json{{"calibration_mesh", "slab"}}, "s.json").calibration_mesh,
            CalibrationMesh::unstructured_slab);
  EXPECT_EQ(parse_ep_scene(json{{"calibration_mesh", "cable"}}, "s.json").calibration_mesh,
            CalibrationMesh::kuhn_cable);
  for (const json& bad : {json{{"calibration_mesh", "tets"}}, json{{"calibration_mesh", 3}},
                          json{{"calibration_mesh", "slab"}, {"d0", 1.2}}}) {
    const InputError e = test::input_error([&] { parse_ep_scene(bad, "s.json"); }, bad.dump());
    EXPECT_EQ(e.file(), "s.json") << e.what();
    EXPECT_EQ(e.field(), "calibration_mesh") << e.what();
  }
}

// A structured 20 x 6 x 4 mm box (2 mm cells) with fibres along x, written by h5py in the
// heart-model layout, surfaces none: a model simulate-heart runs with default_sites false.
fs::path write_box_model(const fs::path& dir) {
  StructuredBoxParams bp;
  bp.cells = Vec3i(10, 3, 2);
  bp.spacing = Vec3(2, 2, 2);
  const TetMesh m = structured_box(bp);
  std::ofstream fp(dir / "points.txt"), ft(dir / "tets.txt");
  fp.precision(17);
  for (Eigen::Index i = 0; i < m.point_count(); ++i) fp << m.points.row(i) << '\n';
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) ft << m.tets.row(t) << '\n';
  fp.close();
  ft.close();
  const auto r = test::run_python("import numpy as np, h5py, json\nd='" + dir.string() + "'\n" + R"(
with h5py.File(d + '/box.h5', 'w') as f:
    f.attrs['format'] = 'proheart-heart-model'
    f.attrs['format_version'] = 1
    f.attrs['metadata'] = json.dumps({'units': {'length': 'mm'}})
    f['mesh/points'] = np.loadtxt(d + '/points.txt')
    t = np.loadtxt(d + '/tets.txt', dtype=np.int32)
    f['mesh/tets'] = t
    f['cells/fibres'] = np.tile([1.0, 0.0, 0.0], (len(t), 1))
)");
  EXPECT_EQ(r.status, 0) << r.output;
  return dir / "box.h5";
}

// simulate-heart writes the number of upward threshold crossings of each node (static field
// activation_count, read by h5py) and its max / min / repeatedly activated nodes in summary.json:
// three pulses 400 ms apart on a cell whose APD is 100 ms fire every node three times, one pulse
// once; the eikonal fires each node once.
TEST(SimulateHeartActivationCount, WrittenAsStaticFieldAndSummaryCount) {
  const fs::path d = test::temp_dir();
  const fs::path model = write_box_model(d);
  struct Run {
    const char* name;
    const char* scene;
    int beats;
  };
  const Run runs[] = {
      {"paced", R"({"default_sites": false, "apd_ms": 100, "duration_ms": 1000,
                    "stimuli": [{"center": [0, 0, 0], "radius_mm": 3, "period_ms": 400, "count": 3}],
                    "outputs": {"save_interval_ms": 0}})",
       3},
      {"single", R"({"default_sites": false, "apd_ms": 100, "duration_ms": 300,
                     "stimuli": [{"center": [0, 0, 0], "radius_mm": 3}], "outputs": {"save_interval_ms": 0}})",
       1},
      {"eikonal", R"({"ep_model": "eikonal", "default_sites": false, "stimuli": [{"center": [0, 0, 0], "radius_mm": 3}]})", 1}};
  for (const Run& run : runs) {
    SCOPED_TRACE(run.name);
    std::ofstream(d / (std::string(run.name) + ".json")) << run.scene;
    const fs::path out = d / run.name;
    const auto r = test::run_tool("simulate-heart", q(model) + " --scene " + q(d / (std::string(run.name) + ".json")) +
                                                        " --out " + q(out));
    ASSERT_EQ(r.status, 0) << r.output;
    const auto py = test::run_python("import h5py, json\nf = h5py.File('" + (out / "ep.h5").string() +
                                     "')\nc = f['static/activation_count'][...]\ns = json.load(open('" +
                                     (out / "summary.json").string() + "'))['activation_count']\n" + R"(
print(len(c), int(c.min()), int(c.max()), s['max'], s['min'], s['nodes_activated_more_than_once'])
)");
    ASSERT_EQ(py.status, 0) << py.output;
    long n = 0, cmin = 0, cmax = 0, more = 0;
    double smax = 0, smin = 0;
    std::istringstream(py.output) >> n >> cmin >> cmax >> smax >> smin >> more;
    EXPECT_EQ(n, 11 * 4 * 3);
    EXPECT_EQ(cmin, run.beats);
    EXPECT_EQ(cmax, run.beats);
    EXPECT_EQ(smax, run.beats);
    EXPECT_EQ(smin, run.beats);
    EXPECT_EQ(more, run.beats > 1 ? n : 0);
  }
}

}  // namespace
}  // namespace proheart
