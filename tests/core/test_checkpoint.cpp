// Checkpoint files (core/checkpoint.h) and the stale temporaries of killed runs
// (core/atomic_file.h remove_stale_temporaries): a checkpoint reads back what was written; one of
// other inputs is an InputError naming the file and the first input that differs; a write that
// fails half-way leaves the previous checkpoint whole; the temporaries of a process that is gone
// are removed when a tool opens its output folder, those of a running process are not.

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <fstream>

#include "core/atomic_file.h"
#include "core/checkpoint.h"
#include "core/error.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

// The id of a process that has ended (a reaped child: the kernel does not hand its id out again
// at once).
long dead_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int st = 0;
  ::waitpid(pid, &st, 0);
  return pid;
}

TEST(StaleTemporaries, TheNamesOfAtomicFileTemporariesAreRecognised) {
  const fs::path d = test::temp_dir();
  AtomicFile a(d / "beat.h5"), b(d / "image.nii.gz"), c(d / "summary");
  for (const AtomicFile* f : {&a, &b, &c})
    EXPECT_EQ(atomic_temp_pid(f->temp_path().filename().string()), static_cast<long>(::getpid())) << f->temp_path();
  for (const char* not_one : {"beat.h5", ".beat.h5", ".beat.tmp.h5", ".beat.tmp12.h5", ".beat.tmp12-x.h5", "beat.tmp12-3.h5",
                              ".beat.tmp-3.h5", ".beat.tmp12-3x"})
    EXPECT_EQ(atomic_temp_pid(not_one), -1) << not_one;
  EXPECT_EQ(atomic_temp_pid(".a.tmp.b.tmp42-7.vtu"), 42);
}

TEST(StaleTemporaries, ThoseOfAProcessThatIsGoneAreRemovedWhenTheFolderIsOpened) {
  const fs::path d = test::temp_dir();
  const long gone = dead_pid();
  const std::string mine = std::to_string(::getpid());
  const std::vector<std::string> stale = {".beat.tmp" + std::to_string(gone) + "-0.h5",
                                          ".summary.tmp" + std::to_string(gone) + "-12.json"};
  const std::vector<std::string> kept = {".beat.tmp" + mine + "-3.h5",  // a running process's
                                         "beat.h5", ".beat.partial.h5", "notes.tmp" + std::to_string(gone) + "-1.txt"};
  for (const auto& n : stale) std::ofstream(d / n) << "x";
  for (const auto& n : kept) std::ofstream(d / n) << "x";
  fs::create_directories(d / "sub");
  std::ofstream(d / "sub" / stale[0]) << "x";  // not below the folder
  create_output_folder(d);
  for (const auto& n : stale) EXPECT_FALSE(fs::exists(d / n)) << n;
  for (const auto& n : kept) EXPECT_TRUE(fs::exists(d / n)) << n;
  EXPECT_TRUE(fs::exists(d / "sub" / stale[0]));
  EXPECT_EQ(remove_stale_temporaries(d), 0);
}

