#pragma once
// A small RAII wrapper over the HDF5 C library. No HDF5 type appears here: objects are named by
// their path inside the file ("/mesh/points"), data go in and out as std::vector or Eigen
// matrices in row-major order (the order HDF5, h5py and numpy use), and every HDF5 failure
// becomes an InputError naming the file and the dataset or attribute path.
//
// Writing a file atomically:
//
//   AtomicFile out(path);
//   {
//     h5::File f = h5::File::create(out.temp_path(), path);   // errors name `path`
//     f.write_matrix("/mesh/points", mesh.points);            // N×3 float64
//     f.write_attribute("/", "format", std::string("proheart-heart-model"));
//     f.close();                                               // flushes; may throw
//   }
//   out.commit();
//
// Reading:
//
//   h5::File f = h5::File::open(path);
//   Points P = f.read_matrix<double, 3>("/mesh/points");       // checks 2-D, 3 columns
//   std::vector<std::uint64_t> dims;
//   std::vector<float> v = f.read<float>("/image/data", &dims); // any rank, converted to float
//
// Element types: double, float, std::int32_t, std::int64_t, std::uint8_t, std::int16_t,
// std::uint16_t. Values are stored in the file with the C++ type given (little-endian native).
// Reading converts: into a floating type from any numeric dataset; into an integer type only
// from an integer dataset, and values outside the target range are an InputError.
//
// Not thread-safe per File object; separate File objects may be used from separate threads
// (Debian's HDF5 is built thread-safe, which serialises the calls).

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "core/error.h"

namespace proheart::h5 {

/// Element type of a dataset or attribute as stored in the file.
enum class DType { float64, float32, int8, uint8, int16, uint16, int32, uint32, int64, uint64, string, other };

/// "float64", "int32", ...
const char* dtype_name(DType t);

/// Shape and element type of a dataset.
struct DatasetInfo {
  std::vector<std::uint64_t> dims;  ///< row-major extent, slowest first; empty for a scalar
  DType dtype = DType::other;
  std::uint64_t size() const;       ///< product of dims (1 for a scalar)
};

/// Storage options for a new dataset.
struct WriteOptions {
  /// 0 = contiguous, no compression; 1..9 = gzip (deflate) level, chunked storage.
  int gzip_level = 0;
  /// Chunk extent per dimension when compressing; empty = chosen automatically (whole trailing
  /// dimensions, about 256 KiB per chunk). Ignored when gzip_level is 0.
  std::vector<std::uint64_t> chunk;
};

/// An open HDF5 file. Movable, not copyable; closed by the destructor (errors then ignored) or
/// by close() (errors thrown).
class File {
 public:
  /// Opens an existing file for reading (or for reading and writing).
  static File open(const std::filesystem::path& path, bool writable = false);
  /// Creates (truncates) `write_path`. `display_name` is the name errors use, typically the
  /// final path when `write_path` is AtomicFile::temp_path(); empty = write_path.
  static File create(const std::filesystem::path& write_path,
                     const std::filesystem::path& display_name = {});

  File(File&& other) noexcept;
  File& operator=(File&& other) noexcept;
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  ~File();

  /// Flushes and closes; further use throws. Throws InputError if HDF5 fails to write.
  void close();
  /// Flushes buffered data to disk (the file stays open).
  void flush();
  bool is_open() const { return id_ >= 0; }
  /// The name used in error messages.
  const std::string& name() const { return name_; }

  // ---- structure ------------------------------------------------------------------------
  /// True if every component of `path` exists ("/a/b/c"; "/" always exists).
  bool exists(const std::string& path) const;
  bool is_group(const std::string& path) const;
  bool is_dataset(const std::string& path) const;
  /// Creates a group and any missing parents; no-op if it exists.
  void create_group(const std::string& path);
  /// Names (not paths) of the members of a group, sorted.
  std::vector<std::string> members(const std::string& group_path = "/") const;
  /// Removes a link (dataset or group) if it exists. (HDF5 does not reclaim the space.)
  void remove(const std::string& path);

  // ---- datasets -------------------------------------------------------------------------
  /// Shape and type of a dataset; InputError "missing dataset" if absent.
  DatasetInfo info(const std::string& path) const;

