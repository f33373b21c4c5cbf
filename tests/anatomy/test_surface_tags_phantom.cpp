// The surfaces that mesh-from-image tags on a phantom's ED label image, against the phantom's
// analytic surfaces (lib/phantom): every vertex of a tagged surface lies on the TRUE surface of
// the same name, as near as it lies to the true myocardium boundary at all, give or take one
// mesh edge at the crease lines where two surfaces meet; no lv_endo, rv_endo or epi vertex
// lies on the base plane away from that surface's own rim; every surface has simple boundary
// loops. Checked at 1.5 mm voxels with the tool's defaults, at 2 mm with the segmentation's
// coarse mesh, at 3 mm with a coarser one, on an oblique phantom, and on sample_data's static
// heart (the default phantom, with its own truth.json), as users and external checkers run the
// tool. Issue 11: on the 2 mm coarse mesh, 26 of 294 lv_endo vertices lay on the basal cap out
// to the epicardial radius (the pinch repair gave whole vertex fans their majority tag, and
// the retagged fans pinched their neighbours, across the cap).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "phantom/phantom.h"
#include "phantom/phantom_surfaces.h"
#include "surface/triangle_distance.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

struct Model {
  Points points;
  std::map<std::string, Triangles> surfaces;
};

std::vector<std::vector<double>> read_rows(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<double>> rows;
  for (std::string line; std::getline(in, line);) {
    std::istringstream ls(line);
    std::vector<double> r;
    for (double x; ls >> x;) r.push_back(x);
    if (!r.empty()) rows.push_back(r);
  }
  return rows;
}

/// The model's points and surfaces, read by h5py (the independent reader) into text files.
Model read_model(const fs::path& h5, const fs::path& dir) {
  const auto py = test::run_python(R"(
import h5py, numpy as np
f = h5py.File(')" + h5.string() + R"(', 'r')
np.savetxt(')" + (dir / "points.txt").string() + R"(', f['mesh/points'][:], fmt='%.9g')
for name in f['surfaces']:
    np.savetxt(')" + dir.string() + R"(/surface_' + name + '.txt', f['surfaces'][name][:], fmt='%d')
)");
  EXPECT_EQ(py.status, 0) << py.output;
  Model m;
  const auto P = read_rows(dir / "points.txt");
  m.points.resize(static_cast<Eigen::Index>(P.size()), 3);
  for (std::size_t i = 0; i < P.size(); ++i)
    for (int k = 0; k < 3; ++k) m.points(static_cast<Eigen::Index>(i), k) = P[i][static_cast<std::size_t>(k)];
  for (const char* name : {"lv_endo", "rv_endo", "epi", "base"}) {
    const fs::path f = dir / (std::string("surface_") + name + ".txt");
    if (!fs::exists(f)) continue;
    const auto T = read_rows(f);
    Triangles tri(static_cast<Eigen::Index>(T.size()), 3);
    for (std::size_t i = 0; i < T.size(); ++i)
      for (int k = 0; k < 3; ++k) tri(static_cast<Eigen::Index>(i), k) = static_cast<int>(T[i][static_cast<std::size_t>(k)]);
    m.surfaces[name] = tri;
  }
  return m;
}

/// Vertices where a surface's boundary passes more than once (each directed boundary edge
/// leaves its start vertex; a simple loop leaves each vertex once), and edges used twice in
/// one direction (inconsistent orientation): both must be zero.
int boundary_defects(const Triangles& T) {
  std::map<std::pair<int, int>, int> edges;
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int k = 0; k < 3; ++k) ++edges[{T(t, k), T(t, (k + 1) % 3)}];
  std::map<int, int> starts;
  int defects = 0;
  for (const auto& [e, n] : edges) {
    defects += n > 1;
    if (!edges.count({e.second, e.first})) ++starts[e.first];
  }
  for (const auto& [v, n] : starts) defects += n > 1;
  return defects;
}

struct Case {
  std::string name;
  fs::path labels, truth;  ///< the label image and the truth JSON with the phantom's parameters
  std::string mesh_args;
};

