// MetaImage (.mha, .mhd + .raw): round trips, files made by Python (compressed, big-endian,
// separate data file), ITK (through elastix, Debian's ITK-based registration tool) reading what
// we write and writing what we read, and bad input.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "image/image_io.h"
#include "test_image_io_support.h"
#include "test_support.h"

namespace proheart {
namespace fs = std::filesystem;

template <class T>
class MetaImageRoundTrip : public ::testing::Test {};
using MetaVoxelTypes = ::testing::Types<std::uint8_t, std::int16_t, std::uint16_t, std::int32_t, float, double>;
TYPED_TEST_SUITE(MetaImageRoundTrip, MetaVoxelTypes);

TYPED_TEST(MetaImageRoundTrip, ValuesDimsAndAffineExact) {
  using T = TypeParam;
  const auto dir = test::temp_dir();
  Image3<T> im = test::test_image<T>(3);
  Mat4 a = im.affine();
  a(0, 3) = 0.1;  // any double survives (printed with 17 digits)
  im.set_affine(a);
  for (const char* name : {"a.mha", "b.mhd"}) {
    write_image(im, dir / name);
    const Image3<T> back = read_image<T>(dir / name);
    EXPECT_EQ(back.dims(), im.dims()) << name;
    EXPECT_LE((back.affine() - im.affine()).cwiseAbs().maxCoeff(), 1e-12) << name << "\n" << back.affine();
    EXPECT_EQ(back.voxels(), im.voxels()) << name;
  }
  EXPECT_TRUE(fs::exists(dir / "b.raw"));
  EXPECT_EQ(test::files_in(dir), 3u);  // a.mha, b.mhd, b.raw: no temporaries
  // NIfTI -> MetaImage -> NIfTI keeps the world frame (the LPS conversion is undone).
  write_image(im, dir / "c.nii");
  const Image3<T> from_nii = read_image<T>(dir / "c.nii");
  write_image(from_nii, dir / "c.mha");
  EXPECT_LE((read_image<T>(dir / "c.mha").affine() - from_nii.affine()).cwiseAbs().maxCoeff(), 1e-12);
}

// MetaImage files written by Python from the MetaIO description: LPS offset and a direction
// matrix listed column by column; zlib-compressed data; big-endian data; a separate data file
// with a HeaderSize to skip.
TEST(MetaImage, ReadsFilesWrittenByPython) {
  const auto dir = test::temp_dir();
  const std::string code = R"(
import numpy as np, zlib
d = ')" + dir.string() + R"('
rng = np.random.default_rng(3)
vox = rng.integers(-1000, 1000, size=(3, 5, 7)).astype('<i2')   # (z, y, x): x fastest on disk
# Direction (LPS) columns: axis i -> D[:, i]; here axis 0 along +y, axis 1 along -x, axis 2 along z.
D = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
sp = np.array([0.5, 2.0, 3.0]); off = np.array([10.0, -20.0, 5.0])
A = np.eye(4); A[:3, :3] = D @ np.diag(sp); A[:3, 3] = off
A[0, :] *= -1; A[1, :] *= -1                       # LPS -> RAS
np.savetxt(d + '/expected.aff', A, fmt='%.17g')
vox.astype('<f8').tofile(d + '/expected.f64')
tm = ' '.join('%g' % x for x in D.T.ravel())        # column by column
head = ('ObjectType = Image\nNDims = 3\nBinaryData = True\nTransformMatrix = %s\n'
        'Offset = 10 -20 5\nElementSpacing = 0.5 2 3\nDimSize = 7 5 3\nElementType = MET_SHORT\n') % tm
z = zlib.compress(vox.tobytes())
open(d + '/zlib.mha', 'wb').write((head + 'CompressedData = True\nCompressedDataSize = %d\nElementDataFile = LOCAL\n' % len(z)).encode() + z)
open(d + '/msb.mha', 'wb').write((head + 'BinaryDataByteOrderMSB = True\nElementDataFile = LOCAL\n').encode() + vox.astype('>i2').tobytes())
open(d + '/data.bin', 'wb').write(b'JUNK' * 4 + vox.tobytes())
open(d + '/split.mhd', 'w').write(head + 'HeaderSize = 16\nElementDataFile = data.bin\n')
open(d + '/tail.mhd', 'w').write(head + 'HeaderSize = -1\nElementDataFile = data.bin\n')
print('ok')
)";
  const auto r = test::run_python(code);
  ASSERT_EQ(r.status, 0) << r.output;
  const std::vector<double> want = test::read_f64(dir / "expected.f64");
  const Mat4 aff = test::read_matrix_txt(dir / "expected.aff");
  for (const char* name : {"zlib.mha", "msb.mha", "split.mhd", "tail.mhd"}) {
    SCOPED_TRACE(name);
    const Image3<double> im = read_image<double>(dir / name);
    EXPECT_EQ(im.dims(), Vec3i(7, 5, 3));
    EXPECT_EQ(im.voxels(), want);
    EXPECT_LE((im.affine() - aff).cwiseAbs().maxCoeff(), 1e-12) << im.affine();
    EXPECT_EQ(static_cast<int>(read_image_info(dir / name).stored_type), static_cast<int>(VoxelType::i16));
  }
}

