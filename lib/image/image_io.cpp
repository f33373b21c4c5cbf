// Format dispatch by extension and the conversion of stored voxels to Image3<T>.

#include "image/image_io.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <type_traits>

#include "core/atomic_file.h"
#include "core/bounds.h"
#include "core/error.h"
#include "core/log.h"
#include "image/image_io_internal.h"

namespace proheart {
namespace fs = std::filesystem;

namespace detail {

std::size_t disk_type_size(DiskType t) {
  switch (t) {
    case DiskType::u8:
    case DiskType::i8: return 1;
    case DiskType::i16:
    case DiskType::u16: return 2;
    case DiskType::i32:
    case DiskType::u32:
    case DiskType::f32: return 4;
    case DiskType::i64:
    case DiskType::u64:
    case DiskType::f64: return 8;
  }
  return 0;
}

const char* disk_type_name(DiskType t) {
  switch (t) {
    case DiskType::u8: return "uint8";
    case DiskType::i8: return "int8";
    case DiskType::i16: return "int16";
    case DiskType::u16: return "uint16";
    case DiskType::i32: return "int32";
    case DiskType::u32: return "uint32";
    case DiskType::i64: return "int64";
    case DiskType::u64: return "uint64";
    case DiskType::f32: return "float32";
    case DiskType::f64: return "float64";
  }
  return "?";
}

VoxelType widened_voxel_type(DiskType t, bool scaled) {
  if (scaled) {
    return disk_type_size(t) <= 2 ? VoxelType::f32 : VoxelType::f64;
  }
  switch (t) {
    case DiskType::u8: return VoxelType::u8;
    case DiskType::i8:
    case DiskType::i16: return VoxelType::i16;
    case DiskType::u16: return VoxelType::u16;
    case DiskType::i32: return VoxelType::i32;
    case DiskType::f32: return VoxelType::f32;
    case DiskType::u32:
    case DiskType::i64:
    case DiskType::u64:
    case DiskType::f64: return VoxelType::f64;
  }
  return VoxelType::f64;
}

template <class T>
DiskType disk_type_of() {
  if constexpr (std::is_same_v<T, std::uint8_t>) return DiskType::u8;
  else if constexpr (std::is_same_v<T, std::int16_t>) return DiskType::i16;
  else if constexpr (std::is_same_v<T, std::uint16_t>) return DiskType::u16;
  else if constexpr (std::is_same_v<T, std::int32_t>) return DiskType::i32;
  else if constexpr (std::is_same_v<T, float>) return DiskType::f32;
  else {
    static_assert(std::is_same_v<T, double>, "unsupported voxel type");
    return DiskType::f64;
  }
}
template DiskType disk_type_of<std::uint8_t>();
template DiskType disk_type_of<std::int16_t>();
template DiskType disk_type_of<std::uint16_t>();
template DiskType disk_type_of<std::int32_t>();
template DiskType disk_type_of<float>();
template DiskType disk_type_of<double>();

std::uint64_t checked_data_bytes(const std::string& file, const std::vector<std::int64_t>& dims,
                                 std::size_t type_size, const std::vector<std::string>& dim_fields,
                                 const std::string& all_dims_field) {
  std::uint64_t bytes = type_size;
  bool overflow = false;
  for (std::size_t k = 0; k < dims.size(); ++k) {
    PROHEART_REQUIRE(dims[k] >= 1, file, dim_fields.at(k),
                     "must be a positive number of voxels, got " << dims[k]);
    const auto d = static_cast<std::uint64_t>(dims[k]);
    if (bytes > std::numeric_limits<std::uint64_t>::max() / d) overflow = true;
    else bytes *= d;
  }
  std::ostringstream shown;
  for (std::size_t k = 0; k < dims.size(); ++k) shown << (k ? " x " : "") << dims[k];
  PROHEART_REQUIRE(!overflow, file, all_dims_field,
                   "dims " << shown.str() << " x " << type_size
                           << " bytes per voxel overflow a 64-bit byte count");
  PROHEART_REQUIRE(bytes <= kMaxImageBytes, file, all_dims_field,
                   "dims " << shown.str() << " x " << type_size << " bytes per voxel = " << bytes
                           << " bytes exceed the limit of " << kMaxImageBytes << " bytes (4 GiB)");
  return bytes;
}

void require_readable_file(const fs::path& path) {
  std::error_code ec;
  PROHEART_REQUIRE(fs::exists(path, ec), path.string(), "file", "no such file");
  PROHEART_REQUIRE(fs::is_regular_file(path, ec), path.string(), "file", "not a regular file");
}

void require_writable_target(const fs::path& path) {
  std::error_code ec;
  const fs::path parent = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  PROHEART_REQUIRE(fs::is_directory(parent, ec), path.string(), "output",
                   "the folder " << parent.string() << " does not exist");
  PROHEART_REQUIRE(!fs::is_directory(path, ec), path.string(), "output", "is a folder");
}

std::uint64_t file_size_of(const fs::path& path) {
  std::error_code ec;
  const auto s = fs::file_size(path, ec);
  PROHEART_REQUIRE(!ec, path.string(), "file", "cannot read its size: " << ec.message());
  return s;
}

namespace {
template <class S>
double load_as_double(const unsigned char* p) {
  S s;
  std::memcpy(&s, p, sizeof(S));
  return static_cast<double>(s);
}

}  // namespace

double stored_value(const unsigned char* p, DiskType t) {
  switch (t) {
    case DiskType::u8: return load_as_double<std::uint8_t>(p);
    case DiskType::i8: return load_as_double<std::int8_t>(p);
    case DiskType::i16: return load_as_double<std::int16_t>(p);
    case DiskType::u16: return load_as_double<std::uint16_t>(p);
    case DiskType::i32: return load_as_double<std::int32_t>(p);
    case DiskType::u32: return load_as_double<std::uint32_t>(p);
    case DiskType::i64: return load_as_double<std::int64_t>(p);
    case DiskType::u64: return load_as_double<std::uint64_t>(p);
    case DiskType::f32: return load_as_double<float>(p);
    case DiskType::f64: return load_as_double<double>(p);
  }
  return 0;
}

namespace {

enum class Format { nifti, metaimage, hdf5 };

Format format_of(const fs::path& path) {
  const std::string ext = file_extension(path);
  if (ext == ".nii" || ext == ".nii.gz") return Format::nifti;
  if (ext == ".mhd" || ext == ".mha") return Format::metaimage;
  if (ext == ".h5" || ext == ".hdf5") return Format::hdf5;
  throw InputError(path.string(), "extension",
                   "unknown image format '" + ext + "': expected .nii, .nii.gz, .mhd, .mha, .h5 or a DICOM folder");
}

RawVolume read_raw(const fs::path& path, bool with_data) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    // A folder is a DICOM series; its reader checks the geometry it builds.
    RawVolume r = read_dicom_folder(path, with_data);
    require_plausible_affine(r.geometry.affine, r.file, "ImageOrientationPatient/ImagePositionPatient/PixelSpacing");
    return r;
  }
  const Format f = format_of(path);
  require_readable_file(path);
  RawVolume r;
  switch (f) {
    case Format::nifti: r = read_nifti(path, with_data); break;
    case Format::metaimage: r = read_metaimage(path, with_data); break;
    case Format::hdf5: r = read_hdf5_image(path, with_data); break;
  }
  // Absurd geometry (1e200 sform, 1e150 spacing) is refused here, for every format: the
  // consumers (marching cubes, CGAL, rasterisers) run unbounded or die of SIGFPE on it.
  require_plausible_affine(r.geometry.affine, r.file.empty() ? path.string() : r.file,
                           f == Format::metaimage && r.affine_source == "header" ? "ElementSpacing/Offset/TransformMatrix"
                           : f == Format::hdf5 ? "/image/affine" : r.affine_source);
  return r;
}

/// Frame `frame` of `raw` converted to T (scaling applied, non-finite values set to 0 with a
/// warning, integer T rounded to nearest and range-checked).
template <class T>
Image3<T> convert_frame(const RawVolume& raw, std::int64_t frame) {
  Image3<T> out(raw.geometry);
  const std::size_t n = raw.geometry.voxel_count();
  const std::size_t w = disk_type_size(raw.type);
  const unsigned char* base = raw.bytes.data() + static_cast<std::size_t>(frame) * n * w;
  std::size_t nonfinite = 0, first_bad = 0;
  for (std::size_t v = 0; v < n; ++v) {
    double x = stored_value(base + v * w, raw.type);
    if (raw.scaled) x = x * raw.slope + raw.inter;
    if (!std::isfinite(x)) {
      if (nonfinite++ == 0) first_bad = v;
      x = 0;
    }
    if constexpr (std::is_integral_v<T>) {
      x = std::nearbyint(x);
      PROHEART_REQUIRE(x >= static_cast<double>(std::numeric_limits<T>::lowest()) &&
                           x <= static_cast<double>(std::numeric_limits<T>::max()),
                       raw.file, "datatype",
                       "voxel " << v << " has value " << x << ", outside the range of the requested "
                                << disk_type_name(disk_type_of<T>()) << " image");
    }
    out[v] = static_cast<T>(x);
  }
  if (nonfinite > 0) {
    const auto nx = static_cast<std::size_t>(raw.geometry.dims.x());
    const auto ny = static_cast<std::size_t>(raw.geometry.dims.y());
    std::ostringstream where;
    where << "(" << first_bad % nx << ", " << (first_bad / nx) % ny << ", " << first_bad / (nx * ny);
    if (raw.frames > 1) where << ", frame " << frame;
    where << ")";
    PROHEART_WARN(raw.file << ": " << nonfinite << " non-finite (NaN or Inf) voxel"
                           << (nonfinite > 1 ? "s" : "") << " set to 0, the first at voxel "
                           << where.str());
  }
  return out;
}

std::vector<double> frame_times(const RawVolume& raw) {
  if (!raw.times_ms.empty()) return raw.times_ms;
  std::vector<double> t(static_cast<std::size_t>(raw.frames));
  for (std::size_t f = 0; f < t.size(); ++f)
    t[f] = raw.toffset_ms + static_cast<double>(f) * raw.frame_interval_ms;
  return t;
}

void write_volume(const VolumeToWrite& v, const fs::path& path, const NiftiWriteOptions& options) {
  const Format f = format_of(path);
  require_writable_target(path);
  const auto& d = v.geometry.dims;
  PROHEART_REQUIRE((d.array() >= 1).all(), path.string(), "dims",
                   "cannot write an image with dims " << d.x() << " x " << d.y() << " x " << d.z());
  PROHEART_REQUIRE(v.geometry.affine.allFinite() &&
                       std::abs(v.geometry.affine.block<3, 3>(0, 0).determinant()) > 0,
                   path.string(), "affine", "the affine must be finite and invertible");
  switch (f) {
    case Format::nifti: write_nifti(v, path, options); break;
    case Format::metaimage: write_metaimage(v, path); break;
    case Format::hdf5: write_hdf5_image(v, path); break;
  }
}

}  // namespace
}  // namespace detail

