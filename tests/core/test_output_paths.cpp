// Output paths: a model or series is a pair X.h5 + X.xdmf, so either name of an input is
// refused as an output (`label-mesh m.xdmf m.h5` overwrote m.h5); an output folder under a
// regular file is an InputError naming the path (was a raw filesystem_error, exit 1).

#include <gtest/gtest.h>

#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

void expect_refused(const fs::path& out, const std::vector<fs::path>& in, const std::string& needle) {
  try {
    require_not_an_input(out, in);
    ADD_FAILURE() << out << " accepted as an output beside " << in.front();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), out.string());
    EXPECT_EQ(e.field(), "output");
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(OutputPaths, H5AndXdmfOfOneStemAreOneInput) {
  const fs::path d = test::temp_dir();
  { std::ofstream(d / "m.h5") << "x"; }
  { std::ofstream(d / "m.xdmf") << "x"; }
  expect_refused(d / "m.h5", {d / "m.xdmf"}, "refusing to overwrite the input " + (d / "m.xdmf").string());
  expect_refused(d / "m.xdmf", {d / "m.h5"}, "are one model or series");
  expect_refused(d / "ep.h5", {d / "ep.xdmf"}, "refusing to overwrite");  // neither exists yet
  expect_refused(d / "sub/../m.h5", {d / "M.txt", d / "m.XMF"}, "refusing to overwrite the input");
  expect_refused(d / "m.h5", {d / "m.h5"}, "refusing to overwrite the input");
  // Other stems, other folders and other extensions are other files.
  EXPECT_NO_THROW(require_not_an_input(d / "m2.h5", {d / "m.xdmf", d / "m.h5", fs::path()}));
  EXPECT_NO_THROW(require_not_an_input(d / "x/m.h5", {d / "m.xdmf"}));
  EXPECT_NO_THROW(require_not_an_input(d / "m.nii.gz", {d / "m.h5"}));
  EXPECT_EQ(hdf5_path_for("a/b.xdmf"), fs::path("a/b.h5"));
  EXPECT_EQ(hdf5_path_for("a/b.XMF"), fs::path("a/b.h5"));
  EXPECT_EQ(hdf5_path_for("a/b.h5"), fs::path("a/b.h5"));
  EXPECT_EQ(hdf5_path_for("a/b.nii"), fs::path("a/b.nii"));
}

TEST(OutputPaths, OutputFolderUnderAFileIsAnInputError) {
  const fs::path d = test::temp_dir();
  { std::ofstream(d / "file") << "x"; }
  for (const fs::path& bad : {d / "file", d / "file/sub", d / "file/sub/deeper"}) {
    try {
      create_output_folder(bad);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), bad.string());
      EXPECT_EQ(e.field(), "output");
      const std::string want = bad == d / "file" ? "exists and is not a folder"
                                                 : "cannot create the folder: " + (d / "file").string() + " is a file, not a folder";
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
  }
  create_output_folder(d / "a/b/c");
  EXPECT_TRUE(fs::is_directory(d / "a/b/c"));
  create_output_folder(d / "a/b/c");  // exists: fine
}

}  // namespace
}  // namespace proheart
