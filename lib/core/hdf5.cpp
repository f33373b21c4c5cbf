#include "core/hdf5.h"

#include <hdf5.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <sstream>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>

namespace proheart::h5 {
static_assert(sizeof(hid_t) == sizeof(std::int64_t), "hid_t must be 64-bit (HDF5 >= 1.10)");

namespace {

// HDF5 prints its error stack to stderr unless told not to; the setting is per thread in a
// thread-safe build, so every entry point calls this.
void quiet() {
  thread_local bool done = false;
  if (!done) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    done = true;
  }
}

// The innermost HDF5 error description, then the stack is cleared.
std::string hdf5_detail() {
  std::string msg;
  auto cb = [](unsigned n, const H5E_error2_t* e, void* data) -> herr_t {
    auto* s = static_cast<std::string*>(data);
    if (n == 0 && e->desc) *s = e->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, cb, &msg);
  H5Eclear2(H5E_DEFAULT);
  return msg.empty() ? std::string() : " (HDF5: " + msg + ")";
}

// Owns one HDF5 identifier of any kind.
class Id {
 public:
  Id() = default;
  explicit Id(hid_t id) : id_(id) {}
  Id(Id&& o) noexcept : id_(o.id_) { o.id_ = -1; }
  Id& operator=(Id&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      o.id_ = -1;
    }
    return *this;
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  ~Id() { reset(); }
  void reset() {
    if (id_ >= 0) H5Idec_ref(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
};

template <class T>
hid_t native_type();
template <> hid_t native_type<double>() { return H5T_NATIVE_DOUBLE; }
template <> hid_t native_type<float>() { return H5T_NATIVE_FLOAT; }
template <> hid_t native_type<std::int8_t>() { return H5T_NATIVE_INT8; }
template <> hid_t native_type<std::uint8_t>() { return H5T_NATIVE_UINT8; }
template <> hid_t native_type<std::int16_t>() { return H5T_NATIVE_INT16; }
template <> hid_t native_type<std::uint16_t>() { return H5T_NATIVE_UINT16; }
template <> hid_t native_type<std::int32_t>() { return H5T_NATIVE_INT32; }
template <> hid_t native_type<std::uint32_t>() { return H5T_NATIVE_UINT32; }
template <> hid_t native_type<std::int64_t>() { return H5T_NATIVE_INT64; }
template <> hid_t native_type<std::uint64_t>() { return H5T_NATIVE_UINT64; }

DType classify(hid_t type) {
  const H5T_class_t c = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  if (c == H5T_FLOAT) return size == 8 ? DType::float64 : size == 4 ? DType::float32 : DType::other;
  if (c == H5T_STRING) return DType::string;
  if (c != H5T_INTEGER) return DType::other;
  const bool sign = H5Tget_sign(type) == H5T_SGN_2;
  switch (size) {
    case 1: return sign ? DType::int8 : DType::uint8;
    case 2: return sign ? DType::int16 : DType::uint16;
    case 4: return sign ? DType::int32 : DType::uint32;
    case 8: return sign ? DType::int64 : DType::uint64;
    default: return DType::other;
  }
}

bool is_integer(DType t) {
  return t != DType::float64 && t != DType::float32 && t != DType::string && t != DType::other;
}
bool is_signed(DType t) {
  return t == DType::int8 || t == DType::int16 || t == DType::int32 || t == DType::int64;
}
std::size_t dtype_size(DType t) {
  switch (t) {
    case DType::int8: case DType::uint8: return 1;
    case DType::int16: case DType::uint16: return 2;
    case DType::int32: case DType::uint32: case DType::float32: return 4;
    default: return 8;
  }
}

std::string shape_string(const std::vector<std::uint64_t>& d) {
  if (d.empty()) return "scalar";
  std::string s;
  for (std::size_t i = 0; i < d.size(); ++i) s += (i ? "×" : "") + std::to_string(d[i]);
  return s;
}

std::vector<std::uint64_t> space_dims(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> d(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
  return {d.begin(), d.end()};
}

std::string attr_field(const std::string& object, const std::string& name) {
  return object == "/" ? "/@" + name : object + "@" + name;
}

}  // namespace

const char* dtype_name(DType t) {
  switch (t) {
    case DType::float64: return "float64";
    case DType::float32: return "float32";
    case DType::int8: return "int8";
    case DType::uint8: return "uint8";
    case DType::int16: return "int16";
    case DType::uint16: return "uint16";
    case DType::int32: return "int32";
    case DType::uint32: return "uint32";
    case DType::int64: return "int64";
    case DType::uint64: return "uint64";
    case DType::string: return "string";
    default: return "unsupported type";
  }
}

std::uint64_t DatasetInfo::size() const {
  std::uint64_t n = 1;
  for (auto d : dims) n *= d;
  return n;
}


bool is_hdf5_file(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  char sig[8] = {};
  if (!f.read(sig, 8)) return false;
  return std::memcmp(sig, "\x89HDF\r\n\x1a\n", 8) == 0;
}

// ---- File lifetime -----------------------------------------------------------------------

File File::open(const std::filesystem::path& path, bool writable) {
  quiet();
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(name, "", "cannot open: no such file");
  const hid_t id = H5Fopen(name.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) {
    const std::string detail = hdf5_detail();
    throw InputError(name, "", std::string(is_hdf5_file(path) ? "cannot open the HDF5 file (truncated or damaged?)"
                                                               : "not an HDF5 file") + detail);
  }
  return File(id, name);
}

File File::create(const std::filesystem::path& write_path, const std::filesystem::path& display_name) {
  quiet();
  const std::string name = display_name.empty() ? write_path.string() : display_name.string();
  const hid_t id = H5Fcreate(write_path.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (id < 0) throw InputError(name, "", "cannot create the HDF5 file" + hdf5_detail());
  return File(id, name);
}

File::File(File&& o) noexcept : id_(o.id_), name_(std::move(o.name_)) { o.id_ = -1; }

File& File::operator=(File&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0) H5Fclose(id_);
    id_ = o.id_;
    name_ = std::move(o.name_);
    o.id_ = -1;
  }
  return *this;
}

File::~File() {
  if (id_ >= 0) {
    quiet();
    H5Fclose(id_);
    H5Eclear2(H5E_DEFAULT);
  }
}

void File::close() {
  if (id_ < 0) return;
  quiet();
  const herr_t a = H5Fflush(id_, H5F_SCOPE_LOCAL);
  const herr_t b = H5Fclose(id_);
  id_ = -1;
  if (a < 0 || b < 0) throw InputError(name_, "", "cannot write the HDF5 file" + hdf5_detail());
}

void File::flush() {
  PROHEART_REQUIRE(id_ >= 0, name_, "", "internal: file is closed");
  quiet();
  if (H5Fflush(id_, H5F_SCOPE_LOCAL) < 0)
    throw InputError(name_, "", "cannot flush the HDF5 file" + hdf5_detail());
}

// ---- structure ---------------------------------------------------------------------------

bool File::exists(const std::string& path) const {
  PROHEART_REQUIRE(id_ >= 0, name_, path, "internal: file is closed");
  quiet();
  if (path.empty() || path == "/") return true;
  std::string prefix;
  std::size_t pos = path[0] == '/' ? 1 : 0;
  while (pos <= path.size()) {
    std::size_t next = path.find('/', pos);
    if (next == std::string::npos) next = path.size();
    if (next > pos) {
      prefix.push_back('/');
      prefix.append(path, pos, next - pos);
      const htri_t e = H5Lexists(id_, prefix.c_str(), H5P_DEFAULT);
      if (e <= 0) {
        H5Eclear2(H5E_DEFAULT);
        return false;
      }
      // The link must resolve to an object (a dangling soft link does not count).
      const htri_t o = H5Oexists_by_name(id_, prefix.c_str(), H5P_DEFAULT);
      if (o <= 0) {
        H5Eclear2(H5E_DEFAULT);
        return false;
      }
    }
    pos = next + 1;
  }
  return true;
}

namespace {
H5I_type_t object_kind(hid_t file, const std::string& path) {
  const hid_t o = H5Oopen(file, path.c_str(), H5P_DEFAULT);
  if (o < 0) {
    H5Eclear2(H5E_DEFAULT);
    return H5I_BADID;
  }
  const H5I_type_t t = H5Iget_type(o);
  H5Oclose(o);
  return t;
}
}  // namespace

bool File::is_group(const std::string& path) const {
  return exists(path) && object_kind(id_, path.empty() ? "/" : path) == H5I_GROUP;
}

bool File::is_dataset(const std::string& path) const {
  return exists(path) && object_kind(id_, path) == H5I_DATASET;
}

void File::create_group(const std::string& path) {
  if (is_group(path)) return;
  PROHEART_REQUIRE(!exists(path), name_, path, "cannot create a group: a dataset of that name exists");
  Id lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Id g(H5Gcreate2(id_, path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!g.ok()) throw InputError(name_, path, "cannot create the group" + hdf5_detail());
}

std::vector<std::string> File::members(const std::string& group_path) const {
  PROHEART_REQUIRE(is_group(group_path), name_, group_path, "missing group");
  Id g(H5Gopen2(id_, group_path.empty() ? "/" : group_path.c_str(), H5P_DEFAULT));
  if (!g.ok()) throw InputError(name_, group_path, "cannot open the group" + hdf5_detail());
  std::vector<std::string> names;
  auto cb = [](hid_t, const char* n, const H5L_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(n);
    return 0;
  };
  hsize_t idx = 0;
  if (H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, cb, &names) < 0)
    throw InputError(name_, group_path, "cannot list the group" + hdf5_detail());
  std::sort(names.begin(), names.end());
  return names;
}

void File::remove(const std::string& path) {
  if (!exists(path)) return;
  if (H5Ldelete(id_, path.c_str(), H5P_DEFAULT) < 0)
    throw InputError(name_, path, "cannot remove" + hdf5_detail());
}

// ---- datasets ----------------------------------------------------------------------------

DatasetInfo File::info(const std::string& path) const {
  PROHEART_REQUIRE(exists(path), name_, path, "missing dataset");
  PROHEART_REQUIRE(is_dataset(path), name_, path, "expected a dataset, found a group");
  Id d(H5Dopen2(id_, path.c_str(), H5P_DEFAULT));
  if (!d.ok()) throw InputError(name_, path, "cannot open the dataset" + hdf5_detail());
  Id space(H5Dget_space(d.get()));
  Id type(H5Dget_type(d.get()));
  if (!space.ok() || !type.ok()) throw InputError(name_, path, "cannot read the dataset header" + hdf5_detail());
  DatasetInfo info;
  info.dims = space_dims(space.get());
  info.dtype = classify(type.get());
  return info;
}

template <class T>
void File::write(const std::string& path, const T* data, const std::vector<std::uint64_t>& dims,
                 const WriteOptions& opts) {
  PROHEART_REQUIRE(id_ >= 0, name_, path, "internal: file is closed");
  quiet();
  PROHEART_REQUIRE(opts.gzip_level >= 0 && opts.gzip_level <= 9, name_, path,
                   "gzip level must be 0..9, got " << opts.gzip_level);
  if (exists(path)) remove(path);
  const std::vector<hsize_t> hd(dims.begin(), dims.end());
  Id space(dims.empty() ? H5Screate(H5S_SCALAR)
                        : H5Screate_simple(static_cast<int>(hd.size()), hd.data(), nullptr));
  if (!space.ok()) throw InputError(name_, path, "cannot create the dataspace " + shape_string(dims) + hdf5_detail());
  const std::uint64_t n = product(dims);
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (opts.gzip_level > 0 && !dims.empty() && n > 0) {
    std::vector<hsize_t> chunk(hd.size());
    if (!opts.chunk.empty()) {
      PROHEART_REQUIRE(opts.chunk.size() == dims.size(), name_, path,
                       "chunk rank " << opts.chunk.size() << " differs from the dataset rank " << dims.size());
      for (std::size_t i = 0; i < hd.size(); ++i) chunk[i] = std::clamp<hsize_t>(opts.chunk[i], 1, hd[i]);
    } else {
      // Whole trailing dimensions while they fit in ~256 KiB, then a part of the next one.
      const hsize_t target = std::max<hsize_t>(1, (256 * 1024) / sizeof(T));
      hsize_t prod = 1;
      bool full = true;
      for (std::size_t k = hd.size(); k-- > 0;) {
        if (!full) {
          chunk[k] = 1;
        } else if (prod * hd[k] <= target) {
          chunk[k] = hd[k];
          prod *= hd[k];
        } else {
          chunk[k] = std::max<hsize_t>(1, target / prod);
          full = false;
        }
      }
    }
    if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0)
      throw InputError(name_, path, "this HDF5 library has no gzip (deflate) filter");
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_shuffle(dcpl.get());
    H5Pset_deflate(dcpl.get(), static_cast<unsigned>(opts.gzip_level));
  }
  Id lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Id d(H5Dcreate2(id_, path.c_str(), native_type<T>(), space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT));
  if (!d.ok()) throw InputError(name_, path, "cannot create the dataset" + hdf5_detail());
  if (n > 0 && H5Dwrite(d.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw InputError(name_, path, "cannot write the dataset" + hdf5_detail());
}

namespace {

// Can every value of `stored` be represented by integer type T?
template <class T>
bool integer_fits(DType stored) {
  constexpr bool t_signed = std::is_signed_v<T>;
  const std::size_t s = dtype_size(stored);
  if (is_signed(stored)) return t_signed && s <= sizeof(T);
  return t_signed ? s < sizeof(T) : s <= sizeof(T);
}

// Reads the selection `fspace` (nullptr = all) of dataset `d` into T, applying the conversion
// rules of the header. `count` is the number of selected elements.
template <class T>
std::vector<T> read_selection(const std::string& file, const std::string& path, hid_t d,
                              hid_t mspace, hid_t fspace, std::uint64_t count) {
  Id type(H5Dget_type(d));
  const DType stored = classify(type.get());
  if (stored == DType::string || stored == DType::other)
    throw InputError(file, path, std::string("expected a numeric dataset of ") + File::type_name<T>() +
                                     ", got " + dtype_name(stored));
  std::vector<T> out(count);
  if (count == 0) return out;
  if constexpr (std::is_floating_point_v<T>) {
    if (H5Dread(d, native_type<T>(), mspace, fspace, H5P_DEFAULT, out.data()) < 0)
      throw InputError(file, path, "cannot read the dataset (truncated file?)" + hdf5_detail());
  } else {
    if (!is_integer(stored))
      throw InputError(file, path, std::string("expected an integer dataset (") + File::type_name<T>() +
                                       "), got " + dtype_name(stored));
    if (integer_fits<T>(stored)) {
      if (H5Dread(d, native_type<T>(), mspace, fspace, H5P_DEFAULT, out.data()) < 0)
        throw InputError(file, path, "cannot read the dataset (truncated file?)" + hdf5_detail());
    } else if (stored == DType::uint64) {
      std::vector<std::uint64_t> wide(count);
      if (H5Dread(d, H5T_NATIVE_UINT64, mspace, fspace, H5P_DEFAULT, wide.data()) < 0)
        throw InputError(file, path, "cannot read the dataset (truncated file?)" + hdf5_detail());
      for (std::uint64_t i = 0; i < count; ++i) {
        if (wide[i] > static_cast<std::uint64_t>(std::numeric_limits<T>::max()))
          throw InputError(file, path, "value " + std::to_string(wide[i]) + " at index " + std::to_string(i) +
                                           " does not fit in " + File::type_name<T>());
        out[i] = static_cast<T>(wide[i]);
      }
    } else {
      std::vector<std::int64_t> wide(count);
      if (H5Dread(d, H5T_NATIVE_INT64, mspace, fspace, H5P_DEFAULT, wide.data()) < 0)
        throw InputError(file, path, "cannot read the dataset (truncated file?)" + hdf5_detail());
      for (std::uint64_t i = 0; i < count; ++i) {
        const std::int64_t v = wide[i];
        const bool fits = std::is_signed_v<T>
                              ? v >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
                                    v <= static_cast<std::int64_t>(std::numeric_limits<T>::max())
                              : v >= 0 && static_cast<std::uint64_t>(v) <=
                                              static_cast<std::uint64_t>(std::numeric_limits<T>::max());
        if (!fits)
          throw InputError(file, path, "value " + std::to_string(v) + " at index " + std::to_string(i) +
                                           " does not fit in " + File::type_name<T>());
        out[i] = static_cast<T>(v);
      }
    }
  }
  return out;
}

// Refuses what libhdf5 would otherwise read blindly, before anything is allocated: storage in
// other files (external, virtual), filters other than deflate/shuffle/fletcher32, a selection
// of `selected` elements beyond max_read_bytes(), and a dataset that declares more data than
// the file holds (contiguous: its extent past the end of the file; chunked: more than the
// stored chunks can expand to, deflate expanding at most ~1032:1).
void check_storage(const std::string& file, const std::string& path, hid_t fid, hid_t d,
                   const DatasetInfo& inf, std::uint64_t selected, std::size_t mem_elem_size) {
  Id type(H5Dget_type(d));
  if (!type.ok()) throw InputError(file, path, "cannot read the dataset type" + hdf5_detail());
  const std::uint64_t esz = std::max<std::uint64_t>(1, H5Tget_size(type.get()));
  std::uint64_t n = 1;
  bool overflow = false;
  for (std::uint64_t x : inf.dims) {
    if (x != 0 && n > std::numeric_limits<std::uint64_t>::max() / x) overflow = true;
    else n *= x;
  }
  const std::uint64_t w = std::max<std::uint64_t>(esz, mem_elem_size);
  const std::uint64_t cap = max_read_bytes();
  if (overflow || n > std::numeric_limits<std::uint64_t>::max() / esz || selected > cap / w)
    throw InputError(file, path, "declares " + shape_string(inf.dims) + " " + dtype_name(inf.dtype) +
                                     " values, more than the limit of " + std::to_string(cap) +
                                     " bytes per read (damaged or absurd header)");
  Id dcpl(H5Dget_create_plist(d));
  if (!dcpl.ok()) throw InputError(file, path, "cannot read the dataset storage" + hdf5_detail());
  const H5D_layout_t layout = H5Pget_layout(dcpl.get());
  if (layout != H5D_COMPACT && layout != H5D_CONTIGUOUS && layout != H5D_CHUNKED)
    throw InputError(file, path, "unsupported storage layout (virtual or unknown); expected compact, contiguous or chunked");
  if (H5Pget_external_count(dcpl.get()) != 0)
    throw InputError(file, path, "external storage (data in other files) is not supported");
  const int nf = H5Pget_nfilters(dcpl.get());
  if (nf < 0) throw InputError(file, path, "cannot read the dataset filters" + hdf5_detail());
  bool deflate = false;
  for (int i = 0; i < nf; ++i) {
    unsigned flags = 0, config = 0;
    std::size_t nelem = 0;
    char fname[64] = {};
    const H5Z_filter_t id = H5Pget_filter2(dcpl.get(), static_cast<unsigned>(i), &flags, &nelem, nullptr,
                                           sizeof fname, fname, &config);
    if (id == H5Z_FILTER_DEFLATE) deflate = true;
    else if (id != H5Z_FILTER_SHUFFLE && id != H5Z_FILTER_FLETCHER32)
      throw InputError(file, path, "unsupported filter " + std::to_string(id) +
                                       " (expected deflate, shuffle or fletcher32)");
  }
  if (n == 0) return;
  const std::uint64_t need = n * esz;
  const std::uint64_t fsize = [&] {
    hsize_t s = 0;
    return H5Fget_filesize(fid, &s) < 0 ? std::uint64_t{0} : static_cast<std::uint64_t>(s);
  }();
  const std::uint64_t stored = H5Dget_storage_size(d);
  H5Eclear2(H5E_DEFAULT);
  const std::string declared = "declares " + shape_string(inf.dims) + " " + dtype_name(inf.dtype) + " (" +
                               std::to_string(need) + " bytes)";
  if (layout == H5D_CONTIGUOUS) {
    const haddr_t off = H5Dget_offset(d);
    H5Eclear2(H5E_DEFAULT);
    if (off == HADDR_UNDEF || stored < need)
      throw InputError(file, path, declared + " but stores " + std::to_string(off == HADDR_UNDEF ? 0 : stored) +
                                       " (truncated or damaged)");
    if (off > fsize || need > fsize - off)
      throw InputError(file, path, declared + " at byte " + std::to_string(off) + ", past the end of the " +
                                       std::to_string(fsize) + "-byte file (truncated or damaged)");
  } else if (layout == H5D_COMPACT) {
    if (stored < need)
      throw InputError(file, path, declared + " but stores " + std::to_string(stored) + " (damaged)");
  } else {
    if (stored > fsize)
      throw InputError(file, path, "claims " + std::to_string(stored) + " bytes of chunks in a " +
                                       std::to_string(fsize) + "-byte file (truncated or damaged)");
    const std::uint64_t ratio = deflate ? 1100 : 1;
    if (stored == 0 || need / ratio > stored)
      throw InputError(file, path, declared + " but its chunks hold " + std::to_string(stored) +
                                       " bytes (truncated or damaged)");
  }
}

}  // namespace

std::uint64_t max_read_bytes() {
  if (const char* e = std::getenv("PROHEART_MAX_READ_MB")) {
    char* end = nullptr;
    const double mb = std::strtod(e, &end);
    if (end != e && mb > 0) return static_cast<std::uint64_t>(mb * 1024 * 1024);
  }
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  const std::uint64_t phys = pages > 0 && page > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page) : 0;
  return std::max<std::uint64_t>(std::uint64_t{1} << 30, phys / 2);
}

template <class T>
std::vector<T> File::read(const std::string& path, std::vector<std::uint64_t>* dims) const {
  const DatasetInfo inf = info(path);
  Id d(H5Dopen2(id_, path.c_str(), H5P_DEFAULT));
  if (!d.ok()) throw InputError(name_, path, "cannot open the dataset" + hdf5_detail());
  {
    std::uint64_t n = 1;
    for (auto x : inf.dims) n = x == 0 || n <= std::numeric_limits<std::uint64_t>::max() / x ? n * x : std::numeric_limits<std::uint64_t>::max();
    check_storage(name_, path, id_, d.get(), inf, n, sizeof(T));
  }
  if (dims) *dims = inf.dims;
  return read_selection<T>(name_, path, d.get(), H5S_ALL, H5S_ALL, inf.size());
}

template <class T>
std::vector<T> File::read_rows(const std::string& path, std::uint64_t first, std::uint64_t count,
                               std::vector<std::uint64_t>* dims) const {
  const DatasetInfo inf = info(path);
  PROHEART_REQUIRE(!inf.dims.empty(), name_, path, "expected a dataset of rank >= 1, got a scalar");
  PROHEART_REQUIRE(count <= inf.dims[0] && first <= inf.dims[0] - count, name_, path,
                   "rows " << first << ".." << first + count << " out of range: the dataset has "
                           << inf.dims[0] << " rows");
  Id d(H5Dopen2(id_, path.c_str(), H5P_DEFAULT));
  if (!d.ok()) throw InputError(name_, path, "cannot open the dataset" + hdf5_detail());
  std::vector<hsize_t> start(inf.dims.size(), 0), cnt(inf.dims.begin(), inf.dims.end());
  start[0] = first;
  cnt[0] = count;
  std::vector<std::uint64_t> out_dims(cnt.begin(), cnt.end());
  {
    std::uint64_t n = 1;
    for (auto x : out_dims) n = x == 0 || n <= std::numeric_limits<std::uint64_t>::max() / x ? n * x : std::numeric_limits<std::uint64_t>::max();
    check_storage(name_, path, id_, d.get(), inf, n, sizeof(T));
  }
  if (dims) *dims = out_dims;
  if (count == 0) return {};
  Id fspace(H5Dget_space(d.get()));
  if (H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, cnt.data(), nullptr) < 0)
    throw InputError(name_, path, "cannot select rows" + hdf5_detail());
  Id mspace(H5Screate_simple(static_cast<int>(cnt.size()), cnt.data(), nullptr));
  return read_selection<T>(name_, path, d.get(), mspace.get(), fspace.get(), product(out_dims));
}

#define PROHEART_H5_INSTANTIATE(T)                                                                \
  template void File::write<T>(const std::string&, const T*, const std::vector<std::uint64_t>&,    \
                               const WriteOptions&);                                              \
  template std::vector<T> File::read<T>(const std::string&, std::vector<std::uint64_t>*) const;   \
  template std::vector<T> File::read_rows<T>(const std::string&, std::uint64_t, std::uint64_t,    \
                                             std::vector<std::uint64_t>*) const;
PROHEART_H5_INSTANTIATE(double)
PROHEART_H5_INSTANTIATE(float)
PROHEART_H5_INSTANTIATE(std::int8_t)
PROHEART_H5_INSTANTIATE(std::uint8_t)
PROHEART_H5_INSTANTIATE(std::int16_t)
PROHEART_H5_INSTANTIATE(std::uint16_t)
PROHEART_H5_INSTANTIATE(std::int32_t)
PROHEART_H5_INSTANTIATE(std::uint32_t)
PROHEART_H5_INSTANTIATE(std::int64_t)
PROHEART_H5_INSTANTIATE(std::uint64_t)
#undef PROHEART_H5_INSTANTIATE

// ---- attributes --------------------------------------------------------------------------

bool File::has_attribute(const std::string& object, const std::string& name) const {
  if (!exists(object)) return false;
  const htri_t e = H5Aexists_by_name(id_, object.c_str(), name.c_str(), H5P_DEFAULT);
  if (e < 0) H5Eclear2(H5E_DEFAULT);
  return e > 0;
}

std::vector<std::string> File::attribute_names(const std::string& object) const {
  PROHEART_REQUIRE(exists(object), name_, object, "missing object");
  Id o(H5Oopen(id_, object.c_str(), H5P_DEFAULT));
  if (!o.ok()) throw InputError(name_, object, "cannot open" + hdf5_detail());
  std::vector<std::string> names;
  auto cb = [](hid_t, const char* n, const H5A_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(n);
    return 0;
  };
  hsize_t idx = 0;
  if (H5Aiterate2(o.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, cb, &names) < 0)
    throw InputError(name_, object, "cannot list the attributes" + hdf5_detail());
  std::sort(names.begin(), names.end());
  return names;
}

namespace {

// Creates (replacing) attribute `name` on `object` with `type` and `space`, writes `buf`.
void put_attribute(hid_t file, const std::string& fname, const std::string& object,
                   const std::string& name, hid_t type, hid_t space, hid_t mem_type, const void* buf) {
  const std::string field = attr_field(object, name);
  const htri_t e = H5Aexists_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT);
  if (e < 0) throw InputError(fname, field, "cannot reach the object" + hdf5_detail());
  if (e > 0 && H5Adelete_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT) < 0)
    throw InputError(fname, field, "cannot replace the attribute" + hdf5_detail());
  Id a(H5Acreate_by_name(file, object.c_str(), name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT,
                         H5P_DEFAULT));
  if (!a.ok()) throw InputError(fname, field, "cannot create the attribute" + hdf5_detail());
  if (H5Awrite(a.get(), mem_type, buf) < 0)
    throw InputError(fname, field, "cannot write the attribute" + hdf5_detail());
}

