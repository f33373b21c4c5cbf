// OutputSet (core/output_set.h): a run's outputs appear as a set — staged, journaled, renamed
// into place with the marker (listing every file with its size and XXH64) last; an exception
// leaves the previous set untouched; a killed commit is finished by the next run in the folder;
// a killed run's staging folder is removed.

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/output_set.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

void put(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}
std::string get(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
nlohmann::json get_json(const fs::path& p) { return nlohmann::json::parse(get(p)); }
std::vector<fs::path> stagings(const fs::path& d) {
  std::vector<fs::path> v;
  for (const auto& e : fs::directory_iterator(d))
    if (output_staging_pid(e.path().filename().string()) > 0) v.push_back(e.path());
  return v;
}

/// One run of a tool "t" writing a.txt, sub/b.txt and summary.json {"run": run} as a set.
void write_set(const fs::path& d, const std::string& run, bool with_c = false) {
  OutputSet set(d, "summary.json");
  put(set.staged("a.txt"), "a of " + run);
  put(set.staged("sub/b.txt"), "b of run " + run);
  if (with_c) put(set.staged("c.txt"), "c");
  put(set.staged("summary.json"), nlohmann::json{{"run", run}, {"made_by", {{"tool", "t"}}}}.dump());
  EXPECT_FALSE(fs::exists(d / "a.txt") && get(d / "a.txt") == "a of " + run) << "renamed before the commit";
  set.commit();
  EXPECT_TRUE(set.committed());
  ASSERT_EQ(set.files().size(), with_c ? 3u : 2u);
  EXPECT_EQ(set.files()[0].name, "a.txt");
}

TEST(OutputSet, Xxh64IsTheReferenceHash) {
  // The reference values (libxxhash 0.8.1, XXH64 seed 0): empty, short, one stripe plus every
  // tail length (8, 4, 1 bytes), many stripes.
  EXPECT_EQ(xxh64("", 0), 0xef46db3751d8e999ULL);
  EXPECT_EQ(xxh64("abc", 3), 0x44bc2cf5ad770999ULL);
  const std::string nobody = "Nobody inspects the spammish repetition";
  EXPECT_EQ(xxh64(nobody.data(), nobody.size()), 0xfbcea83c8a378bf1ULL);
  std::string b45, b771;
  for (int i = 0; i < 45; ++i) b45 += static_cast<char>(i);
  for (int r = 0; r < 3; ++r)
    for (int i = 0; i < 256; ++i) b771 += static_cast<char>(i);
  b771 += "xyz";
  EXPECT_EQ(xxh64(b45.data(), b45.size()), 0x10fdd84d6409abdfULL);
  EXPECT_EQ(xxh64(b771.data(), b771.size()), 0xe921a1b45bd779f8ULL);
  // The file hash streams in chunks: the same value as one call, as xxhsum -H64 prints it.
  const fs::path d = test::temp_dir();
  std::string big(3 * (1 << 20) + 13, '\0');
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>((i * 2654435761u) >> 13);
  put(d / "big.bin", big);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(xxh64(big.data(), big.size())));
  EXPECT_EQ(xxh64_file(d / "big.bin"), hex);
  put(d / "abc.txt", "abc");
  EXPECT_EQ(xxh64_file(d / "abc.txt"), "44bc2cf5ad770999");
}

TEST(OutputSet, CommitRenamesTheSetAndWritesTheMarkerLast) {
  const fs::path d = test::temp_dir() / "out";
  EXPECT_EQ(check_output_set(test::temp_dir()).state, OutputSetState::none);
  write_set(d, "1");
  EXPECT_EQ(get(d / "a.txt"), "a of 1");
  EXPECT_EQ(get(d / "sub/b.txt"), "b of run 1");
  EXPECT_TRUE(stagings(d).empty());
  // The marker keeps the tool's content and lists every file of the set (not itself).
  const nlohmann::json m = get_json(d / "summary.json");
  EXPECT_EQ(m["run"], "1");
  const auto& files = m["output_set"]["files"];
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0]["name"], "a.txt");
  EXPECT_EQ(files[0]["bytes"], 6);
  EXPECT_EQ(files[0]["xxh64"], xxh64_file(d / "a.txt"));
  EXPECT_EQ(files[1]["name"], "sub/b.txt");
  EXPECT_EQ(files[1]["bytes"], 10);
  OutputSetCheck c = check_output_set(d);
  EXPECT_EQ(c.state, OutputSetState::complete);
  EXPECT_EQ(c.markers, std::vector<std::string>{"summary.json"});
  EXPECT_TRUE(c.problems.empty());
  EXPECT_TRUE(output_set_problems(d / "a.txt").empty());

  // A file replaced by another of the same size: the hash tells.
  put(d / "a.txt", "a of 2");
  c = check_output_set(d);
  EXPECT_EQ(c.state, OutputSetState::incomplete);
  ASSERT_EQ(c.problems.size(), 1u);
  EXPECT_NE(c.problems[0].find((d / "a.txt").string() + " has XXH64"), std::string::npos) << c.problems[0];
  const auto pr = output_set_problems(d / "a.txt");
  ASSERT_EQ(pr.size(), 1u);
  EXPECT_NE(pr[0].find("summary.json"), std::string::npos) << pr[0];
  // Another size, a missing file.
  put(d / "a.txt", "a of 22");
  EXPECT_NE(check_output_set(d).problems.at(0).find("has 7 bytes, the set lists 6"), std::string::npos);
  fs::remove(d / "sub/b.txt");
  c = check_output_set(d);
  ASSERT_EQ(c.problems.size(), 2u);
  EXPECT_NE(c.problems[1].find("b.txt is missing"), std::string::npos) << c.problems[1];
  // A file no marker lists (a user's, the Python module's) is no problem.
  put(d / "mine.h5", "x");
  EXPECT_TRUE(output_set_problems(d / "mine.h5").empty());

  // A rerun replaces the set: the new files, a new listing.
  write_set(d, "3");
  EXPECT_EQ(check_output_set(d).state, OutputSetState::complete);
  EXPECT_EQ(get_json(d / "summary.json")["run"], "3");
  EXPECT_EQ(get(d / "sub/b.txt"), "b of run 3");
}