  /// Writes `data` (row-major, prod(dims) elements) as a new dataset, creating parent groups.
  /// An existing dataset of that name is replaced. dims may be empty for a scalar.
  template <class T>
  void write(const std::string& path, const T* data, const std::vector<std::uint64_t>& dims,
             const WriteOptions& opts = {});
  template <class T>
  void write(const std::string& path, const std::vector<T>& data,
             const std::vector<std::uint64_t>& dims, const WriteOptions& opts = {}) {
    PROHEART_REQUIRE(product(dims) == data.size(), name_, path,
                     "internal: " << data.size() << " values for dims of size " << product(dims));
    write(path, data.data(), dims, opts);
  }
  /// A 1-D dataset.
  template <class T>
  void write_vector(const std::string& path, const std::vector<T>& data, const WriteOptions& opts = {}) {
    write(path, data.data(), {static_cast<std::uint64_t>(data.size())}, opts);
  }
  /// A 2-D dataset rows×cols from any Eigen matrix (copied to row-major if needed).
  template <class Derived>
  void write_matrix(const std::string& path, const Eigen::MatrixBase<Derived>& m,
                    const WriteOptions& opts = {}) {
    using T = typename Derived::Scalar;
    const Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = m;
    write(path, rm.data(),
          {static_cast<std::uint64_t>(rm.rows()), static_cast<std::uint64_t>(rm.cols())}, opts);
  }

  /// Reads a whole dataset of any rank, converted to T (see the conversion rules above).
  /// `dims` (optional) receives its shape. InputError if missing or not convertible.
  template <class T>
  std::vector<T> read(const std::string& path, std::vector<std::uint64_t>* dims = nullptr) const;
  /// Reads rows [first, first+count) along the first dimension of a dataset of rank >= 1.
  template <class T>
  std::vector<T> read_rows(const std::string& path, std::uint64_t first, std::uint64_t count,
                           std::vector<std::uint64_t>* dims = nullptr) const;
  /// Reads a 1-D dataset; `expected_size` (if given) must match.
  template <class T>
  std::vector<T> read_vector(const std::string& path,
                             std::optional<std::uint64_t> expected_size = std::nullopt) const {
    std::vector<std::uint64_t> d = info(path).dims;  // shape first, then allocate
    PROHEART_REQUIRE(d.size() == 1, name_, path,
                     "expected a 1-D " << type_name<T>() << " dataset, got rank " << d.size());
    PROHEART_REQUIRE(!expected_size || d[0] == *expected_size, name_, path,
                     "expected " << *expected_size << " values, got " << d[0]);
    return read<T>(path, &d);
  }
  /// Reads a 2-D dataset into a row-major matrix. `Cols` fixes the column count at compile
  /// time (Eigen::Dynamic = any, or `cols` >= 0 to require one); `rows` >= 0 requires a row count.
  /// Errors read e.g. "model.h5: /mesh/points: expected a 2-D float64 dataset N×3, got 10×2".
  template <class T, int Cols = Eigen::Dynamic>
  Eigen::Matrix<T, Eigen::Dynamic, Cols, Eigen::RowMajor> read_matrix(
      const std::string& path, Eigen::Index rows = -1, Eigen::Index cols = -1) const {
    if (Cols != Eigen::Dynamic) cols = Cols;
    // The shape is checked from the header, before anything is allocated.
    std::vector<std::uint64_t> d = info(path).dims;
    auto shape = [&] {
      std::string s;
      for (std::size_t i = 0; i < d.size(); ++i) s += (i ? "×" : "") + std::to_string(d[i]);
      return d.empty() ? std::string("a scalar") : s;
    };
    const std::string want = std::string("expected a 2-D ") + type_name<T>() + " dataset " +
                             (rows >= 0 ? std::to_string(rows) : "N") + "×" +
                             (cols >= 0 ? std::to_string(cols) : "K") + ", got ";
    PROHEART_REQUIRE(d.size() == 2, name_, path, want << shape());
    PROHEART_REQUIRE(cols < 0 || d[1] == static_cast<std::uint64_t>(cols), name_, path, want << shape());
    PROHEART_REQUIRE(rows < 0 || d[0] == static_cast<std::uint64_t>(rows), name_, path, want << shape());
    std::vector<T> v = read<T>(path, &d);
    Eigen::Matrix<T, Eigen::Dynamic, Cols, Eigen::RowMajor> m(static_cast<Eigen::Index>(d[0]),
                                                              static_cast<Eigen::Index>(d[1]));
    std::copy(v.begin(), v.end(), m.data());
    return m;
  }

