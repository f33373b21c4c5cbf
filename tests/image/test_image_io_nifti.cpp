// NIfTI reading and writing: round trips of every voxel type, nibabel reading what we write,
// and our reading of files nibabel writes (oblique, qform-only, sform over qform, scaled,
// NIfTI-2, 4D in seconds).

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
class NiftiRoundTrip : public ::testing::Test {};
using VoxelTypes = ::testing::Types<std::uint8_t, std::int16_t, std::uint16_t, std::int32_t, float, double>;
TYPED_TEST_SUITE(NiftiRoundTrip, VoxelTypes);

TYPED_TEST(NiftiRoundTrip, ValuesDimsAndAffineExact) {
  using T = TypeParam;
  const auto dir = test::temp_dir();
  const Image3<T> im = test::test_image<T>();
  for (const char* name : {"a.nii", "a.nii.gz"}) {
    for (bool n2 : {false, true}) {
      const fs::path p = dir / (std::string(n2 ? "n2_" : "n1_") + name);
      NiftiWriteOptions o;
      o.nifti2 = n2;
      write_image(im, p, o);
      const Image3<T> back = read_image<T>(p);
      EXPECT_EQ(back.dims(), im.dims()) << p;
      EXPECT_EQ(back.affine(), im.affine()) << p;
      EXPECT_EQ(back.voxels(), im.voxels()) << p;
      const ImageInfo info = read_image_info(p);
      EXPECT_EQ(info.affine_source, "sform");
      EXPECT_EQ(info.frames, 1);
      EXPECT_EQ(info.ndim, 3);
      EXPECT_EQ(static_cast<int>(info.stored_type),
                static_cast<int>(std::is_same_v<T, std::uint8_t>    ? VoxelType::u8
                                 : std::is_same_v<T, std::int16_t>  ? VoxelType::i16
                                 : std::is_same_v<T, std::uint16_t> ? VoxelType::u16
                                 : std::is_same_v<T, std::int32_t>  ? VoxelType::i32
                                 : std::is_same_v<T, float>         ? VoxelType::f32
                                                                    : VoxelType::f64));
    }
  }
  // Only the finished files remain: no temporary left beside them.
  EXPECT_EQ(test::files_in(dir), 4u);
}

TEST(Nifti, DoubleAffineExactInNifti2) {
  const auto dir = test::temp_dir();
  Image3<float> im = test::test_image<float>();
  Mat4 a = im.affine();
  a(0, 3) = 0.1;  // not a float32 value
  a(1, 0) += 1e-9;
  im.set_affine(a);
  NiftiWriteOptions o;
  o.nifti2 = true;
  write_image(im, dir / "x.nii", o);
  EXPECT_EQ(read_image<float>(dir / "x.nii").affine(), a);
}

TEST(Nifti, SequenceRoundTrip) {
  const auto dir = test::temp_dir();
  Sequence4 s;
  for (int f = 0; f < 4; ++f) {
    s.frames.push_back(test::test_image<float>(10 + f));
    s.times_ms.push_back(12.5 + 40.0 * f);
  }
  for (const char* name : {"s.nii", "s.nii.gz"}) {
    write_sequence(s, dir / name);
    const Sequence4 b = read_sequence(dir / name);
    ASSERT_EQ(b.size(), 4u);
    EXPECT_EQ(b.times_ms, s.times_ms);
    for (int f = 0; f < 4; ++f) {
      EXPECT_EQ(b.frames[f].voxels(), s.frames[f].voxels());
      EXPECT_EQ(b.frames[f].affine(), s.frames[f].affine());
    }
    const ImageInfo info = read_image_info(dir / name);
    EXPECT_EQ(info.frames, 4);
    EXPECT_EQ(info.ndim, 4);
    EXPECT_DOUBLE_EQ(info.frame_interval_ms, 40.0);
  }
}

// nibabel reads every type we write, in NIfTI-1 and -2, plain and gzipped, and a 4D sequence,
// and gets our voxels (compared with numpy against a float64 dump) and our affine.
TEST(Nifti, NibabelReadsWhatWeWrite) {
  const auto dir = test::temp_dir();
  std::ostringstream list;  // python list of (nifti, reference raw, affine txt, dtype, version)
  list << "[";
  auto add = [&](const auto& im, const std::string& stem, const std::string& dtype) {
    for (const char* ext : {".nii", ".nii.gz"}) {
      for (bool n2 : {false, true}) {
        const std::string name = stem + (n2 ? "_n2" : "_n1") + ext;
        NiftiWriteOptions o;
        o.nifti2 = n2;
        write_image(im, dir / name, o);
        test::write_f64(im, dir / (name + ".f64"));
        std::ofstream aff(dir / (name + ".aff"));
        aff.precision(17);
        aff << im.affine();
        list << "('" << name << "','" << dtype << "'," << (n2 ? 2 : 1) << "),";
      }
    }
  };
  add(test::test_image<std::uint8_t>(), "u8", "uint8");
  add(test::test_image<std::int16_t>(), "i16", "int16");
  add(test::test_image<std::uint16_t>(), "u16", "uint16");
  add(test::test_image<std::int32_t>(), "i32", "int32");
  add(test::test_image<float>(), "f32", "float32");
  add(test::test_image<double>(), "f64", "float64");
  list << "]";
  Sequence4 s;
  for (int f = 0; f < 3; ++f) {
    s.frames.push_back(test::test_image<float>(20 + f));
    s.times_ms.push_back(100.0 + 25.0 * f);
  }
  write_sequence(s, dir / "seq.nii.gz");
  {
    std::ofstream raw(dir / "seq.f64", std::ios::binary);
    for (const auto& fr : s.frames) {
      std::vector<double> v(fr.voxels().begin(), fr.voxels().end());
      raw.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * 8));
    }
  }
  const std::string code = R"(
