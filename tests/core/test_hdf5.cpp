// HDF5 wrapper: round trips of every element type, h5py as the independent reader and writer,
// and the errors for missing, mistyped, out-of-range and damaged data.

#include "core/hdf5.h"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>

#include <unistd.h>

#include "core/atomic_file.h"
#include "core/types.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

template <class T>
std::vector<T> ramp(std::size_t n, double scale) {
  std::vector<T> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<T>(static_cast<double>(i % 97) * scale);
  return v;
}

template <class T>
void roundtrip_type(h5::File& f, const std::string& path, double scale) {
  const std::vector<std::uint64_t> dims{3, 4, 5};
  const auto v = ramp<T>(60, scale);
  f.write(path, v, dims);
  std::vector<std::uint64_t> got_dims;
  EXPECT_EQ(f.read<T>(path, &got_dims), v) << path;
  EXPECT_EQ(got_dims, dims);
}

TEST(Hdf5, RoundTripEveryTypeAndH5pyAgrees) {
  const fs::path p = test::temp_dir() / "types.h5";
  {
    h5::File f = h5::File::create(p);
    roundtrip_type<double>(f, "/t/float64", 0.25);
    roundtrip_type<float>(f, "/t/float32", 0.5);
    roundtrip_type<std::int32_t>(f, "/t/int32", -1000.0);
    roundtrip_type<std::int64_t>(f, "/t/int64", 1e12);
    roundtrip_type<std::uint8_t>(f, "/t/uint8", 2.0);
    roundtrip_type<std::int16_t>(f, "/t/int16", -300.0);
    roundtrip_type<std::uint16_t>(f, "/t/uint16", 600.0);
    f.close();
  }
  // h5py: dtype, shape and the values (sum of i%97*scale over 60 values).
  const auto r = test::run_python(R"(
import h5py, numpy as np
f = h5py.File(')" + p.string() + R"(', 'r')
scales = dict(float64=0.25, float32=0.5, int32=-1000, int64=1e12, uint8=2, int16=-300, uint16=600)
for name, s in scales.items():
    d = f['t'][name]
    assert d.dtype == np.dtype(name), (name, d.dtype)
    assert d.shape == (3, 4, 5), d.shape
    want = (np.arange(60) % 97 * s).astype(name).reshape(3, 4, 5)
    assert np.array_equal(d[...], want), name
print('ok')
)");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("ok"), std::string::npos) << r.output;
}

