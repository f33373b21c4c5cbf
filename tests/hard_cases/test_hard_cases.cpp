// Numerical hard cases, run as a user runs the tools (ctest label `hard`, issue 13): each
// stage's limit and what it must do there. Files are read back by independent readers (h5py,
// nibabel). The stages' other hard cases stay beside the code they test and carry the names
// listed in the README's reliability section: the EP blow-up guard and zero-fibre slivers
// (tests/ep/test_ep_model.cpp), a huge stimulus and a whole-heart scar
// (tests/ep/test_simulate_tool.cpp), nu -> 0.5, slivers and inversion in the mechanics
// (tests/mechanics/test_dynamics.cpp), inverted and flat tets (tests/fem/test_p1.cpp), an all-noise
// image's forces (tests/segmentation/test_image_forces.cpp), empty/full/border-touching marching
// cubes and NaN next to the surface (tests/surface/test_marching_cubes.cpp), NaN voxels
// (tests/image/test_image_io_bad.cpp).

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

using test::q;

/// A label image written by nibabel: 1 inside the voxel box [lo, hi) of a 20^3 grid of 1 mm.
fs::path box_mask(const fs::path& dir, const std::string& name, const std::string& lo, const std::string& hi) {
  const fs::path f = dir / (name + ".nii.gz");
  const auto r = test::run_python("import nibabel as nib, numpy as np\n"
                                  "a = np.zeros((20, 20, 20), np.uint8)\n"
                                  "lo, hi = (" + lo + "), (" + hi + ")\n"
                                  "a[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]] = 1\n"
                                  "nib.save(nib.Nifti1Image(a, np.eye(4)), '" + f.string() + "')\n");
  EXPECT_EQ(r.status, 0) << r.output;
  return f;
}

/// Volume (mm^3), smallest signed tet volume and bounding box "x0 y0 z0 x1 y1 z1" of a heart
/// model, read by h5py.
struct MeshFigures {
  double volume = 0, min_tet = 0;
  std::vector<double> box;
};
MeshFigures mesh_figures(const fs::path& h5) {
  const auto r = test::run_python("import h5py, numpy as np\n"
                                  "f = h5py.File('" + h5.string() + "', 'r')\n"
                                  "P = f['mesh/points'][:]; T = f['mesh/tets'][:]\n"
                                  "a, b, c, d = (P[T[:, k]] for k in range(4))\n"
                                  "v = np.einsum('ij,ij->i', np.cross(b - a, c - a), d - a) / 6\n"
                                  "print(v.sum(), v.min(), *P.min(0), *P.max(0))\n");
  EXPECT_EQ(r.status, 0) << r.output;
  std::istringstream in(r.output);
  MeshFigures m;
  in >> m.volume >> m.min_tet;
  for (double x; in >> x;) m.box.push_back(x);
  EXPECT_EQ(m.box.size(), 6u) << r.output;
  return m;
}

TEST(HardCases, OneVoxelMaskMeshesTheMarchingCubesOctahedron) {
  // One voxel: the marching cubes close it into the octahedron |x - c|_1 <= 0.5 (volume
  // 4/3 * 0.5^3 = 1/6 mm^3) around the voxel centre c; Mesh_3 meshes a solid inside it (it does
  // not keep the octahedron's corners), with positive tets, symmetric about c.
  const auto d = test::temp_dir();
  const auto mask = box_mask(d, "one", "10, 10, 10", "11, 11, 11");
  const auto r = test::run_tool("mesh-from-image", q(mask) + " --labels 1 --no-anatomy --out " + q(d / "m") + " -q");
  ASSERT_EQ(r.status, 0) << r.output;
  const MeshFigures m = mesh_figures(d / "m" / "heart.h5");
  EXPECT_GT(m.volume, 0.1 / 6.0);
  EXPECT_LE(m.volume, 1.0 / 6.0 + 1e-9);
  EXPECT_GT(m.min_tet, 0);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m.box[k] + m.box[3 + k], 20.0, 1e-6) << "axis " << k;
  const auto l1 = test::run_python("import h5py, numpy as np\n"
                                   "P = h5py.File('" + (d / "m" / "heart.h5").string() + "', 'r')['mesh/points'][:]\n"
                                   "print(np.abs(P - 10).sum(1).max())\n");
  ASSERT_EQ(l1.status, 0) << l1.output;
  EXPECT_LE(std::stod(l1.output), 0.5 + 1e-6);
}