import sys, numpy as np, nibabel as nib
d = ')" + dir.string() + R"('
bad = 0
for name, dtype, ver in )" + list.str() + R"(:
    img = nib.load(d + '/' + name)
    want = np.fromfile(d + '/' + name + '.f64', dtype='<f8').reshape((7, 5, 3), order='F')
    aff = np.loadtxt(d + '/' + name + '.aff')
    cls = nib.Nifti2Image if ver == 2 else nib.Nifti1Image
    if type(img) is not cls: print(name, 'wrong class', type(img)); bad = 1
    if img.get_data_dtype() != np.dtype(dtype): print(name, 'dtype', img.get_data_dtype()); bad = 1
    data = np.asanyarray(img.dataobj)
    if data.shape != (7, 5, 3) or not np.array_equal(data.astype(np.float64), want): print(name, 'voxels differ'); bad = 1
    if not np.array_equal(img.affine, aff): print(name, 'affine differs', img.affine, aff); bad = 1
    if int(img.header['sform_code']) != 1 or int(img.header['qform_code']) != 1: print(name, 'codes'); bad = 1
    q = img.get_qform()
    if not np.allclose(q, aff, atol=1e-4): print(name, 'qform inconsistent with sform', q); bad = 1
img = nib.load(d + '/seq.nii.gz')
want = np.fromfile(d + '/seq.f64', dtype='<f8').reshape((3, 3, 5, 7)).transpose(3, 2, 1, 0)
if img.shape != (7, 5, 3, 3) or not np.array_equal(img.get_fdata(), want): print('seq voxels', img.shape); bad = 1
if img.header.get_xyzt_units() != ('mm', 'msec') or img.header.get_zooms()[3] != 25.0: print('seq time', img.header.get_xyzt_units(), img.header.get_zooms()); bad = 1
if float(img.header['toffset']) != 100.0: print('toffset', img.header['toffset']); bad = 1
print('checked', bad)
sys.exit(bad)
)";
  const auto r = test::run_python(code);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("checked 0"), std::string::npos) << r.output;
}