TEST(Hdf5, ReadsWhatH5pyWritesWithConversions) {
  const fs::path p = test::temp_dir() / "py.h5";
  const auto r = test::run_python(R"(
import h5py, numpy as np
with h5py.File(')" + p.string() + R"(', 'w') as f:
    f['a/b/pts'] = np.arange(12, dtype='<f4').reshape(4, 3) * 1.5
    f['a/b/pts'].attrs['units'] = 'mm'
    f['a/b/pts'].attrs['spacing'] = np.array([0.5, 0.25, 2.0])
    f.attrs['count'] = np.int32(7)
    f.attrs['fixed'] = np.string_(b'fixed-length')
    f['big'] = np.array([1, 2, 3_000_000_000], dtype='<i8')
    f['u16'] = np.array([1, 65535], dtype='<u2')
    f['be'] = np.arange(6, dtype='>f8').reshape(2, 3)
    f.create_dataset('gz', data=np.arange(1000, dtype='<i4'), compression='gzip', chunks=(100,))
)");
  ASSERT_EQ(r.status, 0) << r.output;
  h5::File f = h5::File::open(p);
  const auto pts = f.read_matrix<double, 3>("/a/b/pts");
  ASSERT_EQ(pts.rows(), 4);
  EXPECT_DOUBLE_EQ(pts(3, 2), 11 * 1.5);
  EXPECT_EQ(f.info("/a/b/pts").dtype, h5::DType::float32);
  EXPECT_EQ(f.read_string_attribute("/a/b/pts", "units"), "mm");
  EXPECT_EQ(f.read_double_array_attribute("/a/b/pts", "spacing"), (std::vector<double>{0.5, 0.25, 2.0}));
  EXPECT_EQ(f.read_int_attribute("/", "count"), 7);
  EXPECT_DOUBLE_EQ(f.read_double_attribute("/", "count"), 7.0);
  EXPECT_EQ(f.read_string_attribute("/", "fixed"), "fixed-length");
  EXPECT_EQ(f.read<std::int64_t>("/big")[2], 3000000000LL);
  EXPECT_EQ(f.read<std::int32_t>("/u16")[1], 65535);  // widening is exact
  const auto be = f.read_matrix<double>("/be", 2, 3);
  EXPECT_DOUBLE_EQ(be(1, 2), 5.0);
  const auto gz = f.read_vector<std::int32_t>("/gz", 1000);
  EXPECT_EQ(gz[999], 999);
  const auto rows = f.read_rows<std::int32_t>("/gz", 500, 3);
  EXPECT_EQ(rows, (std::vector<std::int32_t>{500, 501, 502}));
  EXPECT_TRUE(f.exists("/a/b/pts"));
  EXPECT_TRUE(f.is_group("/a/b"));
  EXPECT_FALSE(f.is_group("/a/b/pts"));
  EXPECT_TRUE(f.is_dataset("/a/b/pts"));
  EXPECT_FALSE(f.exists("/a/x/pts"));
  EXPECT_FALSE(f.exists("/a/b/pts/deeper"));
  EXPECT_EQ(f.members("/"), (std::vector<std::string>{"a", "be", "big", "gz", "u16"}));
  EXPECT_EQ(f.attribute_names("/"), (std::vector<std::string>{"count", "fixed"}));

  // Values that do not fit, and floats into integers, are errors naming the dataset.
  try {
    f.read<std::int32_t>("/big");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/big"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("3000000000"), std::string::npos) << e.what();
  }
  EXPECT_THROW(f.read<std::int16_t>("/u16"), InputError);
  EXPECT_THROW(f.read<std::int32_t>("/be"), InputError);
}

TEST(Hdf5, EigenMatricesGzipAndAttributes) {
  const fs::path target = test::temp_dir() / "m.h5";
  Points P(1000, 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i) P.row(i) << i * 0.1, -i * 0.2, i * i * 1e-3;
  Eigen::MatrixXi colmajor(5, 2);
  colmajor << 1, 2, 3, 4, 5, 6, 7, 8, 9, 10;
  {
    AtomicFile out(target);
    h5::File f = h5::File::create(out.temp_path(), target);
    EXPECT_EQ(f.name(), target.string());
    f.write_matrix("/mesh/points", P, {.gzip_level = 6, .chunk = {}});
    f.write_matrix("/ints", colmajor);
    f.write_attribute("/", "format", "proheart-test");
    f.write_attribute("/", "format", std::string("proheart-test-2"));  // replaces
    f.write_attribute("/mesh", "scale", 2.5);
    f.write_attribute("/mesh", "dims", std::vector<std::int64_t>{3, 4});
    f.write_attribute("/mesh/points", "json", std::string(R"({"é": "ü"})"));
    std::vector<double> scalar{42.0};
    f.write("/scalar", scalar.data(), {});
    f.close();
    EXPECT_FALSE(fs::exists(target));
    out.commit();
  }
  h5::File f = h5::File::open(target);
  EXPECT_EQ(f.read_matrix<double>("/mesh/points", -1, 3), P);
  EXPECT_EQ((f.read_matrix<int, 2>("/ints")), colmajor);
  EXPECT_EQ(f.read_string_attribute("/", "format"), "proheart-test-2");
  EXPECT_DOUBLE_EQ(f.read_double_attribute("/mesh", "scale"), 2.5);
  EXPECT_EQ(f.read_int_array_attribute("/mesh", "dims"), (std::vector<std::int64_t>{3, 4}));
  EXPECT_EQ(f.read_string_attribute("/mesh/points", "json"), R"({"é": "ü"})");
  EXPECT_TRUE(f.info("/scalar").dims.empty());
  EXPECT_EQ(f.read<double>("/scalar"), std::vector<double>{42.0});

  const auto r = test::run_python(R"(
import h5py, numpy as np, json
f = h5py.File(')" + target.string() + R"(', 'r')
d = f['mesh/points']
assert d.compression == 'gzip' and d.chunks is not None, (d.compression, d.chunks)
assert d.shape == (1000, 3) and abs(d[999, 2] - 999*999e-3) < 1e-12
assert f['ints'][4, 1] == 10 and f['ints'][0, 1] == 2
assert f.attrs['format'] == 'proheart-test-2'
assert json.loads(f['mesh/points'].attrs['json'])['é'] == 'ü'
assert list(f['mesh'].attrs['dims']) == [3, 4]
print('ok')
)");
  EXPECT_EQ(r.status, 0) << r.output;
}

