// Issue 13, "Found: outputs": a tool killed while renaming its outputs into place left the new
// heart.h5 beside the old heart.xdmf, .vtu and quality JSON — a set that looked complete. The
// tools now write their outputs as one set (core/output_set.h); killed in the commit (the test
// hook PROHEART_OUTPUT_SET_KILL_AT) or just before it, the folder is the old complete set, or a
// mix that check_output_set and the readers call incomplete until the next run in the folder
// finishes the commit — then the new complete set. Never a mix that says it is complete.

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <regex>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/output_set.h"
#include "io/heart_model_io.h"
#include "io/time_series.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
using test::q;

/// The tet count the XDMF describes (Dimensions="M 4" of its Topology).
long xdmf_tets(const fs::path& x) {
  std::smatch m;
  const std::string s = slurp(x);
  return std::regex_search(s, m, std::regex("Dimensions=\"(\\d+) 4\"")) ? std::stol(m[1]) : -1;
}

/// Every file of the mesh-from-image set describes the same mesh: the model, its XDMF, the VTU
/// and the quality JSON (point count).
void expect_one_mesh(const fs::path& d, long tets, long points) {
  const HeartModel m = read_heart_model(d / "heart.h5");
  EXPECT_EQ(m.mesh.tet_count(), tets);
  EXPECT_EQ(m.mesh.point_count(), points);
  EXPECT_EQ(xdmf_tets(d / "heart.xdmf"), tets);
  EXPECT_NE(slurp(d / "heart.vtu").find("NumberOfCells=\"" + std::to_string(tets) + "\""), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(slurp(d / "heart_quality.json"))["points"], points);
}

int staging_folders(const fs::path& d) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(d)) n += output_staging_pid(e.path().filename().string()) > 0;
  return n;
}

const char* kFine = "--cell-size 9 --facet-size 8 --facet-distance 1.5 --decimate-faces 2000 --no-anatomy";
const char* kCoarse = "--cell-size 12 --facet-size 10 --facet-distance 2 --decimate-faces 1000 --no-anatomy --no-perturb --no-exude";

TEST(OutputSetTool, MeshFromImageKilledDuringItsCommitIsNeverAMixThatLooksComplete) {
  const fs::path d = test::temp_dir();
  auto r = test::mesh_phantom_ed(d, "3 3 3", kFine);
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path m = d / "m", labels = d / "ed/labels.nii.gz";
  ASSERT_EQ(check_output_set(m).state, OutputSetState::complete);
  const HeartModel a = read_heart_model(m / "heart.h5");
  expect_one_mesh(m, a.mesh.tet_count(), a.mesh.point_count());

  // The issue's case: a rerun with other options killed between two renames of its commit
  // (the model renamed, the XDMF not yet).
  const std::string coarse = q(labels) + " --labels 1 " + kCoarse + " -o " + q(m) + " -q";
  r = test::run("PROHEART_OUTPUT_SET_KILL_AT=1 '" + (test::tools_dir() / "mesh-from-image").string() + "' " + coarse);
  ASSERT_NE(r.status, 0) << "not killed: " << r.output;
  const HeartModel b_h5 = read_heart_model(m / "heart.h5");
  ASSERT_NE(b_h5.mesh.tet_count(), a.mesh.tet_count()) << "the options must give another mesh";
  EXPECT_EQ(xdmf_tets(m / "heart.xdmf"), a.mesh.tet_count());  // the mix is on disk...
  EXPECT_FALSE(fs::exists(m / "heart_quality.json"));             // ...and no marker vouches for it
  const OutputSetCheck c = check_output_set(m);
  EXPECT_EQ(c.state, OutputSetState::incomplete);
  ASSERT_FALSE(c.problems.empty());
  EXPECT_NE(c.problems.back().find("a commit interrupted"), std::string::npos) << c.problems.back();
  const auto why = output_set_problems(m / "heart.h5");  // what the model reader warns
  ASSERT_EQ(why.size(), 1u);
  EXPECT_NE(why[0].find("names heart.h5"), std::string::npos) << why[0];

  // The next run in the folder (any tool: create_output_folder) finishes the commit.
  EXPECT_EQ(remove_stale_temporaries(m), 1);
  EXPECT_EQ(staging_folders(m), 0);
  EXPECT_EQ(check_output_set(m).state, OutputSetState::complete);
  expect_one_mesh(m, b_h5.mesh.tet_count(), b_h5.mesh.point_count());

  // Killed just before the commit (every output written into the staging folder): the previous
  // complete set stays, and the next run removes the staging folder.
  const std::string fine = q(labels) + " --labels 1 " + kFine + " -o " + q(m) + " -q";
  r = test::run("PROHEART_OUTPUT_SET_KILL_AT=staged '" + (test::tools_dir() / "mesh-from-image").string() + "' " + fine);
  ASSERT_NE(r.status, 0) << "not killed: " << r.output;
  EXPECT_EQ(staging_folders(m), 1);
  EXPECT_EQ(check_output_set(m).state, OutputSetState::complete);
  expect_one_mesh(m, b_h5.mesh.tet_count(), b_h5.mesh.point_count());
  EXPECT_EQ(remove_stale_temporaries(m), 1);
  EXPECT_EQ(staging_folders(m), 0);
  EXPECT_EQ(check_output_set(m).state, OutputSetState::complete);
}

