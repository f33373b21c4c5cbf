// Long runs that resume: segment-sequence (the pro-active model on a 6-frame phantom cine) is
// killed with SIGKILL after its first checkpoint (the end of frame 1) and resumed with --resume;
// the series, the per-frame volumes and the surfaces must equal an uninterrupted run's.
//
// Bit for bit, not within round-off: the checkpoint holds the integrator's history (float64),
// sigma_c, the image forces' state (their search count, which shrinks the search range, the
// time of the last search and the targets it found) and the frames made so far; the images'
// preparation (smoothing, gradients, the region intensities of frame 0) and the eikonal timing
// of the contraction are recomputed from the same inputs by the same code. Only the wall times
// of volumes.csv and summary.json differ, as between any two runs.

#include <gtest/gtest.h>

#include "resume_support.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

using test::q;

// volumes.csv without its last column (wall_ms).
std::string without_wall_times(const std::string& csv) {
  std::istringstream in(csv);
  std::string out, line;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

TEST(ResumeSequence, AKilledSegmentationResumesToTheUninterruptedResult) {
  const test::ResumeSequenceCase c = test::resume_sequence_case();
  const fs::path d = test::temp_dir();
  const std::string in = q(c.model) + " " + q(c.sequence);
  auto r = test::run_tool("segment-sequence", in + " -o " + q(d / "whole") + " -q");
  ASSERT_EQ(r.status, 0) << r.output;

  const fs::path run = d / "run";
  const auto k = test::run_tool_and_kill_when(
      "segment-sequence", {c.model.string(), c.sequence.string(), "-o", run.string(), "--checkpoint-interval-ms", "100", "-q"},
      run / "checkpoint.h5");
  ASSERT_TRUE(k.killed) << "the run was not killed in time (exit " << k.exit_status << "):\n" << k.log;
  EXPECT_FALSE(fs::exists(run / "series.h5"));

  // Other parameters (the model kind): exit 2 naming the checkpoint and the input.
  r = test::run_tool("segment-sequence", in + " -o " + q(run) + " --resume --model passive");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find((run / "checkpoint.h5").string() + ": inputs.model"), std::string::npos) << r.output;
  // No checkpoint: exit 2 naming it, nothing written.
  r = test::run_tool("segment-sequence", in + " -o " + q(d / "none") + " --resume");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find((d / "none" / "checkpoint.h5").string() + ": no checkpoint to resume from"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(d / "none" / "series.h5"));

  r = test::run_tool("segment-sequence", in + " -o " + q(run) + " --resume");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("segmentation: resumed after frame "), std::string::npos) << r.output;
  const std::string cmp = test::compare_h5(d / "whole" / "series.h5", run / "series.h5");
  EXPECT_EQ(cmp.rfind("identical ", 0), 0u) << cmp;
  std::printf("segmentation resume: %s", cmp.c_str());
  EXPECT_EQ(without_wall_times(test::read_text(d / "whole" / "volumes.csv")),
            without_wall_times(test::read_text(run / "volumes.csv")));
  for (const char* s : {"frame_001_lv_endo.vtp", "frame_005_epi.vtp", "frame_003_rv_endo.vtp"})
    EXPECT_EQ(test::read_text(d / "whole" / "surfaces" / s), test::read_text(run / "surfaces" / s)) << s;
  EXPECT_FALSE(fs::exists(run / "checkpoint.h5"));
}

}  // namespace
}  // namespace proheart