// Element count of an attribute's dataspace, refused beyond kMaxAttributeElements (attributes
// are small metadata; a damaged header can declare anything).
constexpr std::int64_t kMaxAttributeElements = 1 << 20;
std::size_t attribute_elements(hid_t a, const std::string& fname, const std::string& field) {
  Id space(H5Aget_space(a));
  const hssize_t n = space.ok() ? H5Sget_simple_extent_npoints(space.get()) : -1;
  if (n < 0) throw InputError(fname, field, "cannot read the attribute's shape" + hdf5_detail());
  if (n > kMaxAttributeElements)
    throw InputError(fname, field, "declares " + std::to_string(n) + " elements, more than the " +
                                       std::to_string(kMaxAttributeElements) + " an attribute may hold (damaged?)");
  return static_cast<std::size_t>(n);
}

Id open_attribute(hid_t file, const std::string& fname, const std::string& object,
                  const std::string& name) {
  const std::string field = attr_field(object, name);
  const htri_t e = H5Aexists_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT);
  if (e <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw InputError(fname, field, "missing attribute");
  }
  Id a(H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT));
  if (!a.ok()) throw InputError(fname, field, "cannot open the attribute" + hdf5_detail());
  return a;
}

}  // namespace

void File::write_attribute(const std::string& object, const std::string& name, const std::string& value) {
  quiet();
  if (object != "/" && !exists(object)) create_group(object);
  Id type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  Id space(H5Screate(H5S_SCALAR));
  const char* p = value.c_str();
  put_attribute(id_, name_, object, name, type.get(), space.get(), type.get(), &p);
}