ImageInfo read_image_info(const fs::path& path) {
  const detail::RawVolume raw = detail::read_raw(path, false);
  ImageInfo info;
  info.geometry = raw.geometry;
  info.ndim = raw.ndim;
  info.frames = static_cast<int>(raw.frames);
  info.stored_type = detail::widened_voxel_type(raw.type, raw.scaled);
  info.frame_interval_ms = raw.frame_interval_ms;
  info.affine_source = raw.affine_source;
  return info;
}

template <class T>
Image3<T> read_image(const fs::path& path) {
  // The header alone decides whether the file is 3D, before any voxel is read.
  const detail::RawVolume head = detail::read_raw(path, false);
  PROHEART_REQUIRE(head.frames == 1, path.string(), head.frames_field,
                   "a 3D image is required, " << (head.file.empty() ? path.string() : head.file) << " holds "
                                              << head.frames << " frames: pick one (frame 0 to " << head.frames - 1
                                              << ", --frame in the tools)");
  const detail::RawVolume raw = detail::read_raw(path, true);
  return detail::convert_frame<T>(raw, 0);
}

template <class T>
Image3<T> read_image_frame(const fs::path& path, int frame) {
  const detail::RawVolume head = detail::read_raw(path, false);
  PROHEART_REQUIRE(frame >= 0 && frame < head.frames, path.string(), "frame",
                   "frame " << frame << " does not exist: it holds " << head.frames << " frame"
                            << (head.frames > 1 ? "s" : "") << ", numbered 0 to " << head.frames - 1);
  const detail::RawVolume raw = detail::read_raw(path, true);
  return detail::convert_frame<T>(raw, frame);
}

