// label-mesh and map-fibres on a model meshed from the phantom's ED labels: the model read back
// by h5py (independent reader) has the four surfaces, every AHA segment, and unit fibres; bad
// input exits 2 and leaves nothing. With sample_data's atlas (another, smaller heart placed and
// tilted elsewhere), the zones and fibres the tools map onto the sample heart are compared with
// the sample phantom's own zones and fibre field (the same rules on its own geometry).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "phantom/phantom.h"
#include "phantom/phantom_atlas.h"
#include "test_support.h"

namespace proheart {

TEST(AnatomyTools, LabelMeshThenMapFibresOnThePhantom) {
  const auto dir = test::temp_dir();
  const std::string d = dir.string();
  auto r = test::mesh_phantom_ed(dir, "1.5 1.5 1.5", "--no-anatomy");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("map-fibres", d + "/m/heart.h5 -o " + d + "/m/nofibres.h5");
  EXPECT_EQ(r.status, 2) << r.output;  // no lv_endo/epi yet
  EXPECT_NE(r.output.find("/surfaces"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "m" / "nofibres.h5"));
  r = test::run_tool("label-mesh", d + "/m/heart.h5 -o " + d + "/m/heart.h5");
  EXPECT_EQ(r.status, 2) << r.output;  // refuses to overwrite its input

  r = test::run_tool("label-mesh", d + "/m/heart.h5 -o " + d + "/m/labelled.h5 --label-image " + d + "/ed/labels.nii.gz -q");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("map-fibres", d + "/m/labelled.h5 -o " + d + "/m/fibres.h5 -q");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto py = test::run_python(R"(
import h5py, numpy as np, sys
f = h5py.File(')" + d + R"(/m/fibres.h5', 'r')
assert sorted(f['surfaces'].keys()) == ['base', 'epi', 'lv_endo', 'rv_endo'], list(f['surfaces'].keys())
m = f['mesh/tets'].shape[0]
aha = f['cells/aha'][:]
assert aha.shape == (m,) and aha.min() >= 0 and aha.max() <= 17
assert set(range(1, 18)) <= set(np.unique(aha)), np.unique(aha)
fib = f['cells/fibres'][:]
assert fib.shape == (m, 3) and np.all(np.isfinite(fib))
assert np.abs(np.linalg.norm(fib, axis=1) - 1).max() < 1e-6
print('ok')
)");
  EXPECT_EQ(py.status, 0) << py.output;
}

TEST(AnatomyTools, TheSampleAtlasGivesTheSampleHeartItsOwnZonesAndFibres) {
  const auto dir = test::temp_dir();
  const std::string d = dir.string(), sample = (test::source_dir() / "sample_data").string();
  auto r = test::run_tool("mesh-from-image", sample + "/static/labels.nii.gz --labels 1 --out " + d + "/m --atlas " + sample +
                                                 "/atlas/atlas_zones.nii.gz --atlas-fibres " + sample +
                                                 "/atlas/atlas_fibres.nii.gz -q");
  ASSERT_EQ(r.status, 0) << r.output;
  // h5py: centroids, zones and fibres of every tet.
  const auto table = dir / "tets.txt";
  auto py = test::run_python(R"(
import h5py, numpy as np
f = h5py.File(')" + d + R"(/m/heart.h5', 'r')
p = f['mesh/points'][:]; t = f['mesh/tets'][:]
z = f['cells/labels'][:]; fib = f['cells/fibres'][:]; sh = f['cells/sheets'][:]
assert z.shape == (t.shape[0],) and fib.shape == (t.shape[0], 3) and sh.shape == fib.shape
assert abs(np.linalg.norm(sh, axis=1) - 1).max() < 1e-6 and abs((sh * fib).sum(axis=1)).max() < 1e-6
np.savetxt(')" + table.string() + R"(', np.column_stack([p[t].mean(axis=1), z, fib]), fmt='%.6f')
)");
  ASSERT_EQ(py.status, 0) << py.output;
  const Phantom ph;  // the sample heart (default parameters)
  std::ifstream in(table);
  std::size_t n = 0, agree = 0;
  std::vector<double> angles;
  std::vector<int> seen(8, 0);
  for (std::string line; std::getline(in, line); ++n) {
    std::istringstream ls(line);
    Vec3 c, f;
    double z;
    ls >> c.x() >> c.y() >> c.z() >> z >> f.x() >> f.y() >> f.z();
    const int zone = static_cast<int>(z);
    ASSERT_GE(zone, 1);
    ASSERT_LE(zone, kAtlasZoneCount);
    ++seen[static_cast<std::size_t>(zone)];
    ASSERT_NEAR(f.norm(), 1, 1e-5);
    agree += phantom_atlas_zone(ph, c) == zone;
    // Fibres in the LV free wall's mid-wall, where both hearts' fields are smooth.
    const Vec3 X = ph.to_local(c);
    bool rv_wall = false;
    if (ph.label_ed_local(X, &rv_wall) != kPhantomMyocardium || rv_wall || X.x() > 0 || X.head<2>().norm() < 10) continue;
    const double s = phantom_transmural_depth(ph, X, false);
    if (s < 0.25 || s > 0.75 || X.z() > ph.base_level_mm() - 5) continue;
    angles.push_back(std::acos(std::min(1.0, std::abs(f.dot(phantom_fibre(ph, c))))) * 180 / 3.14159265358979323846);
  }
  ASSERT_GT(n, 10000u);
  for (int zone = 1; zone <= kAtlasZoneCount; ++zone) EXPECT_GT(seen[static_cast<std::size_t>(zone)], 0) << zone;
  // The atlas is another heart: its zones land within a few mm of the sample's own, not exactly.
  EXPECT_GT(static_cast<double>(agree) / n, 0.8) << agree << " of " << n;
  // Its fibres, carried by the alignment, follow the sample's own field. The helix turns 12
  // degrees per mm across the wall, and the two hearts are not exactly similar, so a few tenths
  // of a mm of misplacement cost a few degrees: 95% within 10 degrees.
  ASSERT_GT(angles.size(), 500u);
  std::sort(angles.begin(), angles.end());
  const double median = angles[angles.size() / 2], p95 = angles[angles.size() * 95 / 100];
  EXPECT_LT(p95, 10.0);
  std::cout << "sample atlas -> sample heart: " << 100.0 * agree / n << "% of tets in the sample's own zone; mid-wall LV "
            << "fibres against the sample's field: median " << median << " deg, 95% " << p95 << " deg\n";

  // Bad input: a scalar image as the fibre vectors, an atlas far from the mesh with --align none.
  r = test::run_tool("map-fibres", d + "/m/heart.h5 -o " + d + "/m/bad.h5 --vectors " + sample + "/atlas/atlas_zones.nii.gz");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("atlas_zones.nii.gz"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "m" / "bad.h5"));
  r = test::run_tool("label-mesh", d + "/m/heart.h5 -o " + d + "/m/bad.h5 --atlas " + sample +
                                       "/atlas/atlas_zones.nii.gz --align none");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("overlap"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "m" / "bad.h5"));
  // The stored alignment is reused by map-fibres.
  r = test::run_tool("map-fibres", d + "/m/heart.h5 -o " + d + "/m/again.h5 --vectors " + sample + "/atlas/atlas_fibres.nii.gz");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("stored atlas alignment"), std::string::npos) << r.output;
}