TEST(OutputSet, DefaultMarkerAndStrayFilesOfTheSameTool) {
  const fs::path d = test::temp_dir();
  {
    OutputSet set(d);
    put(set.staged("x.h5"), "h5");
    put(set.staged("x.xdmf"), "xdmf");
    set.commit();
  }
  const nlohmann::json m = get_json(d / ".proheart-complete");
  EXPECT_EQ(m["output_set"]["files"].size(), 2u);
  EXPECT_EQ(check_output_set(d).state, OutputSetState::complete);

  // A rerun of the same tool with fewer files removes the previous run's file it does not write
  // (frames, plots); a set of another tool under the same marker name does not.
  write_set(d, "1", /*with_c=*/true);
  EXPECT_TRUE(fs::exists(d / "c.txt"));
  write_set(d, "2");
  EXPECT_FALSE(fs::exists(d / "c.txt"));
  write_set(d, "3", true);
  {
    OutputSet set(d, "summary.json");
    put(set.staged("summary.json"), nlohmann::json{{"made_by", {{"tool", "other"}}}}.dump());
    set.commit();
  }
  EXPECT_TRUE(fs::exists(d / "c.txt"));
  EXPECT_TRUE(fs::exists(d / "x.h5"));  // another marker's set: untouched
  EXPECT_EQ(check_output_set(d).state, OutputSetState::complete);
}

TEST(OutputSet, AnExceptionLeavesThePreviousSet) {
  const fs::path d = test::temp_dir();
  write_set(d, "1");
  try {
    OutputSet set(d, "summary.json");
    put(set.staged("a.txt"), "a of 2");
    EXPECT_EQ(stagings(d).size(), 1u);
    throw InputError("in.nii", "dims", "bad");
  } catch (const InputError&) {
  }
  EXPECT_TRUE(stagings(d).empty());
  EXPECT_EQ(get(d / "a.txt"), "a of 1");
  EXPECT_EQ(check_output_set(d).state, OutputSetState::complete);
  // A marker that is not a JSON object is the tool's bug, not written.
  {
    OutputSet set(d, "summary.json");
    put(set.staged("summary.json"), "[1, 2]");
    EXPECT_THROW(set.commit(), InputError);
  }
  EXPECT_EQ(get_json(d / "summary.json")["run"], "1");
  // Names outside the set's folder are refused.
  OutputSet set(d, "summary.json");
  EXPECT_THROW(set.staged("../x.txt"), InputError);
  EXPECT_THROW(set.staged("/tmp/x.txt"), InputError);
}

pid_t dead_pid() {
  const pid_t pid = fork();
  if (pid == 0) _exit(0);
  int status = 0;
  waitpid(pid, &status, 0);
  return pid;
}

TEST(OutputSet, StaleStagingIsRemovedALiveOneKept) {
  const fs::path d = test::temp_dir();
  write_set(d, "1");
  const fs::path stale = d / (".staging-" + std::to_string(dead_pid()) + "-0");
  const fs::path live = d / (".staging-" + std::to_string(getpid()) + "-99");
  for (const auto& s : {stale, live}) {
    fs::create_directories(s / "sub");
    put(s / "a.txt", "half");
    put(s / "sub/.b.tmp1-0.txt", "half");
  }
  EXPECT_EQ(output_staging_pid(stale.filename().string()), std::stol(stale.filename().string().substr(9)));
  EXPECT_EQ(output_staging_pid(".staging-12x-0"), -1);
  EXPECT_EQ(output_staging_pid(".staging-12-"), -1);
  // Staging without a journal: the run never committed; the previous set is whole.
  EXPECT_EQ(check_output_set(d).state, OutputSetState::complete);
  EXPECT_EQ(remove_stale_temporaries(d), 1);
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live / "a.txt"));
  EXPECT_EQ(get(d / "a.txt"), "a of 1");
  fs::remove_all(live);
}