Sequence4 read_sequence(const fs::path& path) {
  const detail::RawVolume raw = detail::read_raw(path, true);
  Sequence4 seq;
  seq.times_ms = detail::frame_times(raw);
  seq.frames.reserve(static_cast<std::size_t>(raw.frames));
  for (std::int64_t f = 0; f < raw.frames; ++f) seq.frames.push_back(detail::convert_frame<float>(raw, f));
  return seq;
}

template <class T>
void write_image(const Image3<T>& image, const fs::path& path, const NiftiWriteOptions& options) {
  detail::VolumeToWrite v;
  v.geometry = image.geometry();
  v.type = detail::disk_type_of<T>();
  v.frames.push_back(image.data());
  PROHEART_REQUIRE(image.size() == image.geometry().voxel_count(), path.string(), "dims",
                   "the image holds " << image.size() << " voxels, its dims say "
                                      << image.geometry().voxel_count());
  detail::write_volume(v, path, options);
}

template <class T>
void write_image(const Image3<T>& image, const fs::path& path) {
  write_image(image, path, NiftiWriteOptions{});
}

void write_sequence(const Sequence4& seq, const fs::path& path, const NiftiWriteOptions& options) {
  PROHEART_REQUIRE(!seq.frames.empty(), path.string(), "frames", "the sequence has no frames");
  PROHEART_REQUIRE(seq.times_ms.size() == seq.frames.size(), path.string(), "times_ms",
                   seq.times_ms.size() << " frame times for " << seq.frames.size() << " frames");
  detail::VolumeToWrite v;
  v.geometry = seq.frames.front().geometry();
  v.type = detail::DiskType::f32;
  v.is_sequence = true;
  v.times_ms = seq.times_ms;
  for (std::size_t f = 0; f < seq.frames.size(); ++f) {
    PROHEART_REQUIRE(seq.frames[f].geometry().same_grid(v.geometry, 0.0), path.string(), "frames",
                     "frame " << f << " is not on the grid of frame 0");
    PROHEART_REQUIRE(seq.frames[f].size() == v.geometry.voxel_count(), path.string(), "frames",
                     "frame " << f << " holds " << seq.frames[f].size() << " voxels");
    if (f > 0)
      PROHEART_REQUIRE(seq.times_ms[f] > seq.times_ms[f - 1], path.string(), "times_ms",
                       "frame times must increase, frame " << f << " is at " << seq.times_ms[f]
                                                           << " ms after " << seq.times_ms[f - 1]);
    v.frames.push_back(seq.frames[f].data());
  }
  detail::write_volume(v, path, options);
}

