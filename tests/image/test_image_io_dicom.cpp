// DICOM series (GDCM) against the real Sunnybrook case SCD0000301: the DICOM folder must give
// the voxels and affine of the NIfTI made from it, and frame times from TriggerTime (read here
// with gdcmscanner, GDCM's command-line scanner). Bad folders are refused by name.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>

#include "image/image_io.h"
#include "test_image_io_support.h"
#include "test_support.h"

namespace proheart {
namespace fs = std::filesystem;

namespace {
// The real case lives in shared/, beside the checkout (CI lays a copy of it there).
const fs::path kCase = [] {
  const fs::path beside = test::source_dir().parent_path() / "shared" / "data" / "sunnybrook-SCD0000301";
  return fs::exists(beside) ? beside : fs::path("/work/shared/data/sunnybrook-SCD0000301");
}();
}

TEST(DicomSeries, SunnybrookMatchesItsNifti) {
  if (!fs::exists(kCase / "dicom")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const Sequence4 dcm = read_dicom_series(kCase / "dicom");
  const Sequence4 nii = read_sequence(kCase / "nifti" / "SCD0000301_4d.nii.gz");
  ASSERT_EQ(dcm.size(), 20u);
  ASSERT_EQ(nii.size(), 20u);
  EXPECT_EQ(dcm.frames[0].dims(), Vec3i(256, 256, 10));
  const double affine_err = (dcm.frames[0].affine() - nii.frames[0].affine()).cwiseAbs().maxCoeff();
  EXPECT_LE(affine_err, 1e-3) << "DICOM:\n" << dcm.frames[0].affine() << "\nNIfTI:\n" << nii.frames[0].affine();
  std::size_t differing = 0;
  for (std::size_t f = 0; f < 20; ++f) {
    ASSERT_EQ(dcm.frames[f].dims(), nii.frames[f].dims());
    EXPECT_EQ(dcm.frames[f].affine(), dcm.frames[0].affine());
    for (std::size_t v = 0; v < dcm.frames[f].size(); ++v) differing += dcm.frames[f][v] != nii.frames[f][v];
  }
  EXPECT_EQ(differing, 0u);
  std::cout << "Sunnybrook DICOM vs NIfTI: max affine difference " << affine_err << " mm, " << differing
            << " differing voxels of " << 20 * dcm.frames[0].size() << "\n";

  // Frame times: the mean TriggerTime over the slices of each phase (file n is slice (n-1)/20,
  // phase (n-1)%20, README), with the TriggerTimes listed by gdcmscanner.
  const auto scan = test::run("gdcmscanner -d '" + (kCase / "dicom").string() + "' -t 0018,1060 -p");
  ASSERT_EQ(scan.status, 0) << scan.output;
  std::map<int, double> trigger;  // file number -> TriggerTime (ms)
  std::regex file_re(R"(/(\d+)\.dcm)"), value_re(R"(\(0018,1060\)\s*->\s*\[\s*([-0-9.eE+]+)\s*\])");
  int current = -1;
  std::istringstream lines(scan.output);
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_search(line, m, file_re)) current = std::stoi(m[1]);
    if (current > 0 && std::regex_search(line, m, value_re)) trigger[current] = std::stod(m[1]);
  }
  ASSERT_EQ(trigger.size(), 200u) << scan.output.substr(0, 2000);
  for (int phase = 0; phase < 20; ++phase) {
    double t = 0;
    for (int slice = 0; slice < 10; ++slice) t += trigger.at(slice * 20 + phase + 1);
    EXPECT_NEAR(dcm.times_ms[phase], t / 10, 1e-9) << "phase " << phase;
  }
  // The README's values: ED (phase 20) ~886 ms, ES (phase 7) ~286 ms.
  EXPECT_NEAR(dcm.times_ms[19], 886, 5);
  EXPECT_NEAR(dcm.times_ms[6], 286, 5);
}

TEST(DicomSeriesBadInput, FoldersRefusedByName) {
  const auto dir = test::temp_dir();
  test::expect_input_error([&] { read_dicom_series(dir / "nope"); }, dir / "nope", "folder");
  fs::create_directories(dir / "empty");
  test::expect_input_error([&] { read_dicom_series(dir / "empty"); }, dir / "empty", "folder");
  fs::create_directories(dir / "text");
  std::ofstream(dir / "text" / "a.dcm") << "not a DICOM file";
  test::expect_input_error([&] { read_dicom_series(dir / "text"); }, dir / "text", "folder");
}

TEST(DicomSeriesBadInput, AFileThatAbortsGdcmIsAnInputError) {
  // Found by fuzz/fuzz_dicom: this 544-byte file makes GDCM 3.0 fail an assertion in
  // FileMetaInformation::ReadCompat and abort the process. The read runs in a checking child
  // first, so the process survives and the error names the folder.
  const auto dir = test::temp_dir() / "abort";
  fs::create_directories(dir);
  fs::copy_file(fs::path(PROHEART_SOURCE_DIR) / "tests/image/data/fuzz_gdcm_meta_assert.dcm", dir / "IM0001.dcm");
  try {
    (void)read_dicom_series(dir);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir.string()) << e.what();
    EXPECT_NE(std::string(e.what()).find("GDCM crashed"), std::string::npos) << e.what();
  }
}

TEST(DicomSeriesBadInput, IncompleteOrUnevenSeries) {
  if (!fs::exists(kCase / "dicom")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const auto dir = test::temp_dir();
  auto copy = [&](const fs::path& to, int n) {
    fs::create_directories(to);
    fs::copy_file(kCase / "dicom" / (std::to_string(n) + ".dcm"), to / (std::to_string(n) + ".dcm"));
  };
  // Slice 0 with 20 phases, slice 1 with 19: unequal phases per slice.
  for (int n = 1; n <= 39; ++n) copy(dir / "unequal", n);
  try {
    read_dicom_series(dir / "unequal");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "ImagePositionPatient") << e.what();
  }
  // Slices 0, 1 and 3 (one phase each): unevenly spaced.
  for (int n : {1, 21, 61}) copy(dir / "uneven", n);
  try {
    read_dicom_series(dir / "uneven");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "ImagePositionPatient") << e.what();
    EXPECT_NE(std::string(e.what()).find("evenly"), std::string::npos) << e.what();
  }
  // One phase of slices 0..9 is a 3D stack with the NIfTI's geometry.
  for (int s = 0; s < 10; ++s) copy(dir / "one-phase", s * 20 + 7);
  const Sequence4 one = read_dicom_series(dir / "one-phase");
  ASSERT_EQ(one.size(), 1u);
  const Sequence4 nii = read_sequence(kCase / "nifti" / "SCD0000301_4d.nii.gz");
  EXPECT_LE((one.frames[0].affine() - nii.frames[0].affine()).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_EQ(one.frames[0].voxels(), nii.frames[6].voxels());
}

}  // namespace proheart