// nibabel writes files at test time; we read them and compare with what nibabel itself reads
// (get_fdata and img.affine, dumped as float64 and text).
TEST(Nifti, WeReadWhatNibabelWrites) {
  const auto dir = test::temp_dir();
  const std::string code = R"(
import numpy as np, nibabel as nib
d = ')" + dir.string() + R"('
rng = np.random.default_rng(7)
def rot(ax, ang):
    ax = np.asarray(ax, float); ax /= np.linalg.norm(ax)
    K = np.array([[0, -ax[2], ax[1]], [ax[2], 0, -ax[0]], [-ax[1], ax[0], 0]])
    return np.eye(3) + np.sin(ang) * K + (1 - np.cos(ang)) * K @ K
A = np.eye(4); A[:3, :3] = rot([1, 2, 3], 0.6) @ np.diag([0.9, 1.1, 3.0]); A[:3, 3] = [10.5, -20.25, 33.0]
B = np.eye(4); B[:3, :3] = np.diag([-2.0, 1.5, 4.0]); B[:3, 3] = [1.0, 2.0, 3.0]
def dump(name, img):
    img.to_filename(d + '/' + name)
    back = nib.load(d + '/' + name)
    np.asarray(back.get_fdata(), dtype='<f8').ravel(order='F').tofile(d + '/' + name + '.f64')
    np.savetxt(d + '/' + name + '.aff', back.affine, fmt='%.17g')
    return back
f = rng.normal(size=(7, 5, 3)).astype(np.float32)
# oblique sform (and the matching qform), float32
dump('oblique.nii.gz', nib.Nifti1Image(f, A))
# qform only
img = nib.Nifti1Image(f, None); img.set_qform(A, code=1); img.set_sform(None, code=0)
b = dump('qform_only.nii', img)
assert int(b.header['sform_code']) == 0 and int(b.header['qform_code']) == 1
# sform (code 2) preferred over a different qform (code 1)
img = nib.Nifti1Image(f, None); img.set_qform(A, code=1); img.set_sform(B, code=2)
b = dump('sform_over_qform.nii', img)
assert not np.allclose(b.get_qform(), B)
# scaled int16: slope and intercept applied
raw = rng.integers(-3000, 3000, size=(7, 5, 3)).astype(np.int16)
img = nib.Nifti1Image(raw, B); img.header.set_data_dtype(np.int16)
img.header.set_slope_inter(0.25, -7.5)
hdr = img.header
with open(d + '/scaled.nii', 'wb') as fo:
    hdr.set_data_shape(raw.shape); hdr.set_data_offset(352)
    hdr.write_to(fo); fo.write(b'\0' * (352 - 348)); fo.write(raw.tobytes(order='F'))
b = nib.load(d + '/scaled.nii')
assert b.dataobj.slope == 0.25 and b.dataobj.inter == -7.5
np.asarray(b.get_fdata(), dtype='<f8').ravel(order='F').tofile(d + '/scaled.nii.f64')
np.savetxt(d + '/scaled.nii.aff', b.affine, fmt='%.17g')
# NIfTI-2, float64, oblique
b = dump('nifti2.nii', nib.Nifti2Image(rng.normal(size=(7, 5, 3)), A))
assert b.header['sizeof_hdr'] == 540
# int64 data (nibabel's default for integer arrays)
dump('int64.nii', nib.Nifti1Image(rng.integers(-100, 100, size=(7, 5, 3)).astype(np.int64), B, dtype=np.int64))
# 4D, pixdim[4] in seconds
img = nib.Nifti1Image(rng.normal(size=(7, 5, 3, 4)).astype(np.float32), A)
img.header.set_xyzt_units('mm', 'sec'); img.header.set_zooms(img.header.get_zooms()[:3] + (0.05,))
img.header['toffset'] = 0.2
dump('seconds4d.nii.gz', img)
print('written')
)";
  const auto r = test::run_python(code);
  ASSERT_EQ(r.status, 0) << r.output;

  auto check3d = [&](const std::string& name, const std::string& source) {
    SCOPED_TRACE(name);
    const fs::path p = dir / name;
    const Image3<double> im = read_image<double>(p);
    const std::vector<double> want = test::read_f64(dir / (name + ".f64"));
    const Mat4 aff = test::read_matrix_txt(dir / (name + ".aff"));
    EXPECT_EQ(im.dims(), Vec3i(7, 5, 3));
    EXPECT_EQ(im.voxels(), want);
    EXPECT_LE((im.affine() - aff).cwiseAbs().maxCoeff(), 1e-12) << im.affine() << "\n" << aff;
    EXPECT_EQ(read_image_info(p).affine_source, source);
    // The same through float: exact conversion of the float32 data.
    const Image3<float> fl = read_image<float>(p);
    for (std::size_t v = 0; v < fl.size(); ++v) EXPECT_EQ(fl[v], static_cast<float>(want[v]));
  };
  check3d("oblique.nii.gz", "sform");
  check3d("qform_only.nii", "qform");
  check3d("sform_over_qform.nii", "sform");
  check3d("scaled.nii", "sform");
  check3d("nifti2.nii", "sform");
  check3d("int64.nii", "sform");
  {
    // B is an exact diagonal: the sform must win over the oblique qform exactly.
    const Mat4 aff = read_image<float>(dir / "sform_over_qform.nii").affine();
    EXPECT_EQ(aff(0, 0), -2.0);
    EXPECT_EQ(aff(2, 2), 4.0);
    EXPECT_EQ(aff(0, 1), 0.0);
  }
  {
    const ImageInfo info = read_image_info(dir / "scaled.nii");
    EXPECT_EQ(static_cast<int>(info.stored_type), static_cast<int>(VoxelType::f32));
    // Scaled values 0.25 k - 7.5 are not integers: reading as int16 rounds; in range.
    const Image3<std::int16_t> i16 = read_image<std::int16_t>(dir / "scaled.nii");
    const std::vector<double> want = test::read_f64(dir / "scaled.nii.f64");
    for (std::size_t v = 0; v < i16.size(); ++v) EXPECT_EQ(i16[v], static_cast<std::int16_t>(std::nearbyint(want[v])));
  }
  {
    const fs::path p = dir / "seconds4d.nii.gz";
    const ImageInfo info = read_image_info(p);
    EXPECT_EQ(info.frames, 4);
    EXPECT_EQ(info.ndim, 4);
    EXPECT_NEAR(info.frame_interval_ms, 50.0, 1e-4);  // pixdim[4] is float32 0.05 s
    const Sequence4 s = read_sequence(p);
    ASSERT_EQ(s.size(), 4u);
    for (int f = 0; f < 4; ++f) EXPECT_NEAR(s.times_ms[f], 200.0 + 50.0 * f, 1e-3);
    const std::vector<double> want = test::read_f64(dir / "seconds4d.nii.gz.f64");  // x fastest, then frames
    const Mat4 aff = test::read_matrix_txt(dir / "seconds4d.nii.gz.aff");
    const std::size_t n = 7 * 5 * 3;
    for (int f = 0; f < 4; ++f) {
      EXPECT_LE((s.frames[f].affine() - aff).cwiseAbs().maxCoeff(), 1e-12);
      for (std::size_t v = 0; v < n; ++v) ASSERT_EQ(s.frames[f][v], static_cast<float>(want[f * n + v]));
    }
  }
}

}  // namespace proheart
