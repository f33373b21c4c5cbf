// label-mesh and map-fibres on a model meshed from the phantom's ED labels: the model read back
// by h5py (independent reader) has the four surfaces, every AHA segment, and unit fibres; bad
// input exits 2 and leaves nothing.

#include <gtest/gtest.h>

#include <filesystem>

#include "test_support.h"

namespace proheart {

TEST(AnatomyTools, LabelMeshThenMapFibresOnThePhantom) {
  const auto dir = test::temp_dir();
  const std::string d = dir.string();
  auto r = test::run_tool("make-phantom", "--out " + d + "/ed --modality labels --static --spacing 1.5 1.5 1.5 --no-surfaces -q");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("mesh-from-image", d + "/ed/labels.nii.gz --labels 1 --no-anatomy --out " + d + "/m -q");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("map-fibres", d + "/m/heart.h5 " + d + "/m/nofibres.h5");
  EXPECT_EQ(r.status, 2) << r.output;  // no lv_endo/epi yet
  EXPECT_NE(r.output.find("/surfaces"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "m" / "nofibres.h5"));
  r = test::run_tool("label-mesh", d + "/m/heart.h5 " + d + "/m/heart.h5");
  EXPECT_EQ(r.status, 2) << r.output;  // refuses to overwrite its input

  r = test::run_tool("label-mesh", d + "/m/heart.h5 " + d + "/m/labelled.h5 --labels " + d + "/ed/labels.nii.gz -q");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("map-fibres", d + "/m/labelled.h5 " + d + "/m/fibres.h5 -q");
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

}  // namespace proheart
