// HDF5 images and sequences: round trips of every voxel type, h5py reading what we write and
// writing what we read, and bad input.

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
class Hdf5RoundTrip : public ::testing::Test {};
using H5VoxelTypes = ::testing::Types<std::uint8_t, std::int16_t, std::uint16_t, std::int32_t, float, double>;
TYPED_TEST_SUITE(Hdf5RoundTrip, H5VoxelTypes);

TYPED_TEST(Hdf5RoundTrip, ValuesDimsAndAffineExact) {
  using T = TypeParam;
  const auto dir = test::temp_dir();
  Image3<T> im = test::test_image<T>(4);
  Mat4 a = im.affine();
  a(2, 3) = 0.1;  // any double
  im.set_affine(a);
  write_image(im, dir / "a.h5");
  const Image3<T> back = read_image<T>(dir / "a.h5");
  EXPECT_EQ(back.dims(), im.dims());
  EXPECT_EQ(back.affine(), im.affine());
  EXPECT_EQ(back.voxels(), im.voxels());
  EXPECT_EQ(read_image_info(dir / "a.h5").frames, 1);
  EXPECT_EQ(test::files_in(dir), 1u);
}

TEST(Hdf5, SequenceRoundTripWithIrregularTimes) {
  const auto dir = test::temp_dir();
  Sequence4 s;
  for (int f = 0; f < 3; ++f) s.frames.push_back(test::test_image<float>(30 + f));
  s.times_ms = {0.0, 33.3, 100.25};
  write_sequence(s, dir / "s.h5");
  const Sequence4 b = read_sequence(dir / "s.h5");
  ASSERT_EQ(b.size(), 3u);
  EXPECT_EQ(b.times_ms, s.times_ms);
  for (int f = 0; f < 3; ++f) {
    EXPECT_EQ(b.frames[f].voxels(), s.frames[f].voxels());
    EXPECT_EQ(b.frames[f].affine(), s.frames[f].affine());
  }
  test::expect_input_error([&] { read_image<float>(dir / "s.h5"); }, dir / "s.h5", "/image/data");
}

TEST(Hdf5, H5pyReadsWhatWeWriteAndWeReadWhatH5pyWrites) {
  const auto dir = test::temp_dir();
  const Image3<std::int16_t> im = test::test_image<std::int16_t>(8);
  write_image(im, dir / "ours.h5");
  test::write_f64(im, dir / "ours.f64");
  {
    std::ofstream aff(dir / "ours.aff");
    aff.precision(17);
    aff << im.affine();
  }
  Sequence4 s;
  for (int f = 0; f < 2; ++f) s.frames.push_back(test::test_image<float>(40 + f));
  s.times_ms = {5.0, 17.5};
  write_sequence(s, dir / "seq.h5");
  const std::string code = R"(
import sys, numpy as np, h5py
d = ')" + dir.string() + R"('
bad = 0
with h5py.File(d + '/ours.h5', 'r') as f:
    data = f['/image/data'][()]
    want = np.fromfile(d + '/ours.f64', dtype='<f8').reshape((7, 5, 3), order='F')
    if data.dtype != np.int16 or data.shape != (3, 5, 7): print('shape/dtype', data.shape, data.dtype); bad = 1
    elif not np.array_equal(data.transpose(2, 1, 0).astype(float), want): print('voxels'); bad = 1
    if not np.array_equal(np.asarray(f['/image'].attrs['affine']).reshape(4, 4), np.loadtxt(d + '/ours.aff')): print('affine'); bad = 1
    if list(f['/image'].attrs['dims']) != [7, 5, 3]: print('dims'); bad = 1
with h5py.File(d + '/seq.h5', 'r') as f:
    if f['/image/data'].shape != (2, 3, 5, 7) or list(f['/image/times_ms'][()]) != [5.0, 17.5]: print('seq'); bad = 1
# A file written by h5py: (nz, ny, nx) uint16 with an oblique affine.
rng = np.random.default_rng(2)
vox = rng.integers(0, 60000, size=(3, 5, 7)).astype(np.uint16)
A = np.array([[0.0, -1.5, 0.0, 4.0], [2.0, 0.0, 0.0, -3.0], [0.0, 0.0, 2.5, 1.0], [0, 0, 0, 1.0]])
with h5py.File(d + '/theirs.h5', 'w') as f:
    f.create_dataset('/image/data', data=vox)
    f['/image'].attrs['affine'] = A.ravel()
vox.transpose(2, 1, 0).astype('<f8').ravel(order='F').tofile(d + '/theirs.f64')
np.savetxt(d + '/theirs.aff', A, fmt='%.17g')
print('checked', bad); sys.exit(bad)
)";
  const auto r = test::run_python(code);
  ASSERT_EQ(r.status, 0) << r.output;
  const Image3<std::uint16_t> theirs = read_image<std::uint16_t>(dir / "theirs.h5");
  EXPECT_EQ(theirs.dims(), Vec3i(7, 5, 3));
  EXPECT_EQ(theirs.affine(), test::read_matrix_txt(dir / "theirs.aff"));
  const std::vector<double> want = test::read_f64(dir / "theirs.f64");
  ASSERT_EQ(theirs.size(), want.size());
  for (std::size_t v = 0; v < want.size(); ++v) ASSERT_EQ(theirs[v], want[v]);
}