void File::write_attribute(const std::string& object, const std::string& name, double value) {
  write_attribute(object, name, std::vector<double>{value});
}

void File::write_attribute(const std::string& object, const std::string& name, std::int64_t value) {
  write_attribute(object, name, std::vector<std::int64_t>{value});
}

void File::write_attribute(const std::string& object, const std::string& name,
                           const std::vector<double>& values) {
  quiet();
  if (object != "/" && !exists(object)) create_group(object);
  const hsize_t n = values.size();
  Id space(n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr));
  put_attribute(id_, name_, object, name, H5T_NATIVE_DOUBLE, space.get(), H5T_NATIVE_DOUBLE, values.data());
}

void File::write_attribute(const std::string& object, const std::string& name,
                           const std::vector<std::int64_t>& values) {
  quiet();
  if (object != "/" && !exists(object)) create_group(object);
  const hsize_t n = values.size();
  Id space(n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr));
  put_attribute(id_, name_, object, name, H5T_NATIVE_INT64, space.get(), H5T_NATIVE_INT64, values.data());
}

std::string File::read_string_attribute(const std::string& object, const std::string& name) const {
  quiet();
  const std::string field = attr_field(object, name);
  Id a = open_attribute(id_, name_, object, name);
  Id type(H5Aget_type(a.get()));
  if (H5Tget_class(type.get()) != H5T_STRING)
    throw InputError(name_, field, std::string("expected a string attribute, got ") + dtype_name(classify(type.get())));
  if (attribute_elements(a.get(), name_, field) != 1) throw InputError(name_, field, "expected a single string");
  // A variable-length string lives in the file's global heap, which libhdf5 follows blindly:
  // the readers run check_in_child() first, so a poisoned heap crashes the child, not us.
  if (H5Tis_variable_str(type.get()) > 0) {
    Id mem(H5Tcopy(H5T_C_S1));
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
    char* p = nullptr;
    if (H5Aread(a.get(), mem.get(), &p) < 0) throw InputError(name_, field, "cannot read the attribute" + hdf5_detail());
    std::string s = p ? p : "";
    if (p) H5free_memory(p);
    return s;
  }
  const std::size_t n = H5Tget_size(type.get());
  if (n == 0 || n > (std::size_t{16} << 20))
    throw InputError(name_, field, "fixed-length string of " + std::to_string(n) + " bytes: expected 1 byte to 16 MiB");
  std::string s(n, '\0');
  Id mem(H5Tcopy(type.get()));
  if (H5Aread(a.get(), mem.get(), s.data()) < 0) throw InputError(name_, field, "cannot read the attribute" + hdf5_detail());
  s.resize(std::strlen(s.c_str()));
  return s;
}