TEST(HardCases, EmptyMaskIsAnInputErrorWithNothingWritten) {
  const auto d = test::temp_dir();
  const auto mask = box_mask(d, "empty", "0, 0, 0", "0, 0, 0");
  const auto r = test::run_tool("mesh-from-image", q(mask) + " --labels 1 --out " + q(d / "m"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("empty.nii.gz"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--labels"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "m" / "heart.h5"));
}

TEST(HardCases, BorderTouchingMaskIsClosedAsIfPadded) {
  // A 12^3 voxel block in the image's corner and the same block inside it: the same solid
  // (translated), closed at the image border half a voxel beyond the last voxel centre.
  const auto d = test::temp_dir();
  const auto corner = box_mask(d, "corner", "0, 0, 0", "12, 12, 12");
  const auto inner = box_mask(d, "inner", "4, 4, 4", "16, 16, 16");
  for (const auto& [mask, out] : {std::pair{corner, "mc"}, std::pair{inner, "mi"}}) {
    const auto r = test::run_tool("mesh-from-image", q(mask) + " --labels 1 --no-anatomy --out " + q(d / out) + " -q");
    ASSERT_EQ(r.status, 0) << r.output;
  }
  const MeshFigures c = mesh_figures(d / "mc" / "heart.h5"), i = mesh_figures(d / "mi" / "heart.h5");
  // Inside the marching-cubes block (12^3 less its chamfered edges); Mesh_3 rounds the block's
  // edges and corners (it protects no sharp features): 5 % less.
  EXPECT_LT(c.volume, 1728);
  EXPECT_GT(c.volume, 0.9 * 1728);
  EXPECT_NEAR(c.volume, i.volume, 0.01 * i.volume);
  EXPECT_GT(c.min_tet, 0);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(c.box[k], -0.5, 0.05);
    EXPECT_NEAR(c.box[3 + k], 11.5, 0.05);
    EXPECT_NEAR(c.box[3 + k] - c.box[k], i.box[3 + k] - i.box[k], 0.05);
  }
}

/// A coarse phantom heart with anatomy and fibres, made once per build tree (5-6k tets).
fs::path coarse_heart() {
  static const fs::path dir = test::shared_case("hard-cases-heart-v1", {"mesh-from-image", "make-phantom"}, [](const fs::path& mine) {
    const auto r = test::mesh_phantom_ed(mine, "2 2 2", "--cell-size 7 --facet-size 6 --facet-distance 1 --decimate-faces 3000");
    EXPECT_EQ(r.status, 0) << r.output;
  });
  return dir / "m" / "heart.h5";
}

/// The "dt_ms = X works" of a step error, or -1.
double advised_step(const std::string& message) {
  std::smatch m;
  if (!std::regex_search(message, m, std::regex("dt_ms = ([0-9.]+) works"))) return -1;
  return std::stod(m[1]);
}

/// simulate-heart on the coarse heart with the scene `json` into DIR/name.
test::CommandResult simulate(const fs::path& d, const std::string& name, const std::string& json) {
  std::ofstream(d / (name + ".json")) << json;
  return test::run_tool("simulate-heart", q(coarse_heart()) + " --scene " + q(d / (name + ".json")) + " --out " + q(d / name));
}

/// The number of nodes the run's activation map (read by h5py) has activated, and its size.
std::pair<long, long> activated(const fs::path& out) {
  const auto r = test::run_python("import h5py, numpy as np\n"
                                  "f = h5py.File('" + (out / "ep.h5").string() + "', 'r')\n"
                                  "a = f['static/activation_time_ms'][:]\n"
                                  "print(int((a >= 0).sum()), a.size)\n");
  EXPECT_EQ(r.status, 0) << r.output;
  std::istringstream in(r.output);
  std::pair<long, long> n{-1, -1};
  in >> n.first >> n.second;
  return n;
}

TEST(HardCases, StrangAtAnAbsurdStepSaysWhichStepWorks) {
  // At 50 ms no conductivity reaches 0.6 mm/ms: the error names the scene and dt_ms (not the
  // calibration's cable) and gives a step that calibrates; that step runs the beat.
  const auto d = test::temp_dir();
  const auto r = simulate(d, "absurd", R"({"scheme": "strang", "dt_ms": 50, "duration_ms": 300})");
  ASSERT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("absurd.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("dt_ms"), std::string::npos) << r.output;
  const double dt = advised_step(r.output);
  ASSERT_GT(dt, 0) << r.output;
  EXPECT_LT(dt, 50);
  const auto ok = simulate(d, "advised", R"({"scheme": "strang", "dt_ms": )" + std::to_string(dt) + R"(, "duration_ms": 300})");
  ASSERT_EQ(ok.status, 0) << ok.output;
  EXPECT_NE(ok.output.find("long step"), std::string::npos) << "a step above 2 ms is warned about:\n" << ok.output;
  const auto [active, n] = activated(d / "advised");
  EXPECT_GT(n, 0);
  EXPECT_GT(active, 0.95 * static_cast<double>(n)) << active << " of " << n;
}

TEST(HardCases, ExplicitSchemeAboveItsBoundAdvisesAStepThatWorks) {
  const auto d = test::temp_dir();
  const auto r = simulate(d, "fe", R"({"scheme": "forward_euler", "dt_ms": 5, "duration_ms": 300})");
  ASSERT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("fe.json"), std::string::npos) << r.output;
  const double dt = advised_step(r.output);
  ASSERT_GT(dt, 0) << r.output;
  const auto ok = simulate(d, "fe_ok", R"({"scheme": "forward_euler", "dt_ms": )" + std::to_string(dt) + R"(, "duration_ms": 300})");
  ASSERT_EQ(ok.status, 0) << ok.output;
  const auto [active, n] = activated(d / "fe_ok");
  EXPECT_EQ(active, n);
}

TEST(HardCases, OneFrameSequenceAndOneFrameSeriesAreInputErrors) {
  const auto d = test::temp_dir();
  const fs::path model = coarse_heart();
  const auto ph = test::run_tool("make-phantom", "--out " + q(d / "one") + " --frames 1 --spacing 2 2 2 --motion-of " +
                                                     q(model) + " --no-surfaces -q");
  ASSERT_EQ(ph.status, 0) << ph.output;
  const auto seg = test::run_tool("segment-sequence", q(model) + " " + q(d / "one" / "image.nii.gz") + " -o " + q(d / "seg"));
  EXPECT_EQ(seg.status, 2) << seg.output;
  EXPECT_NE(seg.output.find("image.nii.gz: frames"), std::string::npos) << seg.output;
  EXPECT_FALSE(fs::exists(d / "seg" / "series.h5"));
  const auto rep = test::run_tool("heart-report", q(model) + " " + q(d / "one" / "series.h5") + " -o " + q(d / "rep"));
  EXPECT_EQ(rep.status, 2) << rep.output;
  EXPECT_NE(rep.output.find("series.h5: displacement"), std::string::npos) << rep.output;
  EXPECT_FALSE(fs::exists(d / "rep" / "report.json"));
}

TEST(HardCases, AnAllNoiseSequenceIsSegmentedWithoutBlowingUp) {
  // Pure Gaussian noise on the phantom's grid: no boundary to find. The run must finish with
  // finite volumes that stay physical (the electromechanical model still contracts the heart).
  const auto d = test::temp_dir();
  const fs::path model = coarse_heart();
  const auto ph = test::run_tool("make-phantom", "--out " + q(d / "cine") + " --frames 6 --spacing 2 2 4 --no-surfaces -q");
  ASSERT_EQ(ph.status, 0) << ph.output;
  const auto nz = test::run_python("import nibabel as nib, numpy as np\n"
                                   "im = nib.load('" + (d / "cine" / "image.nii.gz").string() + "')\n"
                                   "a = np.random.default_rng(1).normal(100, 30, im.shape).astype(np.float32)\n"
                                   "nib.save(nib.Nifti1Image(a, im.affine, im.header), '" + (d / "noise.nii.gz").string() + "')\n");
  ASSERT_EQ(nz.status, 0) << nz.output;
  const auto seg = test::run_tool("segment-sequence", q(model) + " " + q(d / "noise.nii.gz") + " -o " + q(d / "seg") + " -q");
  ASSERT_EQ(seg.status, 0) << seg.output;
  const auto v = test::run_python("import csv, math, glob\n"
                                  "rows = list(csv.DictReader(open(glob.glob('" + (d / "seg").string() + "/*.csv')[0])))\n"
                                  "lv = [float(r['lv_volume_mL']) for r in rows]\n"
                                  "print(len(rows), all(math.isfinite(x) for x in lv), min(lv) / lv[0], max(lv) / lv[0])\n");
  ASSERT_EQ(v.status, 0) << v.output;
  std::istringstream in(v.output);
  int frames = 0;
  std::string finite;
  double lo = 0, hi = 0;
  in >> frames >> finite >> lo >> hi;
  EXPECT_EQ(frames, 6) << v.output;
  EXPECT_EQ(finite, "True") << v.output;
  EXPECT_GT(lo, 0.25) << v.output;
  EXPECT_LT(hi, 1.15) << v.output;
}

}  // namespace
}  // namespace proheart