namespace {
// transformix (Debian's elastix, built on ITK) resamples an image it reads with ITK onto an
// oblique output grid with an identity transform (B-spline order 0 = nearest voxel) and writes
// the result with ITK. Whatever convention transformix uses for its own Direction parameter,
// the file it writes carries the grid it used; Python then predicts every output voxel from
// the input voxels and the two affines, so a wrong direction order or LPS sign on either side
// shows up as mismatched voxels.
test::CommandResult run_transformix(const fs::path& dir, const fs::path& image, const std::string& format,
                                    const Vec3& center_lps) {
  const Mat3 R = Eigen::AngleAxisd(0.4, Vec3(1, 2, 2).normalized()).toRotationMatrix();
  const Vec3 sp(1.1, 1.3, 2.2);
  const Vec3 origin = center_lps - R * sp.asDiagonal() * Vec3(4, 3, 2);
  std::ostringstream tp;
  tp.precision(17);
  tp << "(Transform \"TranslationTransform\")\n(NumberOfParameters 3)\n(TransformParameters 0 0 0)\n"
     << "(InitialTransformParametersFileName \"NoInitialTransform\")\n(HowToCombineTransforms \"Compose\")\n"
     << "(FixedImageDimension 3)\n(MovingImageDimension 3)\n"
     << "(FixedInternalImagePixelType \"float\")\n(MovingInternalImagePixelType \"float\")\n"
     << "(Size 9 7 5)\n(Index 0 0 0)\n(Spacing " << sp.x() << ' ' << sp.y() << ' ' << sp.z() << ")\n"
     << "(Origin " << origin.x() << ' ' << origin.y() << ' ' << origin.z() << ")\n(Direction";
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) tp << ' ' << R(r, c);
  tp << ")\n(UseDirectionCosines \"true\")\n(ResampleInterpolator \"FinalBSplineInterpolator\")\n"
     << "(FinalBSplineInterpolationOrder 0)\n(Resampler \"DefaultResampler\")\n(DefaultPixelValue 0)\n"
     << "(ResultImageFormat \"" << format << "\")\n(ResultImagePixelType \"float\")\n(CompressResultImage \"false\")\n";
  const fs::path out = dir / ("transformix-" + format);
  fs::create_directories(out);
  std::ofstream(out / "tp.txt") << tp.str();
  return test::run("transformix -in '" + image.string() + "' -out '" + out.string() + "' -tp '" +
                   (out / "tp.txt").string() + "'");
}

Vec3 center_lps(const Image3<float>& im) {
  Vec3 c = im.index_to_world(Vec3(3, 2, 1));
  return Vec3(-c.x(), -c.y(), c.z());
}

void dump(const Image3<float>& im, const fs::path& stem) {
  test::write_f64(im, stem.string() + ".f64");
  std::ofstream aff(stem.string() + ".aff");
  aff.precision(17);
  aff << im.affine();
}