TEST(Hdf5BadInput, EachCaseNamed) {
  const auto dir = test::temp_dir();
  test::expect_input_error([&] { read_image<float>(dir / "nope.h5"); }, dir / "nope.h5", "file");
  write_image(test::test_image<float>(), dir / "a.h5");
  const auto size = static_cast<std::size_t>(fs::file_size(dir / "a.h5"));
  fs::copy_file(dir / "a.h5", dir / "cut.h5");
  test::truncate_file(dir / "cut.h5", size / 2);
  try {
    read_image<float>(dir / "cut.h5");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), (dir / "cut.h5").string());
  }
  std::ofstream(dir / "text.h5") << "not hdf5";
  test::expect_input_error([&] { read_image<float>(dir / "text.h5"); }, dir / "text.h5", "file");
  const std::string code = R"(
import numpy as np, h5py
d = ')" + dir.string() + R"('
with h5py.File(d + '/noaff.h5', 'w') as f: f.create_dataset('/image/data', data=np.zeros((3, 5, 7), np.float32))
with h5py.File(d + '/rank2.h5', 'w') as f:
    f.create_dataset('/image/data', data=np.zeros((5, 7), np.float32)); f['/image'].attrs['affine'] = np.eye(4).ravel()
with h5py.File(d + '/zero.h5', 'w') as f:
    f.create_dataset('/image/data', data=np.zeros((0, 5, 7), np.float32)); f['/image'].attrs['affine'] = np.eye(4).ravel()
with h5py.File(d + '/complex.h5', 'w') as f:
    f.create_dataset('/image/data', data=np.zeros((3, 5, 7), np.complex64)); f['/image'].attrs['affine'] = np.eye(4).ravel()
with h5py.File(d + '/notimes.h5', 'w') as f:
    f.create_dataset('/image/data', data=np.zeros((2, 3, 5, 7), np.float32)); f['/image'].attrs['affine'] = np.eye(4).ravel()
with h5py.File(d + '/nan.h5', 'w') as f:
    v = np.ones((3, 5, 7), np.float32); v[1, 3, 2] = np.nan
    f.create_dataset('/image/data', data=v); f['/image'].attrs['affine'] = np.eye(4).ravel()
)";
  ASSERT_EQ(test::run_python(code).status, 0);
  test::expect_input_error([&] { read_image<float>(dir / "noaff.h5"); }, dir / "noaff.h5", "/image/affine");
  test::expect_input_error([&] { read_image<float>(dir / "rank2.h5"); }, dir / "rank2.h5", "/image/data");
  test::expect_input_error([&] { read_image<float>(dir / "zero.h5"); }, dir / "zero.h5", "/image/data");
  test::expect_input_error([&] { read_image<float>(dir / "complex.h5"); }, dir / "complex.h5", "/image/data");
  test::expect_input_error([&] { read_sequence(dir / "notimes.h5"); }, dir / "notimes.h5", "/image/times_ms");
  ::testing::internal::CaptureStderr();
  const Image3<float> nan = read_image<float>(dir / "nan.h5");
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(nan(2, 3, 1), 0.0f);
  EXPECT_NE(err.find("(2, 3, 1)"), std::string::npos) << err;
  // A failed write leaves nothing.
  Image3<float> flat = test::test_image<float>();
  Mat4 a = flat.affine();
  a.col(0).setZero();
  flat.set_affine(a);
  const auto before = test::files_in(dir);
  test::expect_input_error([&] { write_image(flat, dir / "flat.h5"); }, dir / "flat.h5", "affine");
  EXPECT_EQ(test::files_in(dir), before);
}

}  // namespace proheart
