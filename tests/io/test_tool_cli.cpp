// The one command-line convention (tools/cli.h): --version, -o/--out, parse errors as exit 2,
// error messages prefixed by the tool's name rather than the path it was run by, and every
// output recording how it was made, read back by independent readers (nibabel, h5py). The tools are the sources in tools/*.cpp, so a new tool is covered without an edit.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> tool_names() {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(fs::path(PROHEART_SOURCE_DIR) / "tools"))
    if (e.path().extension() == ".cpp") names.push_back(e.path().stem().string());
  return names;
}

TEST(ToolCli, EveryToolAnswersVersion) {
  const auto names = tool_names();
  ASSERT_GE(names.size(), 10u);
  for (const std::string& t : names) {
    const auto r = test::run_tool(t, "--version");
    EXPECT_EQ(r.status, 0) << t << ": " << r.output;
    EXPECT_NE(r.output.find(t + " (proheart " + PROHEART_VERSION + ")"), std::string::npos) << t << ": " << r.output;
  }
}

TEST(ToolCli, ErrorsArePrefixedByTheToolsName) {
  const fs::path d = test::temp_dir();
  std::ofstream(d / "bad.json") << "{ not json";
  std::ofstream(d / "model.h5") << "not hdf5";
  const auto r = test::run_tool("simulate-heart", "'" + (d / "model.h5").string() + "' --scene '" +
                                                      (d / "bad.json").string() + "' --out '" + (d / "out").string() + "'");
  EXPECT_EQ(r.status, 2) << r.output;
  // The error line (after the info line that echoes the options) starts with the tool's name,
  // not ".../bin/simulate-heart: ".
  EXPECT_NE(r.output.find("\nsimulate-heart: error: "), std::string::npos) << r.output;
}

TEST(ToolCli, EveryToolTakesItsOutputAsDashOAndRefusesUnknownOptionsWithExit2) {
  for (const std::string& t : tool_names()) {
    const auto help = test::run_tool(t, "--help");
    EXPECT_EQ(help.status, 0) << t;
    EXPECT_NE(help.output.find("-o,--out"), std::string::npos) << t << ": " << help.output;
    const auto bad = test::run_tool(t, "--no-such-option 3");
    EXPECT_EQ(bad.status, 2) << t << ": " << bad.output;
    EXPECT_EQ(bad.output.rfind(t + ": error: ", 0), 0u) << t << ": " << bad.output;
  }
}

// Each kind of output says how it was made: the tool, the command and the effective options
// (defaults included), read back by nibabel (a NIfTI comment extension), h5py (the model's
// metadata) and as text (the XML comment of the VTP, the '#' line of the OBJ).
TEST(ToolCli, OutputsRecordHowTheyWereMade) {
  const fs::path d = test::temp_dir();
  const std::string sample = std::string(PROHEART_SOURCE_DIR) + "/sample_data/static/labels.nii.gz";
  auto r = test::run_tool("image-threshold", "'" + sample + "' -o '" + (d / "myo.nii.gz").string() + "' --range 1 1 -q");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("surface-from-mask", "'" + (d / "myo.nii.gz").string() + "' -o '" + (d / "myo.vtp").string() +
                                              "' --decimate-faces 2000 -q");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("surface-from-mask", "'" + (d / "myo.nii.gz").string() + "' -o '" + (d / "myo.obj").string() +
                                              "' --decimate-faces 2000 -q");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("mesh-from-image", "'" + sample + "' --labels 1 --no-anatomy --decimate-faces 2000 --cell-size 6 "
                                        "--facet-size 6 --facet-distance 1 -o '" + (d / "m").string() + "' -q");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto py = test::run_python(R"(
import json, re, h5py, nibabel
d = ')" + d.string() + R"('
img = nibabel.load(d + '/myo.nii.gz')
ext = [e for e in img.header.extensions if e.get_code() == 6]
nii = json.loads(ext[0].get_content().rstrip(b'\0').decode())
head = open(d + '/myo.vtp', 'rb').read(4096).decode('latin-1')  # appended raw data is not XML text
vtp = json.loads(re.search(r'<!-- (.*?) -->', head).group(1))
obj = json.loads([l for l in open(d + '/myo.obj') if l.startswith('# {')][0][2:])
with h5py.File(d + '/m/heart.h5', 'r') as f:
    meta = json.loads(f.attrs['metadata'])
q = json.load(open(d + '/m/heart_quality.json'))
mfi = meta['made_by']
print(nii['tool'], nii['options']['range'], nii['options']['keep_largest'], nii['options']['connectivity'],
      nii['inputs']['input'] == ')" + sample + R"(', nii['output'].endswith('myo.nii.gz'))
print(vtp['tool'], vtp['options']['decimate_faces'], '--decimate-faces' in vtp['command'], obj['options']['smooth'])
print(mfi['tool'], mfi['options']['labels'], mfi['options']['cell_size'], mfi['options']['facet_angle'],
      mfi['options']['anatomy'], q['made_by'] == mfi)
)");
  ASSERT_EQ(py.status, 0) << py.output;
  EXPECT_NE(py.output.find("image-threshold [1.0, 1.0] True 6 True True"), std::string::npos) << py.output;
  EXPECT_NE(py.output.find("surface-from-mask 2000 True 0"), std::string::npos) << py.output;
  EXPECT_NE(py.output.find("mesh-from-image [1] 6.0 25.0 False True"), std::string::npos) << py.output;
}

}  // namespace
}  // namespace proheart