std::vector<double> File::read_double_array_attribute(const std::string& object, const std::string& name) const {
  quiet();
  const std::string field = attr_field(object, name);
  Id a = open_attribute(id_, name_, object, name);
  Id type(H5Aget_type(a.get()));
  const H5T_class_t c = H5Tget_class(type.get());
  if (c != H5T_INTEGER && c != H5T_FLOAT)
    throw InputError(name_, field, std::string("expected a numeric attribute, got ") + dtype_name(classify(type.get())));
  std::vector<double> v(attribute_elements(a.get(), name_, field));
  if (!v.empty() && H5Aread(a.get(), H5T_NATIVE_DOUBLE, v.data()) < 0)
    throw InputError(name_, field, "cannot read the attribute" + hdf5_detail());
  return v;
}

std::vector<std::int64_t> File::read_int_array_attribute(const std::string& object, const std::string& name) const {
  quiet();
  const std::string field = attr_field(object, name);
  Id a = open_attribute(id_, name_, object, name);
  Id type(H5Aget_type(a.get()));
  if (H5Tget_class(type.get()) != H5T_INTEGER)
    throw InputError(name_, field, std::string("expected an integer attribute, got ") + dtype_name(classify(type.get())));
  std::vector<std::int64_t> v(attribute_elements(a.get(), name_, field));
  if (!v.empty() && H5Aread(a.get(), H5T_NATIVE_INT64, v.data()) < 0)
    throw InputError(name_, field, "cannot read the attribute" + hdf5_detail());
  return v;
}

