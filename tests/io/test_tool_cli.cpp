// What every tool answers the same way (tools/tool_main.h): --version, and error messages
// prefixed by the tool's name rather than the path it was run by. The tools are the sources in
// tools/*.cpp, so a new tool is covered without an edit here.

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
  EXPECT_EQ(r.output.rfind("simulate-heart: error: ", 0), 0u) << r.output;  // not ".../bin/simulate-heart: "
}

}  // namespace
}  // namespace proheart