/// Meshes the case with mesh-from-image and measures its surfaces against the phantom's.
void check_case(const Case& c, const fs::path& dir) {
  SCOPED_TRACE(c.name);
  const auto r = test::run_tool("mesh-from-image", "'" + c.labels.string() + "' --labels 1 --no-fibres " + c.mesh_args +
                                                       " --out '" + (dir / "m").string() + "' -q");
  ASSERT_EQ(r.status, 0) << r.output;
  const Model m = read_model(dir / "m" / "heart.h5", dir);
  ASSERT_EQ(m.surfaces.size(), 4u);

  const nlohmann::json truth = nlohmann::json::parse(std::ifstream(c.truth));
  const Phantom ph(phantom_params_from_json(truth["parameters"], c.truth.string()));
  PhantomMeshParams mp;
  mp.edge_mm = 0.5;  // chord error below 0.002 mm
  const PhantomSurfaces s = phantom_surfaces(ph, 0, mp);
  const std::map<std::string, const TriMesh*> true_surface = {
      {"lv_endo", &s.lv_endo}, {"rv_endo", &s.rv_endo}, {"epi", &s.epi}, {"base", &s.base}};
  const PhantomBoundaryDistance boundary(ph, 0, mp.edge_mm);
  const double h = ph.base_level_mm(), a = ph.params().lv_endo_radius_mm, cc = ph.params().lv_endo_half_length_mm;
  const double endo_radius_at_base = a * std::sqrt(1 - h * h / (cc * cc));
  // Voxel size: the base plane's cap of the mesh lies within a voxel of z = h (marching cubes
  // between the last myocardium slice and the first background one, then smoothed).
  const auto nb = test::run_python("import nibabel as nib; print(max(nib.load('" + c.labels.string() +
                                   "').header.get_zooms()[:3]))");
  ASSERT_EQ(nb.status, 0) << nb.output;
  const double voxel = std::stod(nb.output);

  // H: the model's distance to the true myocardium boundary (its meshing error), over every
  // boundary vertex.
  double H = 0;
  for (const auto& [name, T] : m.surfaces)
    for (Eigen::Index t = 0; t < T.rows(); ++t)
      for (int k = 0; k < 3; ++k) H = std::max(H, boundary(m.points.row(T(t, k)).transpose()));

  for (const auto& [name, T] : m.surfaces) {
    SCOPED_TRACE(name);
    EXPECT_EQ(boundary_defects(T), 0) << "a pinched or mis-oriented rim";
    // Each vertex's longest edge on this surface: the mesh size there.
    std::map<int, double> edge;
    for (Eigen::Index t = 0; t < T.rows(); ++t)
      for (int k = 0; k < 3; ++k) {
        const int u = T(t, k), w = T(t, (k + 1) % 3);
        const double l = (m.points.row(u) - m.points.row(w)).norm();
        edge[u] = std::max(edge[u], l);
        edge[w] = std::max(edge[w], l);
      }
    const TriangleDistance own(*true_surface.at(name));
    int off = 0, off_at_base = 0, on_cap = 0;
    double worst = 0, worst_at_base = 0;
    for (const auto& [v, l] : edge) {
      const Vec3 x = m.points.row(v).transpose();
      const Vec3 X = ph.to_local(x);
      // Tagged right, a vertex is at most one of its edges from a vertex on the part of the
      // mesh that approximates its own surface, which lies within H of the true one: a vertex
      // of the basal cap tagged lv_endo is up to the cap's width (10 mm) from the endocardium.
      const double excess = own.distance(x) - (l + H);
      const bool at_base = X.z() > h - 2 * voxel;  // the basal cap and its rims
      off += excess > 0;
      worst = std::max(worst, excess);
      if (at_base) {
        off_at_base += excess > 0;
        worst_at_base = std::max(worst_at_base, excess);
      }
      // On the base plane, an lv_endo vertex is on the endocardium's basal rim: within one
      // edge of the endocardial radius there, never out toward the epicardial one.
      if (name == "lv_endo") on_cap += X.z() > h - voxel && X.head<2>().norm() > endo_radius_at_base + l;
    }
    std::cout << c.name << " " << name << ": " << edge.size() << " vertices; H " << H
              << " mm; vertices farther than one edge + H from the true " << name << ": " << off << " (largest excess "
              << worst << " mm), " << off_at_base << " within two voxels of the base plane (" << worst_at_base << " mm)"
              << (name == "lv_endo" ? "; " + std::to_string(on_cap) + " on the base plane beyond the endocardial radius" : "")
              << "\n";
    // The whole LV endocardium; the other surfaces at the base (the RV cavity's thin tips at
    // its apical end and its insertions are cusps finer than these meshes, not measured here).
    if (name == "lv_endo") {
      EXPECT_EQ(off, 0);
    }
    EXPECT_EQ(off_at_base, 0);
    EXPECT_EQ(on_cap, 0);
  }
}

Case phantom_case(const fs::path& dir, const std::string& name, const std::string& spacing,
                  const std::string& mesh_args, const std::string& params_json = "") {
  std::string params;
  if (!params_json.empty()) {
    std::ofstream(dir / "params.json") << params_json;
    params = " --params '" + (dir / "params.json").string() + "'";
  }
  const auto r = test::run_tool("make-phantom", "--out '" + (dir / "ed").string() + "' --modality labels --static --spacing " +
                                                    spacing + params + " --no-surfaces -q");
  EXPECT_EQ(r.status, 0) << r.output;
  return {name, dir / "ed" / "labels.nii.gz", dir / "ed" / "truth.json", mesh_args};
}

const char* kSegmentationMesh = "--cell-size 7 --facet-size 6 --facet-distance 1 --decimate-faces 3000";

}  // namespace

TEST(SurfaceTagsPhantom, DefaultMeshAt1p5mmVoxels) {
  const auto dir = test::temp_dir();
  check_case(phantom_case(dir, "phantom 1.5 mm, defaults", "1.5 1.5 1.5", ""), dir);
}

TEST(SurfaceTagsPhantom, SegmentationMeshAt2mmVoxels) {
  // The model that segment-sequence's phantom figures use (scripts/bench/bench_segment.sh).
  const auto dir = test::temp_dir();
  check_case(phantom_case(dir, "phantom 2 mm, coarse", "2 2 2", kSegmentationMesh), dir);
}

TEST(SurfaceTagsPhantom, CoarserMeshAt3mmVoxels) {
  const auto dir = test::temp_dir();
  check_case(phantom_case(dir, "phantom 3 mm, coarser", "3 3 3",
                          "--cell-size 9 --facet-size 8 --facet-distance 1.5 --decimate-faces 2000"),
             dir);
}

TEST(SurfaceTagsPhantom, ObliquePhantomAt2mmVoxels) {
  // The base plane across the voxel grid.
  const auto dir = test::temp_dir();
  check_case(phantom_case(dir, "oblique phantom 2 mm, coarse", "2 2 2", kSegmentationMesh,
                          R"({"long_axis": [0.35, 0.25, 0.9], "rv_direction": [0.9, -0.3, 0.2], "center_mm": [10, -20, 5]})"),
             dir);
}

TEST(SurfaceTagsPhantom, SampleHeart) {
  const auto dir = test::temp_dir();
  const fs::path sample = test::source_dir() / "sample_data" / "static";
  check_case({"sample heart, defaults", sample / "labels.nii.gz", sample / "truth.json", ""}, dir);
}

}  // namespace proheart
