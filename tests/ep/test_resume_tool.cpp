// Long runs that resume: simulate-heart (Aliev-Panfilov alone) is killed with SIGKILL after its
// first checkpoint and resumed with --resume; the result must equal an uninterrupted run's.
//
// Bit for bit, not within round-off: the checkpoint holds the whole state of the stepper in
// float64 (u, z, the activation and repolarisation maps and counts, the u frames as the run
// keeps them (float32), the probes, the next save time and the step index), the stimulus current
// of a step is a function of its time alone, and the warm-started CG solves start from u, so the
// resumed process repeats exactly the operations, in the same order, that the uninterrupted one
// does after that step. Nothing is summed across the checkpoint in another order.
//
// Also: --resume with a scene that differs from the checkpoint's is exit 2 naming the checkpoint
// file and the scene key, and leaves the checkpoint usable; --resume with no checkpoint is exit 2
// naming the file that is missing (a mistyped folder must not restart a long run from scratch).

#include <gtest/gtest.h>

#include <fstream>

#include "resume_support.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

using test::q;

// 3 s of the coarse heart paced every 400 ms from 10 nodes (besides the Durrer sites at 0 ms):
// 6000 steps, several activations per node, u saved every 10 ms.
constexpr const char* kScene = R"({"ep_model": "aliev-panfilov", "duration_ms": 3000, "outputs": {"save_interval_ms": 10},
  "stimuli": [{"name": "pacing", "nodes": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9], "onset_ms": 100, "period_ms": 400,
               "count": 7, "amplitude": 2}]})";

TEST(ResumeTool, AKilledAlievPanfilovRunResumesToTheUninterruptedResult) {
  const fs::path model = test::resume_heart();
  const fs::path d = test::temp_dir();
  std::ofstream(d / "ap.json") << kScene;
  std::string other = kScene;
  other.replace(other.find("\"duration_ms\": 3000"), 19, "\"duration_ms\": 3000, \"dt_ms\": 0.25");
  std::ofstream(d / "other.json") << other;

  // The truth: a run that is never stopped (and never checkpoints).
  auto r = test::run_tool("simulate-heart", q(model) + " --scene " + q(d / "ap.json") + " --out " + q(d / "whole") + " -q");
  ASSERT_EQ(r.status, 0) << r.output;

  // Killed once its first checkpoint (50 ms of 3000) is in place.
  const fs::path run = d / "run";
  const auto k = test::run_tool_and_kill_when("simulate-heart",
                                              {model.string(), "--scene", (d / "ap.json").string(), "--out", run.string(),
                                               "--checkpoint-interval-ms", "50", "-q"},
                                              run / "checkpoint.h5");
  ASSERT_TRUE(k.killed) << "the run was not killed in time (exit " << k.exit_status << "):\n" << k.log;
  ASSERT_TRUE(fs::exists(run / "checkpoint.h5"));
  EXPECT_FALSE(fs::exists(run / "ep.h5"));

  // Another scene: exit 2 naming the checkpoint and the key; the checkpoint stays.
  r = test::run_tool("simulate-heart", q(model) + " --scene " + q(d / "other.json") + " --out " + q(run) + " --resume");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find((run / "checkpoint.h5").string() + ": inputs.scene.dt_ms"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(run / "ep.h5"));

  // No checkpoint: exit 2 naming it.
  r = test::run_tool("simulate-heart", q(model) + " --scene " + q(d / "ap.json") + " --out " + q(d / "none") + " --resume");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find((d / "none" / "checkpoint.h5").string() + ": no checkpoint to resume from"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(d / "none" / "ep.h5"));

  // The resume goes on from the checkpoint (not from 0) and ends with the uninterrupted outputs.
  r = test::run_tool("simulate-heart", q(model) + " --scene " + q(d / "ap.json") + " --out " + q(run) + " --resume");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("aliev-panfilov: resumed at step "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("resumed at step 0 "), std::string::npos) << r.output;
  const std::string cmp = test::compare_h5(d / "whole" / "ep.h5", run / "ep.h5");
  EXPECT_EQ(cmp.rfind("identical ", 0), 0u) << cmp;
  std::printf("Aliev-Panfilov resume: %s", cmp.c_str());
  EXPECT_GT(std::stoi(cmp.substr(10)), 300);  // 301 u frames, V_mV, times, mesh, static maps
  EXPECT_EQ(test::read_text(d / "whole" / "ep.xdmf"), test::read_text(run / "ep.xdmf"));
  // The run was paced: nodes activated several times (the counts went on across the kill).
  const auto py = test::run_python("import h5py\nf = h5py.File('" + (run / "ep.h5").string() +
                                   "', 'r')\nprint(int(f['static/activation_count'][...].max()))");
  ASSERT_EQ(py.status, 0) << py.output;
  EXPECT_GE(std::stoi(py.output), 3);
  // The checkpoint is gone with the run complete.
  EXPECT_FALSE(fs::exists(run / "checkpoint.h5"));
  EXPECT_FALSE(fs::exists(run / "checkpoint.series"));
}

}  // namespace
}  // namespace proheart