TEST(CheckpointFile, ReadsBackWhatItWroteAndRefusesOtherInputs) {
  const fs::path d = test::temp_dir();
  const nlohmann::json inputs = {{"model_content", "0123"}, {"scene", {{"dt_ms", 0.5}, {"stimuli", {{{"onset_ms", 0}}}}}}};
  const CheckpointFile ck(d / "checkpoint.h5", "simulate-heart", inputs);
  EXPECT_FALSE(ck.exists());
  const auto missing = test::input_error([&] { ck.read([](const h5::File&) {}); }, "no checkpoint");
  EXPECT_EQ(missing.file(), (d / "checkpoint.h5").string());
  EXPECT_NE(std::string(missing.what()).find("no checkpoint to resume from"), std::string::npos);

  const Eigen::VectorXd u = Eigen::VectorXd::LinSpaced(7, -1, 1);
  const std::vector<int> counts = {0, 3, 1};
  ck.write([&](h5::File& f) {
    ckpt::write(f, "/ep/u", u);
    ckpt::write(f, "/ep/count", counts);
    ckpt::write(f, "/ep/empty", std::vector<double>{});
  }, {{"time_ms", 12.5}});
  ASSERT_TRUE(ck.exists());
  Eigen::VectorXd u2;
  std::vector<int> c2;
  std::vector<double> e2{1.0};
  const nlohmann::json info = ck.read([&](const h5::File& f) {
    u2 = ckpt::read_eigen(f, "/ep/u", 7);
    c2 = ckpt::read_ints(f, "/ep/count", 3);
    e2 = ckpt::read_doubles(f, "/ep/empty", 0);
  });
  EXPECT_EQ(info.value("time_ms", 0.0), 12.5);
  EXPECT_EQ(u2, u);  // bit for bit
  EXPECT_EQ(c2, counts);
  EXPECT_TRUE(e2.empty());

  // Other inputs: the first key that differs is named.
  nlohmann::json other = inputs;
  other["scene"]["stimuli"][0]["onset_ms"] = 5;
  const auto e = test::input_error([&] { CheckpointFile(d / "checkpoint.h5", "simulate-heart", other).read([](const h5::File&) {}); },
                                   "other inputs");
  EXPECT_EQ(e.file(), (d / "checkpoint.h5").string());
  EXPECT_EQ(e.field(), "inputs.scene.stimuli[0].onset_ms");
  EXPECT_NE(std::string(e.what()).find("it has 0, this run has 5"), std::string::npos) << e.what();
  const auto k = test::input_error([&] { CheckpointFile(d / "checkpoint.h5", "segment-sequence", inputs).read([](const h5::File&) {}); },
                                   "other kind");
  EXPECT_EQ(k.field(), "/@kind");
  other = inputs;
  other["model_content"] = "4567";
  EXPECT_EQ(test::input_error([&] { CheckpointFile(d / "checkpoint.h5", "simulate-heart", other).read([](const h5::File&) {}); },
                              "other model").field(),
            "inputs.model_content");

  // A write that fails half-way (here an exception; a SIGKILL leaves its temporary, which
  // remove_stale_temporaries takes away) leaves the previous checkpoint whole.
  EXPECT_THROW(ck.write([&](h5::File& f) {
    ckpt::write(f, "/ep/u", Eigen::VectorXd::Zero(7).eval());
    throw NumericalError("interrupted");
  }, {{"time_ms", 20}}),
               NumericalError);
  const nlohmann::json again = ck.read([&](const h5::File& f) { u2 = ckpt::read_eigen(f, "/ep/u", 7); });
  EXPECT_EQ(again.value("time_ms", 0.0), 12.5);
  EXPECT_EQ(u2, u);
  for (const auto& entry : fs::directory_iterator(d)) EXPECT_EQ(entry.path().filename(), "checkpoint.h5");
  // A mis-sized state is an InputError naming the dataset.
  const auto sz = test::input_error([&] { ck.read([](const h5::File& f) { ckpt::read_eigen(f, "/ep/u", 8); }); }, "size");
  EXPECT_EQ(sz.field(), "/ep/u");
}

TEST(CheckpointFile, FirstDifferenceOfTwoJsonValues) {
  using nlohmann::json;
  EXPECT_EQ(json_first_difference(json{{"a", 1}}, json{{"a", 1}}), "");
  EXPECT_EQ(json_first_difference(json{{"a", {{"b", 1}}}}, json{{"a", {{"b", 2}}}}), "a.b");
  EXPECT_EQ(json_first_difference(json{{"a", 1}}, json{{"a", 1}, {"c", 2}}), "c");
  EXPECT_EQ(json_first_difference(json{{"a", json::array({1, 2})}}, json{{"a", json::array({1, 3})}}), "a[1]");
  EXPECT_EQ(json_first_difference(json{{"a", json::array({1, 2})}}, json{{"a", json::array({1})}}), "a");
}

}  // namespace
}  // namespace proheart
