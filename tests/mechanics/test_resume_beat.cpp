// Long runs that resume: a heartbeat (simulate-heart, eikonal activation + active mechanics +
// the cardiac cycle, on a coarse phantom heart of 8,944 tets) is killed with SIGKILL a little
// after its first checkpoint and resumed with --resume. The series written before the kill is
// kept (its parts in OUT/checkpoint.series), any step made after the checkpoint is dropped, and
// the resumed run ends with the outputs of an uninterrupted run.
//
// Bit for bit, not within round-off: the checkpoint holds the integrator's whole history in
// float64 (Houbolt's U_n, U_{n-1}, U_{n-2}, V, A, the Newmark start steps left), sigma_c, each
// ventricle's phase, pressure, Windkessel pressure and held volume, the record so far and the
// save clock; the cavity volumes, their gradients and loads are measured again from U with the
// same code, the effective matrix is factored again from the same matrix (CHOLMOD is
// deterministic for a given matrix and thread count), and each step then repeats exactly the
// uninterrupted run's operations in the same order.

#include <gtest/gtest.h>

#include <fstream>
#include <regex>

#include "resume_support.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

using test::q;

TEST(ResumeBeat, AKilledHeartbeatResumesToTheUninterruptedSeriesAndCycle) {
  const fs::path model = test::resume_heart();
  const fs::path d = test::temp_dir();
  // dt 1 ms: at the default 2 ms this 3 mm heart (an RV free wall one tet thick) is at the edge
  // of the step's accuracy, and whether a beat inverts tets there turns on a few boundary
  // triangles' tags (README, "Mechanics"); at 1 ms its EF is the same on either tagging.
  std::ofstream(d / "beat.json")
      << R"({"ep_model": "eikonal", "mechanics": {"model": "active", "dt_ms": 1}, "outputs": {"save_interval_ms": 10}})";

  auto r = test::run_tool("simulate-heart", q(model) + " --scene " + q(d / "beat.json") + " --out " + q(d / "whole") + " -q");
  ASSERT_EQ(r.status, 0) << r.output;

  // Checkpoints every 100 ms of the 800 ms beat; killed 0.3 s after the first one appeared
  // (some steps past it, into the series part that the checkpoint does not count).
  const fs::path run = d / "run";
  const auto k = test::run_tool_and_kill_when("simulate-heart",
                                              {model.string(), "--scene", (d / "beat.json").string(), "--out", run.string(),
                                               "--checkpoint-interval-ms", "100", "-q"},
                                              run / "checkpoint.h5", 120, 0.3);
  ASSERT_TRUE(k.killed) << "the run was not killed in time (exit " << k.exit_status << "):\n" << k.log;
  EXPECT_FALSE(fs::exists(run / "beat.h5"));
  EXPECT_FALSE(fs::exists(run / "cycle.csv"));
  ASSERT_TRUE(fs::exists(run / "checkpoint.series" / "part_000000000.h5"));  // the frames before the checkpoint

  r = test::run_tool("simulate-heart", q(model) + " --scene " + q(d / "beat.json") + " --out " + q(run) + " --resume");
  ASSERT_EQ(r.status, 0) << r.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, std::regex("\\((t = [0-9.]+ ms), ([0-9]+) series steps kept\\)"))) << r.output;
  EXPECT_GE(std::stoi(m[2]), 11) << r.output;  // frames 0..100 ms at least: kept, not made again
  EXPECT_NE(r.output.find("mechanics: resumed the beat at step "), std::string::npos) << r.output;
  // The killed run's temporaries (its unfinished series part, its beat.h5 in the making) are gone.
  for (const auto& dir : {run, run / "checkpoint.series"}) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
      EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }

  const std::string cmp = test::compare_h5(d / "whole" / "beat.h5", run / "beat.h5");
  EXPECT_EQ(cmp.rfind("identical ", 0), 0u) << cmp;
  std::printf("heartbeat resume (%s): %s", m[1].str().c_str(), cmp.c_str());
  EXPECT_GT(std::stoi(cmp.substr(10)), 160);  // 81 frames of displacement and sigma_c, times, mesh, maps
  EXPECT_EQ(test::read_text(d / "whole" / "cycle.csv"), test::read_text(run / "cycle.csv"));
  EXPECT_EQ(test::read_text(d / "whole" / "beat.xdmf"), test::read_text(run / "beat.xdmf"));
  // The summary's results too (its wall times differ, as between any two runs, and its made_by
  // records each run's own command line).
  const auto py = test::run_python("import json\na = json.load(open('" + (d / "whole" / "summary.json").string() +
                                   "'))\nb = json.load(open('" + (run / "summary.json").string() + "'))\n" + R"(
for s in (a, b):
    s.pop('wall_ms', None); s['mechanics'].pop('wall_ms', None); s.pop('made_by', None)
    s.pop('output_set', None)  # the files' hashes: their metadata hold each run's command line
print('same' if a == b else 'differ')
)");
  EXPECT_EQ(py.output, "same\n");
  EXPECT_FALSE(fs::exists(run / "checkpoint.h5"));
  EXPECT_FALSE(fs::exists(run / "checkpoint.series"));
}

}  // namespace
}  // namespace proheart