double File::read_double_attribute(const std::string& object, const std::string& name) const {
  const auto v = read_double_array_attribute(object, name);
  PROHEART_REQUIRE(v.size() == 1, name_, attr_field(object, name), "expected one number, got " << v.size());
  return v[0];
}

std::int64_t File::read_int_attribute(const std::string& object, const std::string& name) const {
  const auto v = read_int_array_attribute(object, name);
  PROHEART_REQUIRE(v.size() == 1, name_, attr_field(object, name), "expected one integer, got " << v.size());
  return v[0];
}

// ---- containment -------------------------------------------------------------------------

namespace {

bool g_in_check_child = false;

void write_all(int fd, const std::string& s) {
  std::size_t done = 0;
  while (done < s.size()) {
    const ssize_t w = ::write(fd, s.data() + done, s.size() - done);
    if (w <= 0) return;
    done += static_cast<std::size_t>(w);
  }
}

// The message of an InputError without its "file: field: " prefix.
std::string bare_message(const InputError& e) {
  std::string m = e.what();
  std::size_t skip = 0;
  if (!e.file().empty()) skip += e.file().size() + 2;
  if (!e.field().empty()) skip += e.field().size() + 2;
  return skip <= m.size() ? m.substr(skip) : m;
}

double check_seconds(const std::filesystem::path& file) {
  if (const char* e = std::getenv("PROHEART_HDF5_CHECK_SECONDS")) {
    char* end = nullptr;
    const double s = std::strtod(e, &end);
    if (end != e && s > 0) return s;
  }
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  return 60.0 + (ec ? 0.0 : static_cast<double>(size) / 5e6);
}

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

[[noreturn]] void run_child(int fd, const std::function<void()>& read, double seconds) {
  g_in_check_child = true;
  // No core dumps, no output (the parent reports), a CPU limit for loops and a memory limit
  // (address space now + max_read_bytes(); not under AddressSanitizer, which reserves terabytes).
  const int devnull = ::open("/dev/null", O_WRONLY);
  if (devnull >= 0) {
    ::dup2(devnull, 1);
    ::dup2(devnull, 2);
  }
  rlimit core{0, 0};
  setrlimit(RLIMIT_CORE, &core);
  // A crash must end the child by its signal, which the parent turns into an InputError: put
  // back the default actions that a sanitizer or libFuzzer replaced with its own report and
  // exit code (under fuzz/, an abort inside GDCM otherwise came back as exit 77).
  for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGXCPU}) ::signal(sig, SIG_DFL);
  const rlim_t cpu = static_cast<rlim_t>(std::ceil(seconds));
  rlimit cpu_lim{cpu, cpu + 5};
  setrlimit(RLIMIT_CPU, &cpu_lim);
  if (!kSanitized) {
    std::uint64_t vm_pages = 0;
    std::ifstream statm("/proc/self/statm");
    if (statm >> vm_pages) {
      const std::uint64_t now = vm_pages * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
      const rlim_t limit = static_cast<rlim_t>(now + 2 * max_read_bytes() + (std::uint64_t{256} << 20));
      rlimit as{limit, limit};
      setrlimit(RLIMIT_AS, &as);
    }
  }
  int code = 0;
  std::string msg;
  try {
    read();
  } catch (const InputError& e) {
    code = 2;
    msg = e.file() + '\0' + e.field() + '\0' + bare_message(e);
  } catch (const NumericalError& e) {
    code = 4;
    msg = e.what();
  } catch (const std::bad_alloc&) {
    code = 3;
  } catch (const std::exception& e) {
    code = 1;
    msg = e.what();
  } catch (...) {
    code = 1;
    msg = "unknown exception";
  }
  write_all(fd, msg);
  ::close(fd);
  _exit(code);
}

}  // namespace

