// mesh-from-image on thick-slice stacks (cine MRI: 8 mm slices, 1.3 mm pixels): the phantom's ED
// labels rendered at 1.3 x 1.3 x 8 mm, meshed with the shape-based interpolation (the default)
// and without it (--thick-slices off, the staircase), against the phantom's exact surfaces; and
// the Sunnybrook ED label (skipped without ../shared/data), against the expert's volumes.
//
// Tolerance. The staircase puts the surface anywhere within half a slice (4 mm) of where it is
// along the slice axis, an error of first order in the slice spacing s (~ s/2 |n_z| at worst on
// a wall of normal n); the interpolation's is of second order (the chord error s^2 / 8R of the
// outline, 0.3 mm on the LV's 25 mm radius, plus half a pixel). The 95th percentile of the
// distance to the exact boundary, on both lv_endo and epi, must be within s/8 = 1 mm with the
// interpolation, and is not without it.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "analysis/cavity_volume.h"
#include "io/heart_model_io.h"
#include "phantom/phantom.h"
#include "phantom/phantom_surfaces.h"
#include "surface/surface_measures.h"
#include "tetmesh/manifold.h"
#include "test_support.h"

namespace proheart {
namespace {
namespace fs = std::filesystem;

using test::q;

nlohmann::json quality_of(const fs::path& dir) {
  std::ifstream f(dir / "heart_quality.json");
  return nlohmann::json::parse(f);
}

/// Area-weighted 95th percentile (mm) of the distance from surface `F` (triangle centroids and
/// vertices, each with a third of the areas around it) to the exact boundary.
double p95_distance(const Points& P, const Triangles& F, const PhantomBoundaryDistance& exact) {
  std::vector<std::pair<double, double>> dw;  // distance, weight
  for (Eigen::Index t = 0; t < F.rows(); ++t) {
    const Vec3 a = P.row(F(t, 0)), b = P.row(F(t, 1)), c = P.row(F(t, 2));
    const double area = 0.5 * (b - a).cross(c - a).norm();
    dw.emplace_back(exact((a + b + c) / 3), area / 2);
    for (const Vec3& v : {a, b, c}) dw.emplace_back(exact(v), area / 6);
  }
  std::sort(dw.begin(), dw.end());
  double total = 0;
  for (const auto& [d, w] : dw) total += w;
  double acc = 0;
  for (const auto& [d, w] : dw) {
    acc += w;
    if (acc >= 0.95 * total) return d;
  }
  return dw.back().first;
}

/// Boundary loops of `F` and whether it is edge-manifold.
int boundary_loops(const Triangles& F, bool* manifold) {
  const CavityTopology topo = cavity_topology(F, "lv_endo");  // throws if not manifold
  if (manifold) *manifold = true;
  return static_cast<int>(topo.loops.size());
}

TEST(MeshFromImageThick, PhantomCineStackWithinAnEighthOfASliceWhereTheStaircaseIsNot) {
  const auto dir = test::temp_dir();
  auto r = test::run_tool("make-phantom", "--out " + q(dir / "ph") +
                                              " --static --modality labels --spacing 1.3 1.3 8 --no-surfaces -q");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("mesh-from-image", q(dir / "ph" / "labels.nii.gz") + " --labels 1 --out " + q(dir / "interp"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("shape-based interpolation"), std::string::npos) << r.output;  // said in the log
  r = test::run_tool("mesh-from-image",
                     q(dir / "ph" / "labels.nii.gz") + " --labels 1 --thick-slices off --out " + q(dir / "stair") + " -q");
  ASSERT_EQ(r.status, 0) << r.output;

  const Phantom ph;  // make-phantom's defaults
  const PhantomBoundaryDistance exact(ph, 0.0);
  const double s = 8.0;
  std::map<std::string, std::map<std::string, double>> p95;
  for (const char* m : {"interp", "stair"}) {
    const HeartModel model = read_heart_model(dir / m / "heart.h5");
    for (const char* surf : {"lv_endo", "epi"}) {
      ASSERT_TRUE(model.surfaces.count(surf)) << m << " " << surf;
      p95[m][surf] = p95_distance(model.mesh.points, model.surfaces.at(surf), exact);
    }
  }
  for (const char* surf : {"lv_endo", "epi"}) {
    EXPECT_LT(p95["interp"][surf], s / 8) << surf;
    EXPECT_GT(p95["stair"][surf], s / 8) << surf;
  }

  // The interpolated model: recorded as such, lv_endo manifold and open at the base only (one
  // boundary loop: capped, the cavity is closed), the quality floor, no non-manifold boundary.
  const nlohmann::json qj = quality_of(dir / "interp");
  EXPECT_TRUE(qj["thick_slices"]["interpolated"].get<bool>());
  EXPECT_NEAR(qj["thick_slices"]["output_slice_spacing_mm"].get<double>(), 8.0 / 6, 1e-9);
  EXPECT_EQ(qj["quality"]["tets_below_10_deg"].get<int>(), 0);
  EXPECT_GE(qj["quality"]["min_dihedral_deg"].get<double>(), 10.0);
  EXPECT_TRUE(qj["quality_floor_met"].get<bool>());
  const HeartModel model = read_heart_model(dir / "interp" / "heart.h5");
  EXPECT_TRUE(model.metadata["meshing"]["thick_slices"]["interpolated"].get<bool>());
  bool manifold = false;
  EXPECT_EQ(boundary_loops(model.surfaces.at("lv_endo"), &manifold), 1);
  EXPECT_TRUE(manifold);
  const TriMesh cavity = closed_cavity(model.mesh.points, cavity_topology(model.surfaces.at("lv_endo")));
  EXPECT_TRUE(check_topology(cavity).watertight()) << check_topology(cavity).summary();
  const ManifoldRepair nm = count_non_manifold_boundary(model.mesh);
  EXPECT_EQ(nm.edges + nm.vertices, 0u);
}

fs::path sunnybrook_label() {
  const fs::path beside = test::source_dir().parent_path() / "shared" / "data" / "sunnybrook-SCD0000301";
  const fs::path c = fs::exists(beside) ? beside : fs::path("/work/shared/data/sunnybrook-SCD0000301");
  return c / "nifti" / "SCD0000301_frame20_gt.nii.gz";
}

TEST(MeshFromImageThick, SunnybrookEdLabelClosedManifoldWithItsBaseAndTheFloor) {
  const fs::path label = sunnybrook_label();
  if (!fs::exists(label)) GTEST_SKIP() << "no Sunnybrook data at " << label;
  const auto dir = test::temp_dir();
  const auto r = test::run_tool("mesh-from-image", q(label) + " --labels 2 --lv-label 1 --out " + q(dir / "m") + " -q");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json qj = quality_of(dir / "m");
  EXPECT_TRUE(qj["thick_slices"]["interpolated"].get<bool>());
  EXPECT_EQ(qj["thick_slices"]["apex_slice"].get<int>(), 9);  // the stack stops before the apex
  EXPECT_EQ(qj["thick_slices"]["base_slice"].get<int>(), 0);
  EXPECT_EQ(qj["quality"]["tets_below_10_deg"].get<int>(), 0);
  EXPECT_GE(qj["quality"]["min_dihedral_deg"].get<double>(), 10.0);

  const HeartModel model = read_heart_model(dir / "m" / "heart.h5");
  const Points& P = model.mesh.points;
  ASSERT_TRUE(model.surfaces.count("base"));
  EXPECT_GT(model.surfaces.at("base").rows(), 200);
  // lv_endo: manifold, one boundary loop, on the base plane (the basal slice's outer face).
  const CavityTopology topo = cavity_topology(model.surfaces.at("lv_endo"), "lv_endo");
  ASSERT_EQ(topo.loops.size(), 1u);
  const auto& ts = qj["thick_slices"];
  const Vec3 bp(ts["base_point_mm"][0].get<double>(), ts["base_point_mm"][1].get<double>(),
                ts["base_point_mm"][2].get<double>());
  const Vec3 bn(ts["base_normal"][0].get<double>(), ts["base_normal"][1].get<double>(),
                ts["base_normal"][2].get<double>());
  double off_plane = 0;
  for (int v : topo.loops[0]) off_plane = std::max(off_plane, std::abs((Vec3(P.row(v)) - bp).dot(bn)));
  // Within one boundary triangle of the plane (--facet-size 3 mm: the rim is where the base's
  // triangles meet lv_endo's, on the rounded 90-degree corner of the cut).
  EXPECT_LT(off_plane, 3.0);
  EXPECT_TRUE(check_topology(closed_cavity(P, topo)).watertight());
  // Volumes against the expert's slice summation (LV cavity 232.7 mL, myocardium 126.6 mL): the
  // interpolated outline follows chords between slices instead of 8 mm steps, and the apex cap
  // adds wall beyond the last slice (its area x ~4 mm, about 3 mL): within 5%.
  const double cavity_ml = cavity_volume(P, topo) / 1000, myo_ml = model.mesh.tet_count() ? [&] {
    double v = 0;
    for (Eigen::Index t = 0; t < model.mesh.tet_count(); ++t) {
      const Vec3 a = P.row(model.mesh.tets(t, 0)), b = P.row(model.mesh.tets(t, 1)), c = P.row(model.mesh.tets(t, 2)),
                 d = P.row(model.mesh.tets(t, 3));
      v += (b - a).dot((c - a).cross(d - a)) / 6;
    }
    return v / 1000;
  }() : 0.0;
  EXPECT_NEAR(cavity_ml, 232.7, 0.05 * 232.7);
  EXPECT_NEAR(myo_ml, 126.6, 0.05 * 126.6);
  const ManifoldRepair nm = count_non_manifold_boundary(model.mesh);
  EXPECT_EQ(nm.edges + nm.vertices, 0u);
}

TEST(MeshFromImageThick, StaircaseIsReportedAndBadThickSliceOptionsExitTwo) {
  const auto dir = test::temp_dir();
  auto r = test::run_tool("make-phantom", "--out " + q(dir / "ph") +
                                              " --static --modality labels --spacing 1.3 1.3 8 --no-surfaces -q");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string in = q(dir / "ph" / "labels.nii.gz") + " --labels 1 --no-anatomy ";
  r = test::run_tool("mesh-from-image", in + "--thick-slices sometimes --out " + q(dir / "a"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--thick-slices"), std::string::npos) << r.output;
  r = test::run_tool("mesh-from-image", in + "--slice-spacing -1 --out " + q(dir / "a"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--slice-spacing"), std::string::npos) << r.output;
  r = test::run_tool("mesh-from-image", in + "--thick-ratio 0 --out " + q(dir / "a"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_FALSE(fs::exists(dir / "a" / "heart.h5"));
  // --frame: frame 0 of a 3D image is the image; another frame is an InputError naming it.
  r = test::run_tool("mesh-from-image", in + "--frame 3 --out " + q(dir / "a"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("frame"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "a" / "heart.h5"));
  // Forced off on a thick stack: the record says so.
  r = test::run_tool("mesh-from-image", in + "--frame 0 --thick-slices off --decimate-faces 4000 --out " + q(dir / "b") + " -q");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(quality_of(dir / "b")["thick_slices"]["interpolated"].get<bool>());
}

}  // namespace
}  // namespace proheart
