// A heartbeat's series kept in parts across a kill (io/run_checkpoint.h SeriesParts): a resume
// keeps the parts its checkpoint counts and drops a part committed after it (a kill between
// the part's rename and the checkpoint's), the part a killed writer left unfinished is not a
// part, the final series made from the parts holds exactly the steps appended, and parts that
// do not add up to the checkpoint's count are an InputError naming the folder.

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <fstream>

#include "core/error.h"
#include "io/run_checkpoint.h"
#include "tetmesh/structured.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

TimeStep step_at(const TetMesh& m, int k) {
  TimeStep s;
  s.time_ms = 10.0 * k;
  s.displacement = Points::Constant(m.point_count(), 3, 0.1 * k + 1e-17 * k);
  s.cell_fields["sigma_c_kPa"] = Eigen::VectorXd::LinSpaced(m.tet_count(), 0, k);
  return s;
}

TEST(SeriesParts, AResumeKeepsTheCountedPartsDropsLaterOnesAndContinues) {
  const TetMesh m = structured_box(Vec3::Zero(), Vec3::Constant(2), 1);
  const fs::path d = test::temp_dir();
  {
    SeriesParts parts(d / "parts", m);
    for (int k = 0; k < 3; ++k) parts.append(step_at(m, k));
    EXPECT_EQ(parts.commit(), 3u);  // checkpoint 1 counts 3 steps
    for (int k = 3; k < 5; ++k) parts.append(step_at(m, k));
    EXPECT_EQ(parts.commit(), 5u);  // killed before checkpoint 2 was written
    parts.append(step_at(m, 5));    // and a part in the making, never closed
  }
  // What a SIGKILLed writer leaves: its temporary (a process that is gone).
  const pid_t gone = ::fork();
  if (gone == 0) ::_exit(0);
  int st = 0;
  ::waitpid(gone, &st, 0);
  const fs::path stale = d / "parts" / (".part_000000005.tmp" + std::to_string(gone) + "-9.h5");
  std::ofstream(stale) << "half a file";
  // The resume from checkpoint 1: steps 3.. are made again (here with other values, to see
  // which ones the series ends with).
  SeriesParts parts(d / "parts", m);
  const auto gap = test::input_error([&] { parts.keep(4); }, "4 steps");
  EXPECT_EQ(gap.file(), (d / "parts").string());
  parts.keep(3);
  EXPECT_FALSE(fs::exists(d / "parts" / "part_000000003.h5"));
  EXPECT_FALSE(fs::exists(stale));
  for (int k = 3; k < 7; ++k) {
    TimeStep s = step_at(m, k);
    s.displacement *= 2;
    parts.append(s);
  }
  TimeSeriesWriter w(d / "beat.h5", m);
  parts.copy_into(w);
  w.close();
  const TimeSeries ts = read_time_series(d / "beat.h5");
  ASSERT_EQ(ts.times_ms.size(), 7u);
  for (int k = 0; k < 7; ++k) {
    const TimeStep want = step_at(m, k);
    EXPECT_EQ(ts.times_ms[static_cast<std::size_t>(k)], want.time_ms);
    EXPECT_EQ(ts.displacement[static_cast<std::size_t>(k)], (k < 3 ? 1.0 : 2.0) * want.displacement) << k;
    EXPECT_EQ(ts.cell_fields.at("sigma_c_kPa")[static_cast<std::size_t>(k)], want.cell_fields.at("sigma_c_kPa")) << k;
  }
  for (const auto& e : fs::directory_iterator(d / "parts"))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  parts.remove();
  EXPECT_FALSE(fs::exists(d / "parts"));
  // A checkpoint that counts steps while the parts are gone.
  SeriesParts none(d / "parts", m);
  EXPECT_EQ(test::input_error([&] { none.keep(2); }, "no parts").file(), (d / "parts").string());
}

}  // namespace
}  // namespace proheart