TEST(Hdf5, ShapeErrorsNameFileAndDataset) {
  const fs::path p = test::temp_dir() / "model.h5";
  {
    h5::File f = h5::File::create(p);
    f.write_matrix("/mesh/points", Eigen::MatrixXd::Zero(10, 2));
    f.close();
  }
  h5::File f = h5::File::open(p);
  try {
    f.read_matrix<double, 3>("/mesh/points");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), p.string());
    EXPECT_EQ(e.field(), "/mesh/points");
    EXPECT_NE(std::string(e.what()).find("expected a 2-D float64 dataset N×3, got 10×2"), std::string::npos)
        << e.what();
  }
  try {
    f.read<double>("/mesh/tets");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "/mesh/tets");
    EXPECT_NE(std::string(e.what()).find("missing dataset"), std::string::npos) << e.what();
  }
  EXPECT_THROW(f.read<double>("/mesh"), InputError);  // a group
  EXPECT_THROW(f.read_vector<double>("/mesh/points"), InputError);
  EXPECT_THROW(f.read_string_attribute("/", "nothing"), InputError);
  EXPECT_THROW(f.members("/mesh/points"), InputError);
}

TEST(Hdf5, DamagedFilesAreInputErrors) {
  const fs::path d = test::temp_dir();
  EXPECT_THROW(h5::File::open(d / "absent.h5"), InputError);
  { std::ofstream(d / "text.h5") << "this is not HDF5\n"; }
  try {
    h5::File::open(d / "text.h5");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not an HDF5 file"), std::string::npos) << e.what();
  }
  // A real file cut in half.
  const fs::path full = d / "full.h5";
  {
    h5::File f = h5::File::create(full);
    f.write("/data", ramp<double>(20000, 1.0), {20000});
    f.close();
  }
  const auto size = fs::file_size(full);
  fs::copy_file(full, d / "cut.h5");
  fs::resize_file(d / "cut.h5", size / 2);
  bool threw = false;
  try {
    h5::File f = h5::File::open(d / "cut.h5");
    f.read<double>("/data");
  } catch (const InputError& e) {
    threw = true;
    EXPECT_NE(std::string(e.what()).find("cut.h5"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(threw);
  EXPECT_TRUE(h5::is_hdf5_file(full));
  EXPECT_FALSE(h5::is_hdf5_file(d / "text.h5"));
}

template <class F>
void expect_input_error(F&& f, const fs::path& file, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no InputError for " << file << " (" << needle << ")";
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find(file.string()), std::string::npos) << w;
    EXPECT_NE(w.find(needle), std::string::npos) << "want '" << needle << "' in: " << w;
  }
}

// A header can declare any shape: 2^40 x 3 /mesh/points was std::bad_alloc (exit 1). Every
// declared size is checked against the memory cap and the bytes the file holds first.
TEST(Hdf5, DeclaredSizesAreCheckedBeforeAllocating) {
  const fs::path p = test::temp_dir() / "huge.h5";
  const auto r = test::run_python(R"(
import h5py, numpy as np
with h5py.File(')" + p.string() + R"(', 'w', libver='latest') as f:
    f.create_dataset('huge_chunked', shape=(2**40, 3), dtype='<f8', chunks=(1024, 3))
    f.create_dataset('huge_contiguous', shape=(2**40, 3), dtype='<f8')
    f.create_dataset('unwritten', shape=(1000, 3), dtype='<f8')
    f.create_dataset('sparse', shape=(100000, 3), dtype='<f8', chunks=(100, 3), compression='gzip')
    f['sparse'][0:100] = 1.0
    f['ok'] = np.arange(30.0).reshape(10, 3)
    f.attrs['many'] = np.zeros(2_000_000)
)");
  ASSERT_EQ(r.status, 0) << r.output;
  const h5::File f = h5::File::open(p);
  expect_input_error([&] { f.read_matrix<double, 3>("/huge_chunked"); }, p,
                           "/huge_chunked: declares 1099511627776×3 float64 values, more than the limit of");
  expect_input_error([&] { f.read<double>("/huge_contiguous"); }, p, "/huge_contiguous: declares");
  expect_input_error([&] { f.read_rows<double>("/huge_contiguous", 0, 2); }, p,
                           "/huge_contiguous: declares 1099511627776×3 float64 (26388279066624 bytes) but stores 0");
  expect_input_error([&] { f.read_matrix<double, 3>("/unwritten"); }, p, "/unwritten: declares 1000×3 float64 (24000 bytes) but stores 0");
  expect_input_error([&] { f.read_matrix<double, 3>("/sparse"); }, p, "but its chunks hold");
  expect_input_error([&] { f.read_double_array_attribute("/", "many"); }, p,
                           "/@many: declares 2000000 elements, more than the 1048576 an attribute may hold");
  // Shapes are refused from the header, before the data are read.
  expect_input_error([&] { f.read_matrix<double, 4>("/ok"); }, p, "/ok: expected a 2-D float64 dataset N×4, got 10×3");
  EXPECT_EQ((f.read_matrix<double, 3>("/ok")(9, 2)), 29.0);
  EXPECT_EQ(f.read_rows<double>("/ok", 8, 2).at(5), 29.0);
  expect_input_error([&] { f.read_rows<double>("/ok", std::uint64_t{1} << 63, std::uint64_t{1} << 63); }, p, "out of range");
}

// libhdf5 trusts the file's B-trees and heaps; what it cannot survive is contained: the read
// runs first in a forked child, and a crash, a loop or an error there is an InputError here.
TEST(Hdf5, CheckInChildContainsCrashesLoopsAndErrors) {
  const fs::path p = test::temp_dir() / "some.h5";
  { std::ofstream(p) << "x"; }
  expect_input_error([&] { h5::check_in_child(p, [] { std::raise(SIGSEGV); }); }, p,
                           "damaged HDF5 file: libhdf5 crashed reading it (signal 11, SIGSEGV");
  expect_input_error([&] { h5::check_in_child(p, [] { std::abort(); }); }, p, "signal 6, SIGABRT");
  ::setenv("PROHEART_HDF5_CHECK_SECONDS", "1", 1);
  const auto t0 = std::chrono::steady_clock::now();
  expect_input_error([&] { h5::check_in_child(p, [] { for (;;) asm volatile(""); }); }, p,
                           "did not finish reading it within 1 s");
  expect_input_error([&] { h5::check_in_child(p, [] { for (;;) ::pause(); }); }, p, "did not finish");
  ::unsetenv("PROHEART_HDF5_CHECK_SECONDS");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0);
  // An InputError in the child comes back with its file, field and message.
  try {
    h5::check_in_child(p, [] { throw InputError("a.h5", "/mesh/points", "point 3 is odd"); });
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "a.h5");
    EXPECT_EQ(e.field(), "/mesh/points");
    EXPECT_STREQ(e.what(), "a.h5: /mesh/points: point 3 is odd");
  }
  // Success returns; the child's side effects stay in the child.
  int touched = 0;
  h5::check_in_child(p, [&] { touched = 1; });
  EXPECT_EQ(touched, 0);
}

}  // namespace
}  // namespace proheart