  // ---- attributes -----------------------------------------------------------------------
  // Attributes hang on an object: a group or dataset path ("/" for the file itself). Strings
  // are stored as scalar variable-length UTF-8 strings; numbers as scalars or 1-D arrays.
  bool has_attribute(const std::string& object, const std::string& name) const;
  std::vector<std::string> attribute_names(const std::string& object) const;
  /// Writes (replaces) an attribute.
  void write_attribute(const std::string& object, const std::string& name, const std::string& value);
  void write_attribute(const std::string& object, const std::string& name, const char* value) {
    write_attribute(object, name, std::string(value));
  }
  void write_attribute(const std::string& object, const std::string& name, double value);
  void write_attribute(const std::string& object, const std::string& name, std::int64_t value);
  void write_attribute(const std::string& object, const std::string& name, int value) {
    write_attribute(object, name, static_cast<std::int64_t>(value));
  }
  void write_attribute(const std::string& object, const std::string& name,
                       const std::vector<double>& values);
  void write_attribute(const std::string& object, const std::string& name,
                       const std::vector<std::int64_t>& values);
  /// Reads a string attribute (fixed- or variable-length); InputError if absent or not a string.
  std::string read_string_attribute(const std::string& object, const std::string& name) const;
  /// Reads a numeric scalar attribute (or a 1-element array).
  double read_double_attribute(const std::string& object, const std::string& name) const;
  std::int64_t read_int_attribute(const std::string& object, const std::string& name) const;
  /// Reads a numeric attribute of any size as a flat list.
  std::vector<double> read_double_array_attribute(const std::string& object,
                                                  const std::string& name) const;
  std::vector<std::int64_t> read_int_array_attribute(const std::string& object,
                                                     const std::string& name) const;

  /// "float64", "int32", ... for the supported element types.
  template <class T>
  static constexpr const char* type_name() {
    if constexpr (std::is_same_v<T, double>) return "float64";
    else if constexpr (std::is_same_v<T, float>) return "float32";
    else if constexpr (std::is_same_v<T, std::int8_t>) return "int8";
    else if constexpr (std::is_same_v<T, std::uint8_t>) return "uint8";
    else if constexpr (std::is_same_v<T, std::int16_t>) return "int16";
    else if constexpr (std::is_same_v<T, std::uint16_t>) return "uint16";
    else if constexpr (std::is_same_v<T, std::int32_t>) return "int32";
    else if constexpr (std::is_same_v<T, std::uint32_t>) return "uint32";
    else if constexpr (std::is_same_v<T, std::int64_t>) return "int64";
    else if constexpr (std::is_same_v<T, std::uint64_t>) return "uint64";
    else static_assert(sizeof(T) == 0, "unsupported HDF5 element type");
  }

 private:
  File(std::int64_t id, std::string name) : id_(id), name_(std::move(name)) {}
  static std::uint64_t product(const std::vector<std::uint64_t>& d) {
    std::uint64_t n = 1;
    for (auto x : d) n *= x;
    return n;
  }
  std::int64_t id_ = -1;  // hid_t
  std::string name_;
};

/// True if `path` starts with the HDF5 signature (without opening it with HDF5).
bool is_hdf5_file(const std::filesystem::path& path);

/// The most bytes one dataset read may allocate: half the physical memory, at least 1 GiB
/// (PROHEART_MAX_READ_MB overrides it). A dataset that declares more is an InputError before
/// anything is allocated, as is one that declares more than the file can hold.
std::uint64_t max_read_bytes();

/// Contains libhdf5 on damaged files. libhdf5 trusts the file's internal structures (object
/// headers, B-trees, local and global heaps): some corruptions make it segfault or loop
/// forever, and no check from outside can rule that out. `read` (which reads `file` through
/// this wrapper, exactly as the caller is about to) is first run in a forked child with a CPU
/// and memory limit and its output discarded:
///   - the child crashed (a signal) or ran out of time: InputError(file) "damaged HDF5 file";
///   - it threw an InputError: the same InputError is thrown here (file, field, message);
///   - it succeeded: returns, and the caller reads the file again in this process: libhdf5
///     is deterministic, so the same calls on the same bytes do the same thing.
/// The time limit is 60 s + 1 s per 5 MB of file (PROHEART_HDF5_CHECK_SECONDS overrides it).
/// Inside the child (nested calls) and where fork fails, `read` is not run and this returns.
/// `kind` and `library` name the format and the library in the messages: GDCM's DICOM parser
/// (Debian builds it with its assertions on) is contained the same way (lib/image/dicom_io.cpp).
void check_in_child(const std::filesystem::path& file, const std::function<void()>& read,
                    const std::string& kind = "HDF5 file", const std::string& library = "libhdf5");

}  // namespace proheart::h5
