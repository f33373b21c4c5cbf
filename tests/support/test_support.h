#pragma once
// Helpers shared by the tests: a fresh temporary folder per test, the source tree, the tools,
// and the independent Python readers (Debian's /usr/bin/python3 with nibabel, vtk, meshio, h5py).

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace proheart::test {

/// The InputError that f() throws (fails the test if none): callers check its file and field.
template <class F>
InputError input_error(F&& f, const std::string& what) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError for " << what;
  return InputError("", "", "none");
}

/// A path quoted for the shell.
inline std::string q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

/// A JSON file parsed.
inline nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream f(p);
  return nlohmann::json::parse(f);
}

inline std::filesystem::path source_dir() { return PROHEART_SOURCE_DIR; }
inline std::filesystem::path tools_dir() { return PROHEART_TOOLS_DIR; }

/// A new empty folder for the running test, under the build tree.
inline std::filesystem::path temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::filesystem::path d = std::filesystem::path(PROHEART_BINARY_DIR) / "test-output" /
                            (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

struct CommandResult {
  int status = -1;     ///< exit status
  std::string output;  ///< stdout and stderr together
};

/// Runs a shell command, capturing its output and exit status.
inline CommandResult run(const std::string& command) {
  CommandResult r;
  const auto out = std::filesystem::path(PROHEART_BINARY_DIR) / "test-output" /
                   ("cmd-" + std::to_string(::getpid()) + ".log");
  std::filesystem::create_directories(out.parent_path());
  const int raw = std::system((command + " > '" + out.string() + "' 2>&1").c_str());
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  std::ifstream f(out);
  std::stringstream ss;
  ss << f.rdbuf();
  r.output = ss.str();
  std::filesystem::remove(out);
  return r;
}

/// Runs a proheart tool from the build tree: run_tool("image-threshold", "in.nii out.nii ...").
inline CommandResult run_tool(const std::string& tool, const std::string& args) {
  return run(std::string("'") + (tools_dir() / tool).string() + "' " + args);
}

/// The phantom's static ED label image at `spacing` ("1.5 1.5 1.5", mm) in DIR/ed/labels.nii.gz,
/// meshed by mesh-from-image with `mesh_args` into DIR/`out`: the result of the first command
/// that fails, else the mesher's.
inline CommandResult mesh_phantom_ed(const std::filesystem::path& dir, const std::string& spacing,
                                     const std::string& mesh_args, const std::string& out = "m") {
  const std::string d = dir.string();
  CommandResult r = run_tool("make-phantom", "--out '" + d + "/ed' --modality labels --static --spacing " + spacing +
                                                 " --no-surfaces -q");
  if (r.status != 0) return r;
  return run_tool("mesh-from-image", "'" + d + "/ed/labels.nii.gz' --labels 1 " + mesh_args + " --out '" + d + "/" + out + "' -q");
}

/// A case folder made once per build tree and shared by the test processes (ctest runs each test
/// in its own process, in parallel): `make` fills a folder of this process, which is then renamed
/// into place in one step; a process that loses the race uses the winner's and removes its own.
/// The name carries the modification times of `tools`, so a rebuilt tool makes a new case.
inline std::filesystem::path shared_case(const std::string& name, const std::vector<std::string>& tools,
                                         const std::function<void(const std::filesystem::path&)>& make) {
  namespace fs = std::filesystem;
  std::string stamp;
  for (const auto& t : tools) stamp += std::string("-") + std::to_string(fs::last_write_time(tools_dir() / t).time_since_epoch().count());
  const fs::path root = fs::path(PROHEART_BINARY_DIR) / "test-output";
  const fs::path final_dir = root / (name + stamp);
  if (!fs::exists(final_dir / "done")) {
    const fs::path mine = root / (name + "-making-" + std::to_string(::getpid()));
    fs::remove_all(mine);
    fs::create_directories(mine);
    make(mine);
    std::ofstream(mine / "done") << "ok\n";
    std::error_code ec;
    fs::rename(mine, final_dir, ec);  // fails if another process was first: use its case
    if (ec) fs::remove_all(mine);
  }
  return final_dir;
}

/// Runs python code with Debian's interpreter (which has the independent readers).
inline CommandResult run_python(const std::string& code) {
  const auto script = std::filesystem::path(PROHEART_BINARY_DIR) / "test-output" /
                      ("py-" + std::to_string(::getpid()) + ".py");
  std::filesystem::create_directories(script.parent_path());
  { std::ofstream(script) << code; }
  auto r = run("/usr/bin/python3 '" + script.string() + "'");
  std::filesystem::remove(script);
  return r;
}

}  // namespace proheart::test
