// Electrophysiology on the meshed biventricular phantom (sample_data's label image through
// mesh-from-image, coarse settings to stay quick): the Aliev-Panfilov beat (simulate-heart's
// defaults: calibrated conductivity, Strang) and the eikonal both activate every node, start at
// the LV sites, reach the septum before the free wall and the base last, as the Durrer-like
// sites on the septal endocardium imply; and the eikonal predicts the AP's total activation.

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

struct MapStats {
  double activated = 0, earliest = 0, septal = 0, lateral = 0, base = 0, all = 0, total = 0;
};

// Mean activation (ms) of the tets of the septal AHA segments (2, 3, 8, 9, 14) and of the lateral
// free-wall ones (5, 6, 11, 12, 16), of the base surface's nodes and of all nodes.
MapStats stats(const fs::path& model, const fs::path& run) {
  const auto r = test::run_python("import h5py, numpy as np\nm = h5py.File('" + model.string() +
                                  "')\na = h5py.File('" + (run / "ep.h5").string() + "')['static/activation_time_ms'][...]\n" +
                                  R"(
T = m['mesh/tets'][...]
aha = m['cells/aha'][...]
ta = a[T].mean(axis=1)
base = np.unique(m['surfaces/base'][...])
print((a >= 0).mean(), a.min(), ta[np.isin(aha, [2, 3, 8, 9, 14])].mean(), ta[np.isin(aha, [5, 6, 11, 12, 16])].mean(),
      a[base].mean(), a.mean(), a.max() - a.min())
)");
  EXPECT_EQ(r.status, 0) << r.output;
  MapStats s;
  std::istringstream is(r.output);
  is >> s.activated >> s.earliest >> s.septal >> s.lateral >> s.base >> s.all >> s.total;
  return s;
}

TEST(EpPhantomHeart, SeptumEarlyBaseLate) {
  const fs::path d = test::temp_dir();
  const std::string q = "'" + d.string() + "'";
  auto r = test::run_tool("mesh-from-image", "'" + std::string(PROHEART_SOURCE_DIR) +
                                                 "/sample_data/static/labels.nii.gz' --labels 1 --cell-size 5 "
                                                 "--facet-size 5 --decimate-faces 3000 -q --out " + q + "/mesh");
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path model = d / "mesh" / "heart.h5";
  std::ofstream(d / "ap.json") << R"({"outputs": {"save_interval_ms": 0}})";
  std::ofstream(d / "eik.json") << R"({"ep_model": "eikonal"})";
  double total[2] = {0, 0};
  int k = 0;
  for (const std::string name : {"ap", "eik"}) {
    r = test::run_tool("simulate-heart", "'" + model.string() + "' --scene " + q + "/" + name + ".json --out " + q + "/" + name);
    ASSERT_EQ(r.status, 0) << r.output;
    const MapStats s = stats(model, d / name);
    std::printf("  %s: %.0f%% activated from %.1f ms, septal %.1f ms, lateral %.1f ms, base %.1f ms, all %.1f ms; total "
                "activation %.1f ms\n",
                name.c_str(), 100 * s.activated, s.earliest, s.septal, s.lateral, s.base, s.all, s.total);
    EXPECT_EQ(s.activated, 1.0);
    EXPECT_LT(s.earliest, 2.0);             // the LV sites fire at 0 ms (AP: after the upstroke)
    EXPECT_LT(s.septal, s.lateral - 20.0);  // septum before the free wall
    EXPECT_GT(s.base, s.all + 10.0);        // base late
    total[k++] = s.total;
  }
  // The eikonal, with the velocities the AP conductivity was calibrated for, predicts the AP's
  // total activation time (a site too small to drive its neighbours would delay the AP front).
  EXPECT_NEAR(total[0], total[1], 0.15 * total[1]);
}

}  // namespace
}  // namespace proheart
