// DICOM series (GDCM) against the real Sunnybrook case SCD0000301: the DICOM folder must give the
// image of the NIfTI made from it in world space (same values at the same world points; the NIfTI
// stores the slices in the opposite order), slices ordered along DICOM's normal row x column,
// frame times from TriggerTime (read here with gdcmscanner, GDCM's command-line scanner) and
// rescaled values. Bad folders (made by editing copies of the case's files with GDCM) are refused
// by name: two series, files that are not images, a missing phase, mixed orientations or sizes.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <random>
#include <regex>
#include <sstream>

#include "dicom_test_support.h"
#include "image/image_io.h"
#include "test_image_io_support.h"
#include "test_support.h"

namespace proheart {
namespace fs = std::filesystem;

namespace {

const fs::path& kCase = test::sunnybrook_case();

void copy_dicom(int n, const fs::path& to) {
  fs::create_directories(to);
  fs::copy_file(test::sunnybrook_dicom(n), to / (std::to_string(n) + ".dcm"));
}

/// The images of one phase (0-based, the README's phase p + 1), one per slice: a 3D stack.
void copy_phase(int phase, const fs::path& to) {
  for (int s = 0; s < 10; ++s) copy_dicom(s * 20 + phase + 1, to);
}

/// The TriggerTime of every file (file number -> ms), as gdcmscanner lists them.
std::map<int, double> scanner_trigger_times(const fs::path& folder) {
  const auto scan = test::run("gdcmscanner -d '" + folder.string() + "' -t 0018,1060 -p");
  EXPECT_EQ(scan.status, 0) << scan.output;
  std::map<int, double> trigger;
  std::regex file_re(R"(/(\d+)\.dcm)"), value_re(R"(\(0018,1060\)\s*->\s*\[\s*([-0-9.eE+]+)\s*\])");
  int current = -1;
  std::istringstream lines(scan.output);
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_search(line, m, file_re)) current = std::stoi(m[1]);
    if (current > 0 && std::regex_search(line, m, value_re)) trigger[current] = std::stod(m[1]);
  }
  return trigger;
}

}  // namespace