// A heart so coarse that a Laplace problem of the LDRB fibres has no interior unknown (every node
// is on a tagged surface): mesh-from-image died of SIGSEGV in CHOLMOD; now the fibres are made.
TEST(AnatomyTools, FibresOnAHeartWithoutInteriorNodes) {
  const auto dir = test::temp_dir();
  const auto r = test::mesh_phantom_ed(dir, "3 3 3", "--cell-size 12 --facet-size 10 --facet-distance 2 --decimate-faces 1000");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto py = test::run_python(R"(
import h5py, numpy as np
f = h5py.File(')" + (dir / "m" / "heart.h5").string() + R"(', 'r')
fib = f['cells/fibres'][...]
print(len(fib), bool(np.all(np.isfinite(fib))), float(np.abs(np.linalg.norm(fib, axis=1) - 1).max()))
)");
  ASSERT_EQ(py.status, 0) << py.output;
  std::istringstream in(py.output);
  long n = 0;
  std::string finite;
  double worst = 1;
  in >> n >> finite >> worst;
  EXPECT_GT(n, 100);
  EXPECT_EQ(finite, "True");
  EXPECT_LT(worst, 1e-6);  // unit fibres
}

TEST(AnatomyTools, TaggedSurfacesHaveSimpleBoundaryLoopsOnACoarseMesh) {
  // At 2 mm voxels the LV endocardium's rim once came out pinched (two boundary edges leaving
  // one vertex), which heart-report refuses. h5py checks every surface of the model.
  const auto dir = test::temp_dir();
  const std::string d = dir.string();
  const auto r = test::mesh_phantom_ed(dir, "2 2 2", "--no-fibres");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto py = test::run_python(R"(
import h5py, collections
f = h5py.File(')" + d + R"(/m/heart.h5', 'r')
assert len(f['surfaces']) == 4, list(f['surfaces'])
for name in f['surfaces']:
    tri = f['surfaces'][name][:]
    edges = collections.Counter()
    for a, b, c in tri:
        for e in ((a, b), (b, c), (c, a)):
            edges[e] += 1
    starts = collections.Counter(a for (a, b) in edges if (b, a) not in edges)
    bad = [v for v, n in starts.items() if n > 1]
    assert not bad, (name, len(bad), bad[:5])
    assert all(n == 1 for n in edges.values()), name
print('ok')
)");
  EXPECT_EQ(py.status, 0) << py.output;
}

}  // namespace proheart
