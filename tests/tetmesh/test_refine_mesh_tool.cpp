// refine-mesh end to end on a coarse model of the sample heart (mesh-from-image), its output read
// back by h5py: 8 children per tet, the same volume, one new node per edge (numpy's count), the
// children's data their parent's, the surfaces 4 times as many with the same area; bad input is
// exit 2 with the file named and no output.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

using test::q;

// The sample's ED labels meshed coarse (a few thousand tets; surfaces, AHA, the sample atlas's
// zones as labels, LDRB fibres and sheets), once per build of mesh-from-image.
fs::path coarse_sample_model() {
  const fs::path d = test::shared_case("refine-coarse-sample-atlas", {"mesh-from-image"}, [](const fs::path& dir) {
    const auto r = test::run_tool("mesh-from-image", q(test::source_dir() / "sample_data/static/labels.nii.gz") +
                                                         " --labels 1 --cell-size 5 --facet-size 5 --facet-distance 1 "
                                                         "--decimate-faces 3000 --atlas " +
                                                         q(test::source_dir() / "sample_data/atlas/atlas_zones.nii.gz") +
                                                         " -q --out " + q(dir / "m"));
    ASSERT_EQ(r.status, 0) << r.output;
  });
  return d / "m" / "heart.h5";
}

TEST(RefineMeshTool, SampleHeartReadBackByH5py) {
  const fs::path in = coarse_sample_model();
  ASSERT_TRUE(fs::exists(in));
  const fs::path dir = test::temp_dir();
  for (int levels : {1, 2}) {
    SCOPED_TRACE(levels);
    const fs::path out = dir / ("fine" + std::to_string(levels) + ".h5");
    const auto r = test::run_tool("refine-mesh", q(in) + " -o " + q(out) + " --levels " + std::to_string(levels));
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("refine-mesh: "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("min dihedral"), std::string::npos) << r.output;
    ASSERT_TRUE(fs::exists(out));
    ASSERT_TRUE(fs::exists(dir / ("fine" + std::to_string(levels) + ".xdmf")));
    const auto py = test::run_python(R"(
import h5py, json, numpy as np
levels = )" + std::to_string(levels) + R"(
a = h5py.File(')" + in.string() + R"(', 'r'); b = h5py.File(')" + out.string() + R"(', 'r')
def vol(f):
    P = f['mesh/points'][...]; T = f['mesh/tets'][...]; p = P[T]
    return np.einsum('ij,ij->i', p[:,1]-p[:,0], np.cross(p[:,2]-p[:,0], p[:,3]-p[:,0])) / 6
def edges(T):
    e = np.sort(T[:, [0, 0, 0, 1, 1, 2, 1, 2, 3, 2, 3, 3]].reshape(-1, 2, 6).transpose(0, 2, 1).reshape(-1, 2), axis=1)
    return len(np.unique(e, axis=0))
def area(P, F):
    return 0.5 * np.linalg.norm(np.cross(P[F[:,1]] - P[F[:,0]], P[F[:,2]] - P[F[:,0]]), axis=1).sum()
va, vb = vol(a), vol(b)
Ta = a['mesh/tets'][...]; Tb = b['mesh/tets'][...]
Pa = a['mesh/points'][...]; Pb = b['mesh/points'][...]
n = 8 ** levels
par = np.arange(len(Tb)) // n
out = {}
out['ratio'] = len(Tb) / len(Ta)
out['vol_rel'] = abs(vb.sum() - va.sum()) / va.sum()
out['min_det_pos'] = bool(vb.min() > 0)
out['child_vol_rel'] = float(np.max(np.abs(np.bincount(par, vb) - va) / va))
# points: the parent's first, then one per edge (the edges of every level for 2 levels)
Pexpect = len(Pa) + edges(Ta) if levels == 1 else None
out['points_ok'] = bool(np.array_equal(Pb[:len(Pa)], Pa)) and (Pexpect is None or len(Pb) == Pexpect)
for k in ['labels', 'aha']:
    if 'cells/' + k in a:
        out[k] = bool(np.array_equal(b['cells/' + k][...], a['cells/' + k][...][par]))
for k in ['fibres', 'sheets']:
    if 'cells/' + k in a:
        out[k] = bool(np.array_equal(b['cells/' + k][...], a['cells/' + k][...][par]))
s = {}
for name in a['surfaces']:
    Fa = a['surfaces/' + name][...]; Fb = b['surfaces/' + name][...]
    s[name] = [len(Fb) / len(Fa), abs(area(Pb, Fb) - area(Pa, Fa)) / area(Pa, Fa)]
out['surfaces'] = s
ma = json.loads(a.attrs['metadata']); mb = json.loads(b.attrs['metadata'])
out['meta_kept'] = all(mb[k] == ma[k] for k in ma if k != 'proheart_version')
out['refinement'] = mb['refinement']
out['made_by'] = mb['refine-mesh']['tool']
out['parent_tets'] = len(Ta)
print(json.dumps(out))
)");
    ASSERT_EQ(py.status, 0) << py.output;
    const auto j = nlohmann::json::parse(py.output);
    EXPECT_EQ(j["ratio"].get<double>(), levels == 1 ? 8.0 : 64.0);
    EXPECT_LT(j["vol_rel"].get<double>(), 1e-12);
    EXPECT_LT(j["child_vol_rel"].get<double>(), 1e-12);
    EXPECT_TRUE(j["min_det_pos"].get<bool>());
    EXPECT_TRUE(j["points_ok"].get<bool>());
    for (const char* k : {"labels", "aha", "fibres", "sheets"}) {
      ASSERT_TRUE(j.contains(k)) << k << " missing from the sample model";
      EXPECT_TRUE(j[k].get<bool>()) << k;
    }
    ASSERT_GE(j["surfaces"].size(), 3u);  // lv_endo, rv_endo, epi (and base)
    for (const auto& [name, v] : j["surfaces"].items()) {
      EXPECT_EQ(v[0].get<double>(), levels == 1 ? 4.0 : 16.0) << name;
      EXPECT_LT(v[1].get<double>(), 1e-12) << name;
    }
    EXPECT_TRUE(j["meta_kept"].get<bool>());
    EXPECT_EQ(j["refinement"]["levels"], levels);
    EXPECT_EQ(j["refinement"]["parent_tets"], j["parent_tets"]);
    EXPECT_EQ(j["made_by"], "refine-mesh");
  }
}

TEST(RefineMeshTool, BadInputsExitTwoWithoutOutput) {
  const fs::path dir = test::temp_dir();
  { std::ofstream(dir / "junk.h5") << "not an hdf5 file\n"; }
  auto r = test::run_tool("refine-mesh", q(dir / "junk.h5") + " -o " + q(dir / "out.h5"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find((dir / "junk.h5").string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out.h5"));
  const fs::path in = coarse_sample_model();
  r = test::run_tool("refine-mesh", q(in) + " -o " + q(dir / "out.h5") + " --levels 5");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--levels"), std::string::npos) << r.output;
  r = test::run_tool("refine-mesh", q(in) + " -o " + q(in));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out.h5"));
}

}  // namespace
}  // namespace proheart