void check_in_child(const std::filesystem::path& file, const std::function<void()>& read, const std::string& kind,
                    const std::string& library) {
  if (g_in_check_child) return;
  const std::string name = file.string();
  const double seconds = check_seconds(file);
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return;
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return;
  }
  if (pid == 0) {
    ::close(fds[0]);
    run_child(fds[1], read, seconds);
  }
  ::close(fds[1]);
  // Collect the child's message until it exits (EOF) or the wall-clock limit passes (a loop
  // that sleeps, or a machine too loaded for the CPU limit to trigger first).
  std::string msg;
  bool timed_out = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds * 2 + 1);
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) continue;
    char buf[4096];
    const ssize_t got = ::read(fds[0], buf, sizeof buf);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;
    msg.append(buf, static_cast<std::size_t>(got));
  }
  ::close(fds[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  std::ostringstream secs;
  secs << seconds;
  if (timed_out || (WIFSIGNALED(status) && WTERMSIG(status) == SIGXCPU))
    throw InputError(name, "", "damaged " + kind + ": " + library + " did not finish reading it within " + secs.str() +
                                   " s (a corrupted B-tree or heap can make it loop); nothing was read");
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* sname = sigabbrev_np(sig);
    throw InputError(name, "", "damaged " + kind + ": " + library + " crashed reading it (signal " + std::to_string(sig) +
                                   (sname ? std::string(", SIG") + sname : std::string()) +
                                   ", contained in a checking process); nothing was read");
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 1;
  if (code == 0) return;
  if (code == 2) {
    const std::size_t a = msg.find('\0');
    const std::size_t b = a == std::string::npos ? std::string::npos : msg.find('\0', a + 1);
    if (b == std::string::npos) throw InputError(name, "", msg);
    throw InputError(msg.substr(0, a), msg.substr(a + 1, b - a - 1), msg.substr(b + 1));
  }
  if (code == 3)
    throw InputError(name, "", "damaged " + kind + ": reading it needed more memory than the limit of " +
                                   std::to_string(2 * max_read_bytes()) + " bytes; nothing was read");
  if (code == 4) throw NumericalError(msg);
  throw std::runtime_error(msg.empty() ? name + ": the " + library + " check failed (exit " + std::to_string(code) + ")" : msg);
}

}  // namespace proheart::h5