/// A child process stages run 2 and commits it with PROHEART_OUTPUT_SET_KILL_AT=`at`: killed there.
void killed_commit(const fs::path& d, const char* at) {
  const pid_t pid = fork();
  if (pid == 0) {
    setenv("PROHEART_OUTPUT_SET_KILL_AT", at, 1);
    try {
      write_set(d, "2", true);
    } catch (...) {
    }
    _exit(7);  // not killed: the hook failed
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "status " << status;
}

TEST(OutputSet, AKilledCommitIsFinishedByTheNextRun) {
  // Killed after 0, 1, 2 and 3 of the renames (a.txt, c.txt, sub/b.txt, then the marker).
  for (const char* at : {"0", "1", "2", "3"}) {
    SCOPED_TRACE(at);
    const fs::path d = test::temp_dir() / at;
    write_set(d, "1");
    killed_commit(d, at);
    // A mix on disk, and everything says so: no marker vouches for it, the journal is seen.
    EXPECT_FALSE(fs::exists(d / "summary.json"));
    OutputSetCheck c = check_output_set(d);
    EXPECT_EQ(c.state, OutputSetState::incomplete);
    ASSERT_FALSE(c.problems.empty());
    EXPECT_NE(c.problems.back().find("a commit interrupted (process"), std::string::npos) << c.problems.back();
    EXPECT_FALSE(output_set_problems(d / "a.txt").empty());
    // The next run in the folder finishes the commit: run 2's complete set.
    EXPECT_EQ(remove_stale_temporaries(d), 1);
    EXPECT_TRUE(stagings(d).empty());
    c = check_output_set(d);
    EXPECT_EQ(c.state, OutputSetState::complete) << (c.problems.empty() ? "" : c.problems[0]);
    EXPECT_EQ(get_json(d / "summary.json")["run"], "2");
    EXPECT_EQ(get(d / "a.txt"), "a of 2");
    EXPECT_EQ(get(d / "sub/b.txt"), "b of run 2");
    EXPECT_EQ(get(d / "c.txt"), "c");
  }
  // Killed before the journal: run 1's set stays, the staging goes.
  const fs::path d = test::temp_dir() / "staged";
  write_set(d, "1");
  killed_commit(d, "staged");
  EXPECT_EQ(check_output_set(d).state, OutputSetState::complete);
  EXPECT_EQ(stagings(d).size(), 1u);
  EXPECT_EQ(remove_stale_temporaries(d), 1);
  EXPECT_TRUE(stagings(d).empty());
  EXPECT_EQ(get(d / "a.txt"), "a of 1");
  EXPECT_FALSE(fs::exists(d / "c.txt"));
}

TEST(OutputSet, HostileMarkersAndJournalsTouchNothingOutside) {
  const fs::path root = test::temp_dir();
  const fs::path d = root / "out";
  fs::create_directories(d);
  put(root / "victim.txt", "keep");
  // A marker listing a file outside the folder: ignored by the check, never removed by a rerun.
  put(d / "summary.json",
      nlohmann::json{{"made_by", {{"tool", "t"}}},
                     {"output_set", {{"format", "proheart-output-set"},
                                     {"files", {{{"name", "../victim.txt"}, {"bytes", 4}, {"xxh64", "0"}}}}}}}
          .dump());
  EXPECT_EQ(check_output_set(d).state, OutputSetState::complete);
  write_set(d, "1");
  EXPECT_EQ(get(root / "victim.txt"), "keep");
  // A dead process's journal naming outside files: nothing outside moves.
  const fs::path s = d / (".staging-" + std::to_string(dead_pid()) + "-0");
  fs::create_directories(s);
  put(s / "x.json", "{}");
  put(s / ".commit", nlohmann::json{{"format", "proheart-output-set"},
                                    {"marker", "x.json"},
                                    {"files", {"../victim.txt", "/etc/passwd"}},
                                    {"remove", {"../victim.txt"}}}
                         .dump());
  remove_stale_temporaries(d);
  EXPECT_EQ(get(root / "victim.txt"), "keep");
  EXPECT_TRUE(fs::exists(d / "x.json"));
  EXPECT_FALSE(fs::exists(s));
}

}  // namespace
}  // namespace proheart