// Python: predicts output voxels (nearest input voxel of each output voxel centre) and
// compares; ties and voxels near the input's border are skipped; at least 40 must be checked.
std::string prediction_check(const fs::path& dir, const std::string& out_loader) {
  return R"(
import sys, numpy as np, nibabel as nib
d = ')" + dir.string() + R"('
vin = np.fromfile(d + '/in.f64', dtype='<f8').reshape((7, 5, 3), order='F')
Ain = np.loadtxt(d + '/in.aff')
)" + out_loader + R"(
Minv = np.linalg.inv(Ain) @ Aout
checked = bad = 0
for idx in np.ndindex(vout.shape):
    c = (Minv @ np.array([*idx, 1.0]))[:3]
    frac = np.abs(c - np.round(c))
    if np.any(np.abs(frac - 0.5) < 0.02): continue
    inside = np.all(c > -0.5 + 0.02) and np.all(c < np.array(vin.shape) - 0.5 - 0.02)
    outside = np.any(c < -0.5 - 0.02) or np.any(c > np.array(vin.shape) - 0.5 + 0.02)
    if inside:
        want = vin[tuple(np.round(c).astype(int))]
    elif outside:
        want = 0.0
    else:
        continue
    checked += 1
    if abs(vout[idx] - np.float32(want)) > 0: bad += 1
print('checked', checked, 'bad', bad)
sys.exit(1 if bad or checked < 40 else 0)
)";
}
}  // namespace

// ITK reads our oblique .mha and writes the resampled image as NIfTI, which nibabel reads.
TEST(MetaImage, ItkReadsWhatWeWrite) {
  const auto dir = test::temp_dir();
  const Image3<float> im = test::test_image<float>(5);
  write_image(im, dir / "ours.mha");
  dump(im, dir / "in");
  const auto r = run_transformix(dir, dir / "ours.mha", "nii", center_lps(im));
  ASSERT_EQ(r.status, 0) << r.output.substr(r.output.size() > 3000 ? r.output.size() - 3000 : 0);
  const auto py = test::run_python(prediction_check(
      dir, "out = nib.load(d + '/transformix-nii/result.nii'); Aout = out.affine; vout = np.asarray(out.dataobj, dtype=np.float64)"));
  EXPECT_EQ(py.status, 0) << py.output;
}

// ITK writes an oblique .mha (resampled from a NIfTI we wrote; nibabel checks our NIfTI
// elsewhere); we read it and Python checks our voxels and affine against the prediction.
TEST(MetaImage, WeReadWhatItkWrites) {
  const auto dir = test::temp_dir();
  const Image3<float> im = test::test_image<float>(6);
  write_image(im, dir / "ours.nii");
  dump(im, dir / "in");
  const auto r = run_transformix(dir, dir / "ours.nii", "mha", center_lps(im));
  ASSERT_EQ(r.status, 0) << r.output.substr(r.output.size() > 3000 ? r.output.size() - 3000 : 0);
  const Image3<float> back = read_image<float>(dir / "transformix-mha" / "result.mha");
  ASSERT_EQ(back.dims(), Vec3i(9, 7, 5));
  dump(back, dir / "out");
  const auto py = test::run_python(prediction_check(
      dir, "Aout = np.loadtxt(d + '/out.aff'); vout = np.fromfile(d + '/out.f64', dtype='<f8').reshape((9, 7, 5), order='F')"));
  EXPECT_EQ(py.status, 0) << py.output;
}

namespace {
// A small valid header whose fields a test replaces.
void write_mha(const fs::path& p, const std::string& fields, std::size_t data_bytes) {
  std::ofstream f(p, std::ios::binary);
  f << fields << "ElementDataFile = LOCAL\n" << std::string(data_bytes, '\1');
}
const std::string kGood = "ObjectType = Image\nNDims = 3\nDimSize = 7 5 3\nElementType = MET_SHORT\n";
}  // namespace