TEST(OutputSetTool, SimulateHeartKilledDuringItsCommitIsFinishedByTheNextRun) {
  const fs::path d = test::temp_dir();
  auto r = test::mesh_phantom_ed(d, "3 3 3", "--cell-size 9 --facet-size 8 --facet-distance 1.5 --decimate-faces 2000");
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path model = d / "m/heart.h5", out = d / "sim";
  const std::string sim = "'" + (test::tools_dir() / "simulate-heart").string() + "' " + q(model) + " --scene ";
  auto scene = [&](const std::string& name, double cv) {
    std::ofstream(d / name) << R"({"ep_model": "eikonal", "cv_mm_per_ms": )" << cv << "}";
    return q(d / name);
  };
  r = test::run(sim + scene("fast.json", 0.8) + " --out " + q(out) + " -q");
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_EQ(check_output_set(out).state, OutputSetState::complete);
  const double t_fast = nlohmann::json::parse(slurp(out / "summary.json"))["total_activation_time_ms"];

  // Killed after ep.h5 was renamed: the new ep.h5, no summary.json (never the old one beside it).
  r = test::run("PROHEART_OUTPUT_SET_KILL_AT=1 " + sim + scene("slow.json", 0.4) + " --out " + q(out) + " -q");
  ASSERT_NE(r.status, 0) << r.output;
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  EXPECT_EQ(check_output_set(out).state, OutputSetState::incomplete);
  EXPECT_FALSE(output_set_problems(out / "ep.h5").empty());
  // heart-report-like readers still read it (whole, just not vouched for), with the warning.
  EXPECT_NO_THROW(TimeSeriesReader{out / "ep.h5"});

  // The next run in the folder finishes that commit, then commits its own set.
  r = test::run(sim + scene("slow.json", 0.4) + " --out " + q(out) + " -q");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(staging_folders(out), 0);
  const OutputSetCheck c = check_output_set(out);
  EXPECT_EQ(c.state, OutputSetState::complete) << (c.problems.empty() ? "" : c.problems[0]);
  const nlohmann::json s = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_GT(s["total_activation_time_ms"].get<double>(), 1.5 * t_fast);  // the slow scene's summary
  std::vector<std::string> listed;
  for (const auto& f : s["output_set"]["files"]) listed.push_back(f["name"]);
  EXPECT_EQ(listed, (std::vector<std::string>{"ep.h5", "ep.xdmf"}));
}

}  // namespace
}  // namespace proheart
