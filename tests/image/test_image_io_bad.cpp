// Bad NIfTI input and failed writes: each case is an InputError naming the file and the field,
// and a failed write leaves no file behind.

#include <gtest/gtest.h>

#include <filesystem>

#include "core/log.h"
#include "image/image_io.h"
#include "test_image_io_support.h"
#include "test_support.h"

namespace proheart {
namespace fs = std::filesystem;

namespace {
// NIfTI-1 header byte offsets (nifti1.h).
constexpr std::size_t kDim = 40, kDatatype = 70, kBitpix = 72;

fs::path small_nii(const fs::path& dir, const std::string& name = "a.nii") {
  write_image(test::test_image<std::int16_t>(), dir / name);
  return dir / name;
}
}  // namespace

TEST(NiftiBadInput, MissingFile) {
  const auto dir = test::temp_dir();
  test::expect_input_error([&] { read_image<float>(dir / "nope.nii.gz"); }, dir / "nope.nii.gz", "file");
  test::expect_input_error([&] { read_image_info(dir / "nope.nii"); }, dir / "nope.nii", "file");
  test::expect_input_error([&] { read_sequence(dir / "nope.nii"); }, dir / "nope.nii", "file");
}

TEST(NiftiBadInput, UnknownExtension) {
  const auto dir = test::temp_dir();
  test::expect_input_error([&] { write_image(test::test_image<float>(), dir / "a.png"); }, dir / "a.png",
                           "extension");
  EXPECT_EQ(test::files_in(dir), 0u);
}

TEST(NiftiBadInput, TruncatedHeader) {
  const auto dir = test::temp_dir();
  const auto p = small_nii(dir);
  test::truncate_file(p, 200);
  test::expect_input_error([&] { read_image<float>(p); }, p, "sizeof_hdr");
}

TEST(NiftiBadInput, NotNifti) {
  const auto dir = test::temp_dir();
  const auto p = dir / "text.nii";
  test::write_bytes(p, std::vector<char>(600, 'x'));
  test::expect_input_error([&] { read_image<float>(p); }, p, "sizeof_hdr");
}

TEST(NiftiBadInput, TruncatedData) {
  const auto dir = test::temp_dir();
  const auto p = small_nii(dir);
  test::truncate_file(p, 352 + 100);  // 105 int16 voxels need 210 bytes
  test::expect_input_error([&] { read_image<float>(p); }, p, "dim");
  test::expect_input_error([&] { read_image_info(p); }, p, "dim");
}

TEST(NiftiBadInput, TruncatedGzipData) {
  const auto dir = test::temp_dir();
  // Random voxels compress poorly, so cutting the .gz in half cuts the voxel data.
  Image3<float> im(Vec3i(20, 20, 20), Vec3(1, 1, 1));
  for (std::size_t v = 0; v < im.size(); ++v) im[v] = static_cast<float>((v * 2654435761u) % 1000003) * 0.37f;
  const auto p = dir / "a.nii.gz";
  write_image(im, p);
  test::truncate_file(p, static_cast<std::size_t>(fs::file_size(p) / 2));
  test::expect_input_error([&] { read_image<float>(p); }, p, "data");
}

TEST(NiftiBadInput, DimsExceedTheFile) {
  const auto dir = test::temp_dir();
  const auto p = small_nii(dir);
  test::poke<std::int16_t>(p, kDim + 2 * 1, 70);  // dim[1] 7 -> 70
  test::expect_input_error([&] { read_image<std::int16_t>(p); }, p, "dim");
}

TEST(NiftiBadInput, ZeroAndNegativeDims) {
  const auto dir = test::temp_dir();
  const auto p = small_nii(dir);
  test::poke<std::int16_t>(p, kDim + 2 * 2, 0);  // dim[2] = 0
  test::expect_input_error([&] { read_image<float>(p); }, p, "dim[2]");
  test::poke<std::int16_t>(p, kDim + 2 * 2, 5);
  test::poke<std::int16_t>(p, kDim + 2 * 3, -3);  // dim[3] = -3
  test::expect_input_error([&] { read_image<float>(p); }, p, "dim[3]");
  test::poke<std::int16_t>(p, kDim + 2 * 3, 3);
  test::poke<std::int16_t>(p, kDim, 9);  // dim[0] = 9
  test::expect_input_error([&] { read_image<float>(p); }, p, "dim[0]");
}

TEST(NiftiBadInput, DimsOverflowOrExceedTheCap) {
  const auto dir = test::temp_dir();
  const auto p = small_nii(dir);
  // 32767^7 voxels: the byte count overflows 64 bits. Refused from the header alone (a read
  // that allocated first would throw std::bad_alloc, not InputError).
  for (int k = 0; k <= 7; ++k) test::poke<std::int16_t>(p, kDim + 2 * k, k == 0 ? 7 : 32767);
  try {
    read_image<float>(p);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "dim");
    EXPECT_NE(std::string(e.what()).find("overflow"), std::string::npos) << e.what();
  }
  // 2000^3 int16 = 16 GB: over the 4 GiB cap.
  for (int k = 0; k <= 7; ++k) test::poke<std::int16_t>(p, kDim + 2 * k, k == 0 ? 3 : k <= 3 ? 2000 : 1);
  try {
    read_image_info(p);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "dim");
    EXPECT_NE(std::string(e.what()).find("exceed the limit"), std::string::npos) << e.what();
  }
}

