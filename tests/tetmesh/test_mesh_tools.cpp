// The meshing tools end to end: outputs read back by independent readers (meshio, h5py), bad
// inputs give exit 2, a message naming the file/field, and no output file.

#include <gtest/gtest.h>

#include "surface/surface_measures.h"

#include <cmath>
#include <filesystem>
#include <numbers>

#include "analytic_surfaces.h"
#include "image/image_io.h"
#include "surface/surface_io.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;
using test::run_python;
using test::run_tool;

using test::q;

// Label image: a shell r in [6, 11] mm labelled 1 around a cavity labelled 2, 1 mm voxels.
Labels3 shell_labels() {
  const int n = 30;
  Labels3 L(Vec3i(n, n, n), Vec3(1, 1, 1), 0);
  const Vec3 c = Vec3::Constant((n - 1) / 2.0);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double d = (Vec3(i, j, k) - c).norm();
        L(i, j, k) = d <= 6 ? 2 : (d <= 11 ? 1 : 0);
      }
  return L;
}

TEST(TetraFromSurface, SphereToVtuReadByMeshio) {
  const auto dir = test::temp_dir();
  const TriMesh sphere = test::sphere(3, 10);
  write_surface(sphere, dir / "sphere.ply");
  const auto r = run_tool("tetra-from-surface", q(dir / "sphere.ply") + " -o " + q(dir / "sphere.vtu") +
                                                    " --cell-size 2 --facet-size 2 --facet-distance 0.2 --quality " +
                                                    q(dir / "quality.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("tets"), std::string::npos);
  const auto py = run_python(R"(
import meshio, numpy as np, json
m = meshio.read(')" + (dir / "sphere.vtu").string() + R"(')
t = m.cells_dict['tetra']; p = m.points[t]
det = np.einsum('ij,ij->i', p[:,1]-p[:,0], np.cross(p[:,2]-p[:,0], p[:,3]-p[:,0]))
q = json.load(open(')" + (dir / "quality.json").string() + R"('))
print(len(t), det.min() > 0, det.sum() / 6, q['quality']['tets'], q['quality']['inverted'])
)");
  ASSERT_EQ(py.status, 0) << py.output;
  std::istringstream in(py.output);
  long n, nq;
  std::string positive;
  double vol;
  int inverted;
  in >> n >> positive >> vol >> nq >> inverted;
  EXPECT_GT(n, 100);
  EXPECT_EQ(positive, "True");
  // The domain is the input polyhedron (not the analytic sphere): Mesh_3 approximates it within
  // the facet distance, so the volumes differ by at most area x facet distance.
  EXPECT_NEAR(vol, signed_volume(sphere), surface_area(sphere) * 0.2);
  EXPECT_EQ(nq, n);
  EXPECT_EQ(inverted, 0);
}

TEST(TetraFromSurface, BadInputsExitTwoWithoutOutput) {
  const auto dir = test::temp_dir();
  TriMesh open = test::sphere(2, 10);
  open.F.conservativeResize(open.F.rows() - 1, 3);
  write_surface(open, dir / "open.ply");
  auto r = run_tool("tetra-from-surface", q(dir / "open.ply") + " -o " + q(dir / "out.vtu"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("open.ply"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not closed"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out.vtu"));

  write_surface(test::sphere(2, 10), dir / "good.ply");
  r = run_tool("tetra-from-surface", q(dir / "good.ply") + " -o " + q(dir / "out.vtu") + " --facet-angle 35");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--facet-angle"), std::string::npos) << r.output;
  r = run_tool("tetra-from-surface", q(dir / "good.ply") + " -o " + q(dir / "out.vtu") + " --cell-size -2");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--cell-size"), std::string::npos) << r.output;
  r = run_tool("tetra-from-surface", q(dir / "good.ply") + " -o " + q(dir / "out.vtu") + " --facet-size -1");
  EXPECT_EQ(r.status, 2) << r.output;
  r = run_tool("tetra-from-surface", q(dir / "good.ply") + " -o " + q(dir / "good.ply"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out.vtu"));
}

TEST(SurfaceFromMask, BallSurfaceClosedWithItsVolume) {
  const auto dir = test::temp_dir();
  Labels3 L = shell_labels();
  Mask3 m = L.like<std::uint8_t>(0);
  for (std::size_t i = 0; i < L.size(); ++i) m[i] = L[i] != 0;  // ball of radius 11
  write_image(m, dir / "ball.nii.gz");
  const auto r = run_tool("surface-from-mask", q(dir / "ball.nii.gz") + " -o " + q(dir / "ball.stl") +
                                                   " --smooth 5 --decimate-faces 1000");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto py = run_python(R"(
import meshio, numpy as np
m = meshio.read(')" + (dir / "ball.stl").string() + R"(')
V = m.points; F = m.cells_dict['triangle']
# merge duplicated STL vertices, then count edges: closed <=> every edge in exactly two faces
_, inv = np.unique(np.round(V, 4), axis=0, return_inverse=True); F = inv.ravel()[F]
E = np.sort(np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
_, cnt = np.unique(E, axis=0, return_counts=True)
vol = np.einsum('ij,ij->i', V[m.cells_dict['triangle'][:,0]], np.cross(V[m.cells_dict['triangle'][:,1]], V[m.cells_dict['triangle'][:,2]])).sum() / 6
print(len(F), int(np.all(cnt == 2)), vol)
)");
  ASSERT_EQ(py.status, 0) << py.output;
  std::istringstream in(py.output);
  long faces;
  int closed;
  double vol;
  in >> faces >> closed >> vol;
  EXPECT_NEAR(faces, 1000, 100);
  EXPECT_EQ(closed, 1);
  EXPECT_NEAR(vol, 4.0 / 3.0 * kPi * 11 * 11 * 11, 0.05 * vol);
}

TEST(SurfaceFromMask, EmptyMaskExitsTwo) {
  const auto dir = test::temp_dir();
  write_image(Mask3(Vec3i(8, 8, 8), Vec3(1, 1, 1), 0), dir / "empty.nii.gz");
  const auto r = run_tool("surface-from-mask", q(dir / "empty.nii.gz") + " -o " + q(dir / "s.ply"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("empty"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "s.ply"));
}

TEST(MeshFromImage, ShellLabelsToHeartModel) {
  const auto dir = test::temp_dir();
  write_image(shell_labels(), dir / "labels.nii.gz");
  const auto r = run_tool("mesh-from-image", q(dir / "labels.nii.gz") + " --labels 1 --out " + q(dir / "out") +
                                                 " --decimate-faces 3000 --cell-size 2 --facet-size 2 --facet-distance 0.3");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("stage tetrahedra"), std::string::npos) << r.output;
  for (const char* f : {"heart.h5", "heart.xdmf", "heart.vtu", "heart_surface.vtp", "heart_quality.json"})
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  const auto py = run_python(R"(
import h5py, meshio, numpy as np, json
f = h5py.File(')" + (dir / "out" / "heart.h5").string() + R"(', 'r')
P = f['mesh/points'][...]; T = f['mesh/tets'][...]
p = P[T]; det = np.einsum('ij,ij->i', p[:,1]-p[:,0], np.cross(p[:,2]-p[:,0], p[:,3]-p[:,0]))
x = meshio.read(')" + (dir / "out" / "heart.xdmf").string() + R"(')
q = json.load(open(')" + (dir / "out" / "heart_quality.json").string() + R"('))
r = np.linalg.norm(P[T].mean(axis=1) - P.mean(axis=0), axis=1)
print(len(T), int(det.min() > 0), det.sum() / 6, len(x.cells_dict['tetra']), q['quality']['min_dihedral_deg'], r.min())
)");
  ASSERT_EQ(py.status, 0) << py.output;
  std::istringstream in(py.output);
  long n, nx;
  int positive;
  double vol, min_dihedral, rmin;
  in >> n >> positive >> vol >> nx >> min_dihedral >> rmin;
  EXPECT_GT(n, 500);
  EXPECT_EQ(positive, 1);
  EXPECT_EQ(nx, n);
  EXPECT_GE(min_dihedral, 10.0);
  // The voxelised shell between r = 6 and 11 (voxel centres): its cavity is a hole.
  EXPECT_NEAR(vol, 4.0 / 3.0 * kPi * (11.0 * 11 * 11 - 6.0 * 6 * 6), 0.08 * vol);
  EXPECT_GT(rmin, 5.0);
}

// Issue 16: on this box label image (1 mm voxels, 80 x 80 x 16 mm), `--cell-size 1.5
// --facet-size 1.5` together was reported to die of SIGFPE (exit 136) while either option alone
// worked. The same command must make a valid mesh of the box: its volume is the voxels' (the
// box's faces are planes, which the surface keeps exactly) and its quality the tool's bound.
TEST(MeshFromImage, BoxWithSmallCellAndFacetSizesTogether) {
  const auto dir = test::temp_dir();
  const int m = 3;
  Labels3 L(Vec3i(80 + 2 * m, 80 + 2 * m, 16 + 2 * m), Vec3(1, 1, 1), 0);
  for (int k = m; k < 16 + m; ++k)
    for (int j = m; j < 80 + m; ++j)
      for (int i = m; i < 80 + m; ++i) L(i, j, k) = 1;
  write_image(L, dir / "box.nii.gz");
  const auto r = run_tool("mesh-from-image", q(dir / "box.nii.gz") + " --labels 1 --no-anatomy --cell-size 1.5 --facet-size 1.5 -o " +
                                                 q(dir / "m"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto py = run_python(R"(
import h5py, json, numpy as np
f = h5py.File(')" + (dir / "m" / "heart.h5").string() + R"(', 'r')
P = f['mesh/points'][...]; T = f['mesh/tets'][...]
p = P[T]; det = np.einsum('ij,ij->i', p[:,1]-p[:,0], np.cross(p[:,2]-p[:,0], p[:,3]-p[:,0]))
q = json.load(open(')" + (dir / "m" / "heart_quality.json").string() + R"('))
e = np.linalg.norm(p[:, [0, 0, 0, 1, 1, 2]] - p[:, [1, 2, 3, 2, 3, 3]], axis=2)
print(int(det.min() > 0), det.sum() / 6, q['quality']['min_dihedral_deg'], e.mean(), *(P.max(axis=0) - P.min(axis=0)))
)");
  ASSERT_EQ(py.status, 0) << py.output;
  std::istringstream in(py.output);
  int positive = 0;
  double vol = 0, min_dihedral = 0, mean_edge = 0;
  Vec3 extent;
  in >> positive >> vol >> min_dihedral >> mean_edge >> extent.x() >> extent.y() >> extent.z();
  EXPECT_EQ(positive, 1);
  // The iso-surface between label and background runs on the voxels' faces: an 80 x 80 x 16 mm
  // box, up to its rounded edges and corners.
  EXPECT_NEAR(vol, 80.0 * 80 * 16, 0.01 * 80.0 * 80 * 16);
  EXPECT_NEAR(extent.x(), 80.0, 0.5);
  EXPECT_NEAR(extent.y(), 80.0, 0.5);
  EXPECT_NEAR(extent.z(), 16.0, 0.5);
  EXPECT_GE(min_dihedral, 10.0);
  EXPECT_LT(mean_edge, 1.5 * 1.5);  // the 1.5 mm cells were honoured (the default 3 mm: ~3.9 mm edges)
}

TEST(MeshFromImage, DecimationNeverLeavesThinWallsIntersecting) {
  // A large phantom heart, tilted (from scripts/bench/bench_atlas.py's third case): decimated
  // to 8000 faces in one go, its 4.8 mm RV wall once came out self-intersecting and CGAL's
  // tetrahedra refused it. The decimation now redoes itself with more faces instead.
  const auto dir = test::temp_dir();
  std::ofstream(dir / "params.json")
      << R"({"lv_endo_radius_mm": 30.0, "lv_endo_half_length_mm": 60.0, "lv_wall_mm": 10.8, "lv_apex_wall_mm": 10.8,
"base_height_mm": 21.6, "rv_center_x_mm": 24.0, "rv_center_z_mm": 12.0, "rv_radius_x_mm": 39.6,
"rv_radius_y_mm": 64.8, "rv_half_length_mm": 56.4, "rv_wall_mm": 4.8, "center_mm": [-17.049202, 19.762912, -103.30082],
"long_axis": [-0.384276, -0.4314, -0.816226], "rv_direction": [0.88165, 0.090823, -0.463081]})";
  auto r = run_tool("make-phantom", "--out " + q(dir / "ph") + " --params " + q(dir / "params.json") +
                                        " --modality labels --static --spacing 1.5 1.5 1.5 --no-surfaces -q");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_tool("mesh-from-image", q(dir / "ph" / "labels.nii.gz") + " --labels 1 --no-anatomy --out " + q(dir / "m"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "m" / "heart.h5"));
}

TEST(MeshFromImage, BadInputsExitTwoWithoutOutput) {
  const auto dir = test::temp_dir();
  write_image(shell_labels(), dir / "labels.nii.gz");
  auto r = run_tool("mesh-from-image", q(dir / "labels.nii.gz") + " --labels 7 --out " + q(dir / "out"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("empty"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out" / "heart.h5"));
  r = run_tool("mesh-from-image", q(dir / "labels.nii.gz") + " --out " + q(dir / "out"));
  EXPECT_EQ(r.status, 2) << r.output;
  r = run_tool("mesh-from-image", q(dir / "labels.nii.gz") + " --labels 1 --facet-angle 45 --out " + q(dir / "out"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--facet-angle"), std::string::npos) << r.output;
  r = run_tool("mesh-from-image", q(dir / "missing.nii.gz") + " --labels 1 --out " + q(dir / "out"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out" / "heart.h5"));
}

}  // namespace
}  // namespace proheart
