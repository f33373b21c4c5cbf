// Hostile image headers: absurd geometry (an .mhd ElementSpacing of 1e150 or a NIfTI-2 sform of
// 1e200 made the consumers run unbounded or die of SIGFPE), HeaderSize = 1e30, a damaged gzip
// stream (reported as "truncated voxel data: 18446744073709551615 of ... bytes"), /dev/zero
// as a data file (reported as "does not exist"). Each is an InputError naming the file and the
// field, with the right reason.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/bounds.h"
#include "image/image_io.h"
#include "test_image_io_support.h"
#include "test_support.h"

namespace proheart {
namespace fs = std::filesystem;

namespace {

void write_mha(const fs::path& p, const std::string& fields, std::size_t data_bytes) {
  std::ofstream f(p, std::ios::binary);
  f << fields << "ElementDataFile = LOCAL\n" << std::string(data_bytes, '\1');
}
const std::string kGood = "ObjectType = Image\nNDims = 3\nDimSize = 7 5 3\nElementType = MET_SHORT\n";

template <class F>
void expect_message(F&& f, const fs::path& file, const std::string& field, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no InputError for " << file << " field " << field;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file.string()) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(ImageAbsurd, MetaImageSpacingOriginAndHeaderSize) {
  const auto dir = test::temp_dir();
  const auto p = dir / "x.mha";
  write_mha(p, kGood + "ElementSpacing = 1 1e150 1\n", 210);
  expect_message([&] { read_image<float>(p); }, p, "ElementSpacing", "spacing 1e+150 mm: expected 1e-06 to 10000 mm");
  write_mha(p, kGood + "ElementSpacing = 1 1e-9 1\n", 210);
  expect_message([&] { read_image_info(p); }, p, "ElementSpacing", "spacing 1e-09 mm");
  write_mha(p, kGood + "Offset = 0 1e300 0\n", 210);
  expect_message([&] { read_image<float>(p); }, p, "Offset", "origin 1e+300 mm");
  // A direction matrix that scales the axes: the affine's column lengths are the spacings.
  write_mha(p, kGood + "TransformMatrix = 1e9 0 0 0 1 0 0 0 1\n", 210);
  expect_message([&] { read_image<float>(p); }, p, "ElementSpacing/Offset/TransformMatrix", "voxel spacing 1e+09 mm along axis 0");
  // HeaderSize beyond the data file (was accepted: a 1e30-byte skip).
  { std::ofstream(dir / "d.raw", std::ios::binary) << std::string(210, '\1'); }
  std::ofstream(dir / "h.mhd") << kGood << "HeaderSize = 1e30\nElementDataFile = d.raw\n";
  expect_message([&] { read_image<float>(dir / "h.mhd"); }, dir / "h.mhd", "HeaderSize", "1e+30 bytes to skip, but d.raw holds only 210");
  // The bounds themselves read.
  write_mha(p, kGood + "ElementSpacing = 1e-6 1e4 1\nOffset = -1e6 0 1e6\n", 210);
  EXPECT_NEAR(read_image_info(p).geometry.spacing().y(), 1e4, 1e-9);
}

TEST(ImageAbsurd, DevZeroAsADataFileIsNotAMissingFile) {
  const auto dir = test::temp_dir();
  std::ofstream(dir / "z.mhd") << kGood << "ElementDataFile = /dev/zero\n";
  expect_message([&] { read_image<float>(dir / "z.mhd"); }, dir / "z.mhd", "ElementDataFile",
                 "the data file /dev/zero is not a regular file (a device, pipe or folder)");
  std::ofstream(dir / "m.mhd") << kGood << "ElementDataFile = missing.raw\n";
  expect_message([&] { read_image<float>(dir / "m.mhd"); }, dir / "m.mhd", "ElementDataFile", "does not exist");
}

TEST(ImageAbsurd, Nifti2SformOf1e200) {
  const auto dir = test::temp_dir();
  const auto r = test::run_python(R"(
import nibabel as nib, numpy as np
d = ')" + dir.string() + R"('
for name, a in (('huge', np.diag([1e200, 1.0, 1.0, 1.0])), ('far', np.array([[1.0, 0, 0, 1e200], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])),
                ('ok', np.diag([1.5, 1.5, 2.0, 1.0]))):
    im = nib.Nifti2Image(np.zeros((4, 3, 2), np.int16), a)
    im.set_sform(a, code=1)
    im.set_qform(None, code=0)
    nib.save(im, d + '/' + name + '.nii')
)");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_message([&] { read_image<float>(dir / "huge.nii"); }, dir / "huge.nii", "sform", "voxel spacing 1e+200 mm along axis 0");
  expect_message([&] { read_image_info(dir / "far.nii"); }, dir / "far.nii", "sform", "origin coordinate 1e+200 mm");
  EXPECT_NEAR(read_image_info(dir / "ok.nii").geometry.spacing().z(), 2.0, 1e-12);
}

TEST(ImageAbsurd, DamagedGzipIsCorruptNotTruncated) {
  const auto dir = test::temp_dir();
  Image3<float> im(Vec3i(20, 20, 20), Vec3(1, 1, 1));
  for (std::size_t v = 0; v < im.size(); ++v) im[v] = static_cast<float>(v % 17);
  const auto p = dir / "a.nii.gz";
  write_image(im, p);
  auto bytes = test::read_bytes(p);
  // The gzip trailer is CRC32 then ISIZE: flip the CRC.
  bytes[bytes.size() - 8] = static_cast<char>(bytes[bytes.size() - 8] ^ 0xFF);
  test::write_bytes(p, bytes);
  expect_message([&] { read_image<float>(p); }, p, "data", "corrupt compressed data");
  try {
    read_image<float>(p);
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find("18446744073709551615"), std::string::npos) << e.what();
  }
}

}  // namespace proheart