TEST(NiftiBadInput, UnknownDatatype) {
  const auto dir = test::temp_dir();
  const auto p = small_nii(dir);
  test::poke<std::int16_t>(p, kDatatype, 32);  // complex64
  test::poke<std::int16_t>(p, kBitpix, 64);
  test::expect_input_error([&] { read_image<float>(p); }, p, "datatype");
  test::poke<std::int16_t>(p, kDatatype, 12345);
  test::expect_input_error([&] { read_image_info(p); }, p, "datatype");
}

TEST(NiftiBadInput, ValuesOutOfRangeOfTheRequestedType) {
  const auto dir = test::temp_dir();
  const auto p = small_nii(dir);  // int16 with -32768 and 32767
  test::expect_input_error([&] { read_image<std::uint8_t>(p); }, p, "datatype");
}

TEST(NiftiBadInput, NaNVoxelsBecomeZeroWithAWarning) {
  const auto dir = test::temp_dir();
  Image3<float> im = test::test_image<float>();
  im(2, 3, 1) = std::numeric_limits<float>::quiet_NaN();
  im(4, 4, 2) = std::numeric_limits<float>::infinity();
  write_image(im, dir / "nan.nii");
  ::testing::internal::CaptureStderr();
  const Image3<float> back = read_image<float>(dir / "nan.nii");
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(back(2, 3, 1), 0.0f);
  EXPECT_EQ(back(4, 4, 2), 0.0f);
  EXPECT_EQ(back(0, 0, 0), im(0, 0, 0));
  EXPECT_NE(err.find("2 non-finite"), std::string::npos) << err;
  EXPECT_NE(err.find("(2, 3, 1)"), std::string::npos) << err;
  EXPECT_NE(err.find("nan.nii"), std::string::npos) << err;
}

TEST(NiftiBadInput, FourDWhereThreeDIsRequired) {
  const auto dir = test::temp_dir();
  Sequence4 s;
  for (int f = 0; f < 3; ++f) {
    s.frames.push_back(test::test_image<float>(f));
    s.times_ms.push_back(10.0 * f);
  }
  write_sequence(s, dir / "s.nii.gz");
  test::expect_input_error([&] { read_image<float>(dir / "s.nii.gz"); }, dir / "s.nii.gz", "dim[4]");
  // A one-frame 4D file is a 3D image.
  Sequence4 one;
  one.frames.push_back(test::test_image<float>(9));
  one.times_ms.push_back(0);
  write_sequence(one, dir / "one.nii");
  EXPECT_EQ(read_image<float>(dir / "one.nii").voxels(), one.frames[0].voxels());
}

TEST(NiftiBadInput, FailedWritesLeaveNothing) {
  const auto dir = test::temp_dir();
  // Missing folder.
  test::expect_input_error([&] { write_image(test::test_image<float>(), dir / "no" / "a.nii"); },
                           dir / "no" / "a.nii", "output");
  // Singular affine.
  Image3<float> flat = test::test_image<float>();
  Mat4 a = flat.affine();
  a.col(2).setZero();
  flat.set_affine(a);
  test::expect_input_error([&] { write_image(flat, dir / "flat.nii.gz"); }, dir / "flat.nii.gz", "affine");
  // Irregular frame times cannot be stored in NIfTI.
  Sequence4 s;
  for (int f = 0; f < 3; ++f) s.frames.push_back(test::test_image<float>(f));
  s.times_ms = {0, 10, 30};
  test::expect_input_error([&] { write_sequence(s, dir / "s.nii"); }, dir / "s.nii", "times_ms");
  // Frames on different grids.
  s.times_ms = {0, 10, 20};
  s.frames[1] = Image3<float>(Vec3i(7, 5, 4), Vec3(1, 1, 1));
  test::expect_input_error([&] { write_sequence(s, dir / "s.nii"); }, dir / "s.nii", "frames");
  // Writing over an existing file that then fails keeps the old file intact.
  const auto keep = small_nii(dir, "keep.nii");
  const auto before = test::read_bytes(keep);
  test::expect_input_error([&] { write_image(flat, keep); }, keep, "affine");
  EXPECT_EQ(test::read_bytes(keep), before);
  EXPECT_EQ(test::files_in(dir), 1u);  // only keep.nii
}

}  // namespace proheart