TEST(DicomSeries, SunnybrookMatchesItsNiftiInWorldSpace) {
  if (!fs::exists(kCase / "dicom")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const Sequence4 dcm = read_dicom_series(kCase / "dicom");
  const Sequence4 nii = read_sequence(kCase / "nifti" / "SCD0000301_4d.nii.gz");
  ASSERT_EQ(dcm.size(), 20u);
  ASSERT_EQ(nii.size(), 20u);
  const Vec3i dims(256, 256, 10);
  EXPECT_EQ(dcm.frames[0].dims(), dims);
  ASSERT_EQ(nii.frames[0].dims(), dims);

  // The affine: the same in-plane columns, the third column negated and the origin at the
  // NIfTI's last slice (k flipped).
  const Mat4& A = dcm.frames[0].affine();
  const Mat4& B = nii.frames[0].affine();
  Mat4 flipped = B;
  flipped.block<3, 1>(0, 2) = -B.block<3, 1>(0, 2);
  flipped.block<3, 1>(0, 3) = nii.frames[0].index_to_world(Vec3(0, 0, dims.z() - 1));
  const double affine_err = (A - flipped).cwiseAbs().maxCoeff();
  EXPECT_LE(affine_err, 1e-3) << "DICOM:\n" << A << "\nNIfTI with k flipped:\n" << flipped;
  EXPECT_GT((A.block<3, 3>(0, 0).determinant()), 0);  // k along row x column: a right-handed stack

  // The third column is the step between consecutive slices along DICOM's normal row x column,
  // from the headers of the first image of two adjacent slices (gdcmdump, README: files 1 and 21
  // are slices 0 and 1 of the NIfTI's order, so the DICOM order runs from file 181 to file 1).
  auto dump_numbers = [](int n, const std::string& tag) {
    const auto r = test::run("gdcmdump '" + test::sunnybrook_dicom(n).string() + "' | grep '(" + tag + ")'");
    std::smatch m;
    std::regex re(R"(\[([^\]]*)\])");
    std::vector<double> v;
    if (std::regex_search(r.output, m, re)) {
      std::string s = m[1];
      std::replace(s.begin(), s.end(), '\\', ' ');
      std::istringstream is(s);
      for (double x; is >> x;) v.push_back(x);
    }
    return v;
  };
  const auto iop = dump_numbers(1, "0020,0037");
  const auto p181 = dump_numbers(181, "0020,0032"), p161 = dump_numbers(161, "0020,0032");
  ASSERT_EQ(iop.size(), 6u);
  ASSERT_EQ(p181.size(), 3u);
  ASSERT_EQ(p161.size(), 3u);
  const Vec3 n_lps = Vec3(iop[0], iop[1], iop[2]).cross(Vec3(iop[3], iop[4], iop[5]));
  const Vec3 step_lps(p161[0] - p181[0], p161[1] - p181[1], p161[2] - p181[2]);
  EXPECT_GT(step_lps.dot(n_lps), 7.99);  // 8 mm along the normal
  const Vec3 step_ras(-step_lps.x(), -step_lps.y(), step_lps.z());
  EXPECT_LE((A.block<3, 1>(0, 2) - step_ras).norm(), 1e-3);
  EXPECT_LE((A.block<3, 1>(0, 3) - Vec3(-p181[0], -p181[1], p181[2])).norm(), 1e-4);

  // The voxels: every DICOM voxel lands on a NIfTI voxel of the same value.
  test::WorldSpaceMatch total;
  for (std::size_t f = 0; f < 20; ++f) {
    EXPECT_EQ(dcm.frames[f].affine(), A);
    const auto m = test::match_in_world(dcm.frames[f], nii.frames[f]);
    total.voxels += m.voxels;
    total.off_grid += m.off_grid;
    total.differing += m.differing;
    total.max_offset = std::max(total.max_offset, m.max_offset);
  }
  EXPECT_EQ(total.off_grid, 0u);
  EXPECT_EQ(total.differing, 0u);
  EXPECT_EQ(total.voxels, 20 * dcm.frames[0].size());
  std::cout << "Sunnybrook DICOM vs NIfTI in world space: affine within " << affine_err
            << " mm of the k-flipped NIfTI affine; " << total.voxels << " voxels land within " << total.max_offset
            << " index units of a NIfTI voxel, " << total.differing << " with another value\n";

  // The index: slice k = 9 - (n-1)/20 (the NIfTI's order reversed), phase (n-1)%20.
  const DicomSeriesInfo info = read_dicom_series_info(kCase / "dicom");
  ASSERT_EQ(info.images.size(), 200u);
  EXPECT_TRUE(info.geometry.same_grid(dcm.frames[0].geometry(), 0.0));
  for (const auto& im : info.images) {
    const int n = std::stoi(im.file.stem().string());
    EXPECT_EQ(im.slice, 9 - (n - 1) / 20) << im.file;
    EXPECT_EQ(im.phase, (n - 1) % 20) << im.file;
    EXPECT_EQ(im.instance_number, n) << im.file;
  }

  // Frame times: the mean TriggerTime over the slices of each phase, with the TriggerTimes listed
  // by gdcmscanner.
  const auto trigger = scanner_trigger_times(kCase / "dicom");
  ASSERT_EQ(trigger.size(), 200u);
  for (int phase = 0; phase < 20; ++phase) {
    double t = 0;
    for (int slice = 0; slice < 10; ++slice) t += trigger.at(slice * 20 + phase + 1);
    EXPECT_NEAR(dcm.times_ms[phase], t / 10, 1e-9) << "phase " << phase;
    EXPECT_EQ(info.times_ms[phase], dcm.times_ms[phase]);
  }
  // The README's values: ED (phase 20) ~886 ms, ES (phase 7) ~286 ms.
  EXPECT_NEAR(dcm.times_ms[19], 886, 5);
  EXPECT_NEAR(dcm.times_ms[6], 286, 5);
}

TEST(DicomSeries, RescaleSlopeAndInterceptApplied) {
  if (!fs::exists(kCase / "dicom")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const auto dir = test::temp_dir();
  copy_phase(6, dir / "plain");
  const Image3<float> plain = read_image<float>(dir / "plain");
  // The case has no RescaleSlope/Intercept (identity): its int16 values as stored.
  EXPECT_EQ(read_image_info(dir / "plain").stored_type, VoxelType::i16);
  // Every image with slope 2.5, intercept -100; then one image with another slope.
  fs::create_directories(dir / "scaled");
  fs::create_directories(dir / "mixed");
  for (int s = 0; s < 10; ++s) {
    const int n = s * 20 + 7;
    const auto name = std::to_string(n) + ".dcm";
    test::edit_dicom(test::sunnybrook_dicom(n), dir / "scaled" / name, [](gdcm::DataSet& ds) {
      test::set_text(ds, 0x0028, 0x1053, gdcm::VR::DS, "2.5");
      test::set_text(ds, 0x0028, 0x1052, gdcm::VR::DS, "-100");
    });
    test::edit_dicom(test::sunnybrook_dicom(n), dir / "mixed" / name, [&](gdcm::DataSet& ds) {
      if (s == 3) test::set_text(ds, 0x0028, 0x1053, gdcm::VR::DS, "0.5");
    });
  }
  EXPECT_EQ(read_image_info(dir / "scaled").stored_type, VoxelType::f32);
  const Image3<float> scaled = read_image<float>(dir / "scaled");
  const Image3<float> mixed = read_image<float>(dir / "mixed");
  ASSERT_TRUE(scaled.geometry().same_grid(plain.geometry(), 0.0));
  // The image of file 67 (NIfTI slice 3) is DICOM slice 6.
  std::size_t wrong_scaled = 0, wrong_mixed = 0;
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 256; ++j)
      for (int i = 0; i < 256; ++i) {
        wrong_scaled += scaled(i, j, k) != 2.5f * plain(i, j, k) - 100.0f;
        wrong_mixed += mixed(i, j, k) != (k == 6 ? 0.5f * plain(i, j, k) : plain(i, j, k));
      }
  EXPECT_EQ(wrong_scaled, 0u);
  EXPECT_EQ(wrong_mixed, 0u);
  // A zero or unreadable slope is refused by name.
  for (const char* bad : {"0", "two"}) {
    const auto d = dir / (std::string("bad-") + bad);
    copy_phase(6, d);
    test::edit_dicom(test::sunnybrook_dicom(47), d / "47.dcm",
                     [&](gdcm::DataSet& ds) { test::set_text(ds, 0x0028, 0x1053, gdcm::VR::DS, bad); });
    test::expect_input_error([&] { read_image<float>(d); }, d / "47.dcm", "RescaleSlope");
  }
}

TEST(DicomSeries, ShuffledNamesAndStrayFilesLoadIdentically) {
  if (!fs::exists(kCase / "dicom")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const Sequence4 ref = read_dicom_series(kCase / "dicom");
  const auto base = test::temp_dir();
  const auto dir = base / "shuffled";
  fs::create_directories(dir);
  std::mt19937 rng(12);
  std::vector<int> order(200);
  for (int n = 0; n < 200; ++n) order[n] = n + 1;
  std::shuffle(order.begin(), order.end(), rng);
  const std::string letters = "abcdefghijklmnopqrstuvwxyz";
  for (int n = 0; n < 200; ++n) {
    std::string name;
    for (int c = 0; c < 8; ++c) name += letters[rng() % letters.size()];
    fs::copy_file(test::sunnybrook_dicom(order[n]), dir / (name + (n % 3 == 0 ? "" : n % 3 == 1 ? ".dcm" : ".IMA")));
  }
  // Files that are not DICOM are skipped with a warning.
  std::ofstream(dir / "README.txt") << "exported from the scanner\n";
  std::ofstream(dir / ".DS_Store") << std::string(64, '\0');
  // A DICOMDIR (the index of a DICOM medium) is skipped.
  // (gdcmgendir wants ISO 9660 file names: it indexes three copies named IM0001..IM0003.)
  const auto indexed = base / "indexed";
  fs::create_directories(indexed);
  for (int n = 1; n <= 3; ++n) fs::copy_file(test::sunnybrook_dicom(n), indexed / ("IM000" + std::to_string(n)));
  const auto gendir = test::run("gdcmgendir -i '" + indexed.string() + "' -o '" + (dir / "DICOMDIR").string() + "'");
  ASSERT_EQ(gendir.status, 0) << gendir.output;
  ASSERT_TRUE(fs::exists(dir / "DICOMDIR"));
  const Sequence4 got = read_dicom_series(dir);
  ASSERT_EQ(got.size(), ref.size());
  EXPECT_EQ(got.times_ms, ref.times_ms);
  for (std::size_t f = 0; f < ref.size(); ++f) {
    EXPECT_EQ(got.frames[f].affine(), ref.frames[f].affine());
    EXPECT_EQ(got.frames[f].voxels(), ref.frames[f].voxels()) << "frame " << f;
  }
}

TEST(DicomSeries, FoldersThroughEveryImageReader) {
  if (!fs::exists(kCase / "dicom")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const fs::path folder = kCase / "dicom";
  const Sequence4 seq = read_sequence(folder);
  const ImageInfo info = read_image_info(folder);
  EXPECT_EQ(info.frames, 20);
  EXPECT_EQ(info.ndim, 4);
  EXPECT_EQ(info.stored_type, VoxelType::i16);
  EXPECT_TRUE(info.geometry.same_grid(seq.frames[0].geometry(), 0.0));
  EXPECT_NEAR(info.frame_interval_ms, (seq.times_ms.back() - seq.times_ms.front()) / 19, 1e-9);
  // A 4D folder is not a 3D image; one frame of it is.
  test::expect_input_error([&] { read_image<float>(folder); }, folder, "frames");
  const Image3<std::int16_t> es = read_image_frame<std::int16_t>(folder, 6);
  ASSERT_TRUE(es.geometry().same_grid(seq.frames[6].geometry(), 0.0));
  for (std::size_t v = 0; v < es.size(); ++v) ASSERT_EQ(es[v], seq.frames[6][v]);
  for (int bad : {-1, 20}) test::expect_input_error([&] { read_image_frame<float>(folder, bad); }, folder, "frame");
  // read_image_frame on files: a frame of the 4D NIfTI, frame 0 of a 3D image.
  const fs::path nii4 = kCase / "nifti" / "SCD0000301_4d.nii.gz";
  EXPECT_EQ(read_image_frame<float>(nii4, 19).voxels(), read_sequence(nii4).frames[19].voxels());
  test::expect_input_error([&] { read_image_frame<float>(nii4, 20); }, nii4, "frame");
  const fs::path nii3 = kCase / "nifti" / "SCD0000301_frame07.nii.gz";
  EXPECT_EQ(read_image_frame<float>(nii3, 0).voxels(), read_image<float>(nii3).voxels());
  test::expect_input_error([&] { read_image_frame<float>(nii3, 1); }, nii3, "frame");
  // One phase of the DICOM folder read as a 3D image is that frame of the NIfTI in world space.
  const auto dir = test::temp_dir();
  copy_phase(6, dir / "es");
  const auto m = test::match_in_world(read_image<float>(dir / "es"), read_sequence(nii4).frames[6]);
  EXPECT_EQ(m.off_grid, 0u);
  EXPECT_EQ(m.differing, 0u);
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
  // first, so the process survives, and each file then in its own child: the error names it.
  const auto dir = test::temp_dir() / "abort";
  fs::create_directories(dir);
  fs::copy_file(fs::path(PROHEART_SOURCE_DIR) / "tests/image/data/fuzz_gdcm_meta_assert.dcm", dir / "IM0001.dcm");
  try {
    (void)read_dicom_series(dir);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), (dir / "IM0001.dcm").string()) << e.what();
    EXPECT_NE(std::string(e.what()).find("GDCM crashed"), std::string::npos) << e.what();
  }
}

TEST(DicomSeriesBadInput, TwoSeriesInOneFolder) {
  if (!fs::exists(kCase / "dicom")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const auto dir = test::temp_dir() / "two";
  copy_phase(6, dir);
  const std::string second_uid = "1.2.826.0.1.3680043.2.1125.77.1";
  for (int s = 0; s < 3; ++s)
    test::edit_dicom(test::sunnybrook_dicom(s * 20 + 8), dir / ("second-" + std::to_string(s) + ".dcm"),
                     [&](gdcm::DataSet& ds) {
                       test::set_text(ds, 0x0020, 0x000e, gdcm::VR::UI, second_uid);
                       test::set_text(ds, 0x0008, 0x103e, gdcm::VR::LO, "SA cine repeat");
                       test::set_text(ds, 0x0020, 0x0011, gdcm::VR::IS, "6");
                     });
  for (const auto& read : std::vector<std::function<void()>>{[&] { (void)read_dicom_series(dir); },
                                                              [&] { (void)read_image_info(dir); }}) {
    try {
      read();
      ADD_FAILURE() << "no InputError";
    } catch (const InputError& e) {
      const std::string w = e.what();
      EXPECT_EQ(e.file(), dir.string()) << w;
      EXPECT_EQ(e.field(), "SeriesInstanceUID") << w;
      EXPECT_NE(w.find("2 series"), std::string::npos) << w;
      EXPECT_NE(w.find("2.16.124.113543.6006.99.7284556102389855923"), std::string::npos) << w;
      EXPECT_NE(w.find(second_uid), std::string::npos) << w;
      EXPECT_NE(w.find("SA cine repeat"), std::string::npos) << w;
      EXPECT_NE(w.find("10 images"), std::string::npos) << w;
      EXPECT_NE(w.find("3 images"), std::string::npos) << w;
    }
  }
}

TEST(DicomSeriesBadInput, DicomFilesThatAreNotImages) {
  if (!fs::exists(kCase / "dicom")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const auto dir = test::temp_dir();
  // A structured report in the folder: a DICOM file without pixel data.
  copy_phase(6, dir / "sr");
  test::edit_dicom(test::sunnybrook_dicom(7), dir / "sr" / "report.dcm", [](gdcm::DataSet& ds) {
    ds.Remove(gdcm::Tag(0x7fe0, 0x0010));
    test::set_text(ds, 0x0008, 0x0016, gdcm::VR::UI, "1.2.840.10008.5.1.4.1.1.88.11");  // Basic Text SR
    test::set_text(ds, 0x0008, 0x0060, gdcm::VR::CS, "SR");
  });
  try {
    (void)read_dicom_series(dir / "sr");
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), (dir / "sr" / "report.dcm").string()) << e.what();
    EXPECT_EQ(e.field(), "PixelData") << e.what();
    EXPECT_NE(std::string(e.what()).find("not an image"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("SR"), std::string::npos) << e.what();
  }
  test::expect_input_error([&] { (void)read_image_info(dir / "sr"); }, dir / "sr" / "report.dcm", "PixelData");
  // A truncated DICOM file (it has the preamble) is damaged, not skipped.
  copy_phase(6, dir / "truncated");
  {
    std::ifstream in(test::sunnybrook_dicom(27), std::ios::binary);
    std::string bytes(600, '\0');
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    std::ofstream(dir / "truncated" / "27.dcm", std::ios::binary | std::ios::trunc) << bytes;
  }
  try {
    (void)read_dicom_series(dir / "truncated");
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), (dir / "truncated" / "27.dcm").string()) << e.what();
  }
}

