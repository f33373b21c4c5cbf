// HDF5 images and sequences, through lib/core/hdf5.h.
//
// Layout (h5py: f["/image/data"][k, j, i] is voxel (i, j, k)):
//   /image/data      3D image: (nz, ny, nx); sequence: (frames, nz, ny, nx); row-major, so x is
//                    fastest as in Image3. Element type: the image's (uint8 ... float64).
//   /image/times_ms  sequences only: frame times (ms), float64, one per frame.
//   attributes of /image:
//     affine  16 float64, the 4x4 index (i, j, k, 1) -> world matrix row by row, NIfTI RAS, mm
//     dims    int64 [nx, ny, nz]
//     kind    "image" or "sequence"
//     world   "NIfTI RAS+, mm"

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hdf5.h"
#include "image/image_io_internal.h"

namespace proheart::detail {
namespace fs = std::filesystem;

namespace {

constexpr const char* kGroup = "/image";
constexpr const char* kData = "/image/data";
constexpr const char* kTimes = "/image/times_ms";

bool disk_type_from_h5(h5::DType t, DiskType& d) {
  switch (t) {
    case h5::DType::uint8: d = DiskType::u8; return true;
    case h5::DType::int16: d = DiskType::i16; return true;
    case h5::DType::uint16: d = DiskType::u16; return true;
    case h5::DType::int32: d = DiskType::i32; return true;
    case h5::DType::int64: d = DiskType::i64; return true;
    case h5::DType::float32: d = DiskType::f32; return true;
    case h5::DType::float64: d = DiskType::f64; return true;
    // Read through float64 (the wrapper converts any numeric type to it).
    case h5::DType::int8:
    case h5::DType::uint32:
    case h5::DType::uint64: d = DiskType::f64; return true;
    default: return false;
  }
}

template <class T>
void read_into(const h5::File& f, std::vector<unsigned char>& bytes) {
  const std::vector<T> v = f.read<T>(kData);
  bytes.resize(v.size() * sizeof(T));
  std::memcpy(bytes.data(), v.data(), bytes.size());
}

template <class T>
void write_frames(h5::File& f, const VolumeToWrite& v, const std::vector<std::uint64_t>& dims) {
  const std::size_t n = v.geometry.voxel_count();
  if (v.frames.size() == 1) {
    f.write(kData, static_cast<const T*>(v.frames.front()), dims);
    return;
  }
  std::vector<T> all(n * v.frames.size());
  for (std::size_t k = 0; k < v.frames.size(); ++k)
    std::memcpy(all.data() + k * n, v.frames[k], n * sizeof(T));
  f.write(kData, all.data(), dims);
}

}  // namespace

namespace {
RawVolume read_hdf5_image_here(const fs::path& path, bool with_data);
}  // namespace

RawVolume read_hdf5_image(const fs::path& path, bool with_data) {
  // libhdf5 can crash or loop on a damaged file: the same read runs in a checking child first.
  h5::check_in_child(path, [&] { (void)read_hdf5_image_here(path, with_data); });
  return read_hdf5_image_here(path, with_data);
}

namespace {
RawVolume read_hdf5_image_here(const fs::path& path, bool with_data) {
  const std::string file = path.string();
  h5::File f = [&] {
    try {
      return h5::File::open(path);
    } catch (const InputError& e) {  // name the field: the wrapper leaves it empty on open
      std::string msg = e.what();
      const std::string prefix = e.file() + ": ";
      if (msg.rfind(prefix, 0) == 0) msg = msg.substr(prefix.size());
      throw InputError(file, "file", msg);
    }
  }();
  PROHEART_REQUIRE(f.is_dataset(kData), file, kData, "missing: not a proheart image or sequence file");
  const h5::DatasetInfo info = f.info(kData);
  PROHEART_REQUIRE(info.dims.size() == 3 || info.dims.size() == 4, file, kData,
                   "expected (nz, ny, nx) or (frames, nz, ny, nx), got rank " << info.dims.size());
  RawVolume r;
  r.file = file;
  r.frames_field = kData;
  PROHEART_REQUIRE(disk_type_from_h5(info.dtype, r.type), file, kData,
                   "unsupported element type " << h5::dtype_name(info.dtype));
  std::vector<std::int64_t> dims;  // fastest first: nx, ny, nz[, frames]
  for (auto it = info.dims.rbegin(); it != info.dims.rend(); ++it) {
    PROHEART_REQUIRE(*it <= static_cast<std::uint64_t>(INT32_MAX), file, kData, "dimension " << *it << " too large");
    dims.push_back(static_cast<std::int64_t>(*it));
  }
  checked_data_bytes(file, dims, disk_type_size(r.type), std::vector<std::string>(dims.size(), kData), kData);
  r.ndim = static_cast<int>(dims.size());
  r.geometry.dims = Vec3i(static_cast<int>(dims[0]), static_cast<int>(dims[1]), static_cast<int>(dims[2]));
  r.frames = dims.size() == 4 ? dims[3] : 1;

  PROHEART_REQUIRE(f.has_attribute(kGroup, "affine"), file, "/image/affine", "missing attribute");
  const std::vector<double> a = f.read_double_array_attribute(kGroup, "affine");
  PROHEART_REQUIRE(a.size() == 16, file, "/image/affine", "expected 16 values (4x4 row by row), got " << a.size());
  for (int i = 0; i < 16; ++i) r.geometry.affine(i / 4, i % 4) = a[static_cast<std::size_t>(i)];
  PROHEART_REQUIRE(r.geometry.affine.allFinite() && std::abs(r.geometry.affine.block<3, 3>(0, 0).determinant()) > 0 &&
                       r.geometry.affine.row(3) == Eigen::RowVector4d(0, 0, 0, 1),
                   file, "/image/affine", "must be finite, invertible, with last row 0 0 0 1");
  r.affine_source = "header";
  if (dims.size() == 4) {
    PROHEART_REQUIRE(f.is_dataset(kTimes), file, kTimes, "missing: a sequence needs its frame times");
    r.times_ms = f.read_vector<double>(kTimes, static_cast<std::uint64_t>(r.frames));
    for (std::size_t k = 0; k < r.times_ms.size(); ++k) {
      PROHEART_REQUIRE(std::isfinite(r.times_ms[k]) && (k == 0 || r.times_ms[k] > r.times_ms[k - 1]), file, kTimes,
                       "frame times must be finite and increasing, frame " << k << " is at " << r.times_ms[k]);
    }
    if (r.frames > 1)
      r.frame_interval_ms = (r.times_ms.back() - r.times_ms.front()) / static_cast<double>(r.frames - 1);
  }
  if (!with_data) return r;
  switch (r.type) {
    case DiskType::u8: read_into<std::uint8_t>(f, r.bytes); break;
    case DiskType::i16: read_into<std::int16_t>(f, r.bytes); break;
    case DiskType::u16: read_into<std::uint16_t>(f, r.bytes); break;
    case DiskType::i32: read_into<std::int32_t>(f, r.bytes); break;
    case DiskType::i64: read_into<std::int64_t>(f, r.bytes); break;
    case DiskType::f32: read_into<float>(f, r.bytes); break;
    default: read_into<double>(f, r.bytes); break;
  }
  return r;
}
}  // namespace

void write_hdf5_image(const VolumeToWrite& v, const fs::path& path) {
  const auto& d = v.geometry.dims;
  std::vector<std::uint64_t> dims = {static_cast<std::uint64_t>(d.z()), static_cast<std::uint64_t>(d.y()),
                                     static_cast<std::uint64_t>(d.x())};
  if (v.is_sequence) dims.insert(dims.begin(), static_cast<std::uint64_t>(v.frames.size()));
  AtomicFile out(path);
  {
    h5::File f = h5::File::create(out.temp_path(), path);
    f.create_group(kGroup);
    switch (v.type) {
      case DiskType::u8: write_frames<std::uint8_t>(f, v, dims); break;
      case DiskType::i16: write_frames<std::int16_t>(f, v, dims); break;
      case DiskType::u16: write_frames<std::uint16_t>(f, v, dims); break;
      case DiskType::i32: write_frames<std::int32_t>(f, v, dims); break;
      case DiskType::f32: write_frames<float>(f, v, dims); break;
      case DiskType::f64: write_frames<double>(f, v, dims); break;
      default: PROHEART_ASSERT(false, "no HDF5 writer for " << disk_type_name(v.type));
    }
    std::vector<double> a(16);
    for (int i = 0; i < 16; ++i) a[static_cast<std::size_t>(i)] = v.geometry.affine(i / 4, i % 4);
    f.write_attribute(kGroup, "affine", a);
    f.write_attribute(kGroup, "dims", std::vector<std::int64_t>{d.x(), d.y(), d.z()});
    f.write_attribute(kGroup, "kind", v.is_sequence ? "sequence" : "image");
    f.write_attribute(kGroup, "world", "NIfTI RAS+, mm");
    if (v.is_sequence) f.write_vector(kTimes, v.times_ms);
    f.close();
  }
  out.commit();
}

}  // namespace proheart::detail