void write_sequence(const Sequence4& seq, const fs::path& path) {
  write_sequence(seq, path, NiftiWriteOptions{});
}

VectorImage3 read_vector_image(const fs::path& path) {
  const detail::RawVolume head = detail::read_raw(path, false);
  PROHEART_REQUIRE(head.frames == 3, path.string(), head.ndim >= 5 ? "dim[5]" : head.frames_field,
                   "a vector image needs 3 components, the file holds " << head.frames
                       << (head.frames == 1 ? " (a scalar image)" : ""));
  const detail::RawVolume raw = detail::read_raw(path, true);
  VectorImage3 out(raw.geometry, Eigen::Vector3f::Zero());
  for (std::int64_t c = 0; c < 3; ++c) {
    const Image3<float> comp = detail::convert_frame<float>(raw, c);
    for (std::size_t v = 0; v < comp.size(); ++v) out[v][c] = comp[v];
  }
  return out;
}

void write_vector_image(const VectorImage3& image, const fs::path& path) {
  PROHEART_REQUIRE(detail::format_of(path) == detail::Format::nifti, path.string(), "output",
                   "vector images are written as NIfTI (.nii or .nii.gz)");
  PROHEART_REQUIRE(image.size() == image.geometry().voxel_count(), path.string(), "dims",
                   "the image holds " << image.size() << " voxels, its dims say "
                                      << image.geometry().voxel_count());
  std::vector<Image3<float>> comps(3, image.like<float>());
  for (std::size_t v = 0; v < image.size(); ++v)
    for (int c = 0; c < 3; ++c) comps[static_cast<std::size_t>(c)][v] = image[v][c];
  detail::VolumeToWrite v;
  v.geometry = image.geometry();
  v.type = detail::DiskType::f32;
  v.is_vector = true;
  for (const auto& c : comps) v.frames.push_back(c.data());
  detail::write_volume(v, path, NiftiWriteOptions{});
}

#define PROHEART_IMAGE_IO_INSTANTIATE(T)                                                   \
  template Image3<T> read_image<T>(const fs::path&);                                       \
  template Image3<T> read_image_frame<T>(const fs::path&, int);                            \
  template void write_image<T>(const Image3<T>&, const fs::path&);                         \
  template void write_image<T>(const Image3<T>&, const fs::path&, const NiftiWriteOptions&);
PROHEART_IMAGE_IO_INSTANTIATE(std::uint8_t)
PROHEART_IMAGE_IO_INSTANTIATE(std::int16_t)
PROHEART_IMAGE_IO_INSTANTIATE(std::uint16_t)
PROHEART_IMAGE_IO_INSTANTIATE(std::int32_t)
PROHEART_IMAGE_IO_INSTANTIATE(float)
PROHEART_IMAGE_IO_INSTANTIATE(double)
#undef PROHEART_IMAGE_IO_INSTANTIATE

}  // namespace proheart