TEST(DicomSeriesBadInput, MissingPhaseMixedOrientationsOrSizes) {
  if (!fs::exists(kCase / "dicom")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const auto dir = test::temp_dir();
  // All 200 images but file 47 (NIfTI slice 2, phase 6): the phase is named.
  for (int n = 1; n <= 200; ++n)
    if (n != 47) copy_dicom(n, dir / "missing");
  try {
    (void)read_dicom_series(dir / "missing");
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_EQ(e.file(), (dir / "missing").string()) << w;
    EXPECT_EQ(e.field(), "TriggerTime") << w;
    EXPECT_NE(w.find("19 images"), std::string::npos) << w;
    EXPECT_NE(w.find("phase 6"), std::string::npos) << w;
    EXPECT_NE(w.find("-18.6647\\-210.24\\104.68"), std::string::npos) << w;  // file 47's position
  }
  // One image of another orientation (a transverse slice).
  copy_phase(6, dir / "oriented");
  test::edit_dicom(test::sunnybrook_dicom(87), dir / "oriented" / "87.dcm",
                   [](gdcm::DataSet& ds) { test::set_text(ds, 0x0020, 0x0037, gdcm::VR::DS, "1\\0\\0\\0\\1\\0"); });
  test::expect_input_error([&] { (void)read_dicom_series(dir / "oriented"); }, dir / "oriented" / "87.dcm",
                           "ImageOrientationPatient");
  // One image of 128 x 128 pixels among 256 x 256 ones.
  copy_phase(6, dir / "sized");
  test::edit_dicom(test::sunnybrook_dicom(107), dir / "sized" / "107.dcm",
                   [](gdcm::DataSet& ds) { test::crop_pixels(ds, 128, 128); });
  try {
    (void)read_dicom_series(dir / "sized");
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "Rows/Columns") << e.what();
    EXPECT_NE(std::string(e.what()).find("128 x 128"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("256 x 256"), std::string::npos) << e.what();
  }
  // Two images of one slice with one TriggerTime.
  copy_phase(6, dir / "twice");
  fs::copy_file(test::sunnybrook_dicom(7), dir / "twice" / "7-again.dcm");
  const auto twice = test::input_error([&] { (void)read_dicom_series(dir / "twice"); }, "twice");
  EXPECT_EQ(twice.field(), "TriggerTime") << twice.what();
}

TEST(DicomSeriesBadInput, IncompleteOrUnevenSeries) {
  if (!fs::exists(kCase / "dicom")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const auto dir = test::temp_dir();
  // Slice 0 with 20 phases, slice 1 with 19: unequal phases per slice.
  for (int n = 1; n <= 39; ++n) copy_dicom(n, dir / "unequal");
  test::expect_input_error([&] { read_dicom_series(dir / "unequal"); }, dir / "unequal", "TriggerTime");
  // Slices 0, 1 and 3 (one phase each): unevenly spaced.
  for (int n : {1, 21, 61}) copy_dicom(n, dir / "uneven");
  try {
    read_dicom_series(dir / "uneven");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "ImagePositionPatient") << e.what();
    EXPECT_NE(std::string(e.what()).find("evenly"), std::string::npos) << e.what();
  }
}

}  // namespace proheart
