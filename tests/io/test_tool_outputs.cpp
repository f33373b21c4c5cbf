// Tools given a model as X.xdmf recognise X.h5 as that input and refuse to overwrite it (they
// overwrote it and exited 0), and an output folder under a regular file is exit 2 naming the
// path (was exit 1, "filesystem error").

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "io/heart_model_io.h"
#include "mesh_fixtures.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

HeartModel cube_model() {
  HeartModel hm;
  hm.mesh = test::kuhn_grid(Vec3i(2, 2, 2), [](int i, int j, int k) { return Vec3(10.0 * i, 10.0 * j, 10.0 * k); });
  return hm;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(ToolOutputs, AnXdmfInputIsNotOverwrittenThroughItsH5) {
  const fs::path d = test::temp_dir();
  write_heart_model(cube_model(), d / "m.h5");
  const std::string h5 = slurp(d / "m.h5"), xdmf = slurp(d / "m.xdmf");
  const std::string m = (d / "m").string();
  for (const auto& [tool, args] : std::vector<std::pair<std::string, std::string>>{
           {"label-mesh", "'" + m + ".xdmf' -o '" + m + ".h5'"},
           {"map-fibres", "'" + m + ".xdmf' -o '" + m + ".h5'"},
           {"label-mesh", "'" + m + ".h5' -o '" + m + ".xdmf'"},
           // the model d/series.h5 + d/series.xdmf, and make-phantom writes d/series.h5
           {"make-phantom", "--motion-of '" + (d / "series.xdmf").string() + "' --out '" + d.string() +
                                "' --frames 2 --no-surfaces -q"}}) {
    SCOPED_TRACE(tool + " " + args);
    const fs::path series = d / "series.h5";
    if (tool == "make-phantom") {
      fs::copy_file(d / "m.h5", series, fs::copy_options::overwrite_existing);
      fs::copy_file(d / "m.xdmf", d / "series.xdmf", fs::copy_options::overwrite_existing);
    }
    const auto r = test::run_tool(tool, args);
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("output: refusing to overwrite the input"), std::string::npos) << r.output;
    EXPECT_EQ(slurp(d / "m.h5"), h5);
    EXPECT_EQ(slurp(d / "m.xdmf"), xdmf);
    if (tool == "make-phantom") {
      EXPECT_EQ(slurp(series), h5);
      EXPECT_FALSE(fs::exists(d / "labels.nii.gz"));  // refused before anything is written
    }
  }
}

TEST(ToolOutputs, AnOutputFolderUnderAFileIsExit2) {
  const fs::path d = test::temp_dir();
  { std::ofstream(d / "file") << "x"; }
  const std::string bad = (d / "file/out").string();
  const auto r = test::run_tool("make-phantom", "--out '" + bad + "' --modality labels --static --no-surfaces -q");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(bad + ": output: cannot create the folder: " + (d / "file").string() + " is a file, not a folder"),
            std::string::npos)
      << r.output;
  // heart-report and mesh-from-image refuse before their work (mesh-from-image used to find out
  // after meshing).
  const auto hr = test::run_tool("heart-report", "'" + (d / "m.h5").string() + "' '" + (d / "s.h5").string() +
                                                     "' --out '" + bad + "'");
  EXPECT_EQ(hr.status, 2) << hr.output;
  EXPECT_NE(hr.output.find(bad + ": output: cannot create the folder"), std::string::npos) << hr.output;
  const auto ph = test::run_tool("make-phantom", "--out '" + (d / "ph").string() + "' --modality labels --static --spacing 3 3 3 --no-surfaces -q");
  ASSERT_EQ(ph.status, 0) << ph.output;
  const auto mesh = test::run_tool("mesh-from-image", "'" + (d / "ph/labels.nii.gz").string() + "' --labels 1 --out '" + bad + "' -q");
  EXPECT_EQ(mesh.status, 2) << mesh.output;
  EXPECT_NE(mesh.output.find(bad + ": output: cannot create the folder"), std::string::npos) << mesh.output;
}

}  // namespace
}  // namespace proheart