TEST(MetaImageBadInput, EachFieldNamed) {
  const auto dir = test::temp_dir();
  const auto p = dir / "x.mha";
  write_mha(p, kGood, 210);
  EXPECT_EQ(read_image<std::int16_t>(p).size(), 105u);  // the good header reads

  test::expect_input_error([&] { read_image<float>(dir / "missing.mha"); }, dir / "missing.mha", "file");
  write_mha(p, "ObjectType = Image\nNDims = 3\nDimSize = 7 5 3\nElementType = MET_COMPLEX\n", 210);
  test::expect_input_error([&] { read_image<float>(p); }, p, "ElementType");
  write_mha(p, "ObjectType = Image\nNDims = 3\nDimSize = 7 5 3\n", 210);
  test::expect_input_error([&] { read_image<float>(p); }, p, "ElementType");
  write_mha(p, "NDims = 3\nDimSize = 7 0 3\nElementType = MET_SHORT\n", 210);
  test::expect_input_error([&] { read_image<float>(p); }, p, "DimSize");
  write_mha(p, "NDims = 3\nDimSize = 7 -5 3\nElementType = MET_SHORT\n", 210);
  test::expect_input_error([&] { read_image<float>(p); }, p, "DimSize");
  write_mha(p, "NDims = 3\nDimSize = 7 5\nElementType = MET_SHORT\n", 210);
  test::expect_input_error([&] { read_image<float>(p); }, p, "DimSize");
  write_mha(p, "NDims = 7\nDimSize = 7 5 3\nElementType = MET_SHORT\n", 210);
  test::expect_input_error([&] { read_image<float>(p); }, p, "NDims");
  write_mha(p, kGood + "ElementSpacing = 1 0 1\n", 210);
  test::expect_input_error([&] { read_image<float>(p); }, p, "ElementSpacing");
  write_mha(p, kGood + "TransformMatrix = 1 0 0 1 0 0 0 0 1\n", 210);
  test::expect_input_error([&] { read_image<float>(p); }, p, "TransformMatrix");
  write_mha(p, "ObjectType = Mesh\nNDims = 3\nDimSize = 7 5 3\nElementType = MET_SHORT\n", 210);
  test::expect_input_error([&] { read_image<float>(p); }, p, "ObjectType");
  // Truncated data, and dims that exceed the file.
  write_mha(p, kGood, 100);
  test::expect_input_error([&] { read_image<float>(p); }, p, "DimSize");
  write_mha(p, "NDims = 3\nDimSize = 70 5 3\nElementType = MET_SHORT\n", 210);
  test::expect_input_error([&] { read_image_info(p); }, p, "DimSize");
  // Overflow and the memory cap, refused from the header alone.
  write_mha(p, "NDims = 4\nDimSize = 4000000000 4000000000 4000000000 4000000000\nElementType = MET_SHORT\n", 210);
  test::expect_input_error([&] { read_image<float>(p); }, p, "DimSize");
  write_mha(p, "NDims = 3\nDimSize = 2000 2000 2000\nElementType = MET_SHORT\n", 210);
  test::expect_input_error([&] { read_image<float>(p); }, p, "DimSize");
  // Missing data file.
  std::ofstream(dir / "y.mhd") << kGood << "ElementDataFile = y.raw\n";
  test::expect_input_error([&] { read_image<float>(dir / "y.mhd"); }, dir / "y.mhd", "ElementDataFile");
  // No ElementDataFile at all.
  std::ofstream(dir / "z.mhd") << kGood;
  test::expect_input_error([&] { read_image<float>(dir / "z.mhd"); }, dir / "z.mhd", "ElementDataFile");
  // A 4D MetaImage where 3D is required.
  write_mha(p, "NDims = 4\nDimSize = 7 5 3 2\nElementType = MET_SHORT\n", 420);
  test::expect_input_error([&] { read_image<float>(p); }, p, "DimSize");
  EXPECT_EQ(read_sequence(p).size(), 2u);
}

TEST(MetaImageBadInput, TruncatedCompressedData) {
  const auto dir = test::temp_dir();
  const std::string code = R"(
import numpy as np, zlib
d = ')" + dir.string() + R"('
vox = np.random.default_rng(1).normal(size=105).astype('<f4')
z = zlib.compress(vox.tobytes())[:200]
open(d + '/cut.mha', 'wb').write(b'NDims = 3\nDimSize = 7 5 3\nElementType = MET_FLOAT\nCompressedData = True\nElementDataFile = LOCAL\n' + z)
)";
  ASSERT_EQ(test::run_python(code).status, 0);
  test::expect_input_error([&] { read_image<float>(dir / "cut.mha"); }, dir / "cut.mha", "data");
}

TEST(MetaImageBadInput, FailedWriteLeavesNothing) {
  const auto dir = test::temp_dir();
  Image3<float> flat = test::test_image<float>();
  Mat4 a = flat.affine();
  a.col(1).setZero();
  flat.set_affine(a);
  test::expect_input_error([&] { write_image(flat, dir / "f.mhd"); }, dir / "f.mhd", "affine");
  test::expect_input_error([&] { write_image(test::test_image<float>(), dir / "no" / "f.mha"); },
                           dir / "no" / "f.mha", "output");
  EXPECT_EQ(test::files_in(dir), 0u);
}

}  // namespace proheart
