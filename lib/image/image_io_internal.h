#pragma once
// Internal to lib/image's readers and writers (image_io.cpp, nifti_io.cpp, metaimage_io.cpp,
// hdf5_image_io.cpp, dicom_io.cpp): the format-neutral volume they exchange. Not a public API.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "image/image_io.h"

namespace proheart::detail {

/// Voxel types as stored in a file (a superset of VoxelType).
enum class DiskType { u8, i8, i16, u16, i32, u32, i64, u64, f32, f64 };

std::size_t disk_type_size(DiskType t);
/// The stored value at `p` (native byte order) as a double.
double stored_value(const unsigned char* p, DiskType t);
const char* disk_type_name(DiskType t);
/// The VoxelType that holds every value of a stored type (see ImageInfo::stored_type).
VoxelType widened_voxel_type(DiskType t, bool scaled);
template <class T>
DiskType disk_type_of();

/// A volume as read from a file: one or more frames on one grid, voxels in native byte order.
struct RawVolume {
  std::string file;           ///< the file read, for messages
  ImageGeometry geometry;     ///< dims of one frame, affine in NIfTI RAS (mm)
  int ndim = 3;               ///< dimensionality stored in the file
  std::int64_t frames = 1;    ///< frames (product of the dims beyond the third)
  DiskType type = DiskType::f32;
  bool scaled = false;        ///< apply value * slope + inter
  double slope = 1, inter = 0;
  double frame_interval_ms = 0;
  double toffset_ms = 0;          ///< time of frame 0 (ms)
  std::vector<double> times_ms;   ///< explicit frame times (ms) when the format has them
  std::string affine_source = "header";
  std::string frames_field = "dims";  ///< the header field that holds the frame count
  std::vector<unsigned char> bytes;  ///< frames * voxel_count * disk_type_size(type); empty if header only

  std::size_t frame_bytes() const { return geometry.voxel_count() * disk_type_size(type); }
};

/// A volume to write: frames on one grid, each a pointer to voxel_count values of `type`.
struct VolumeToWrite {
  ImageGeometry geometry;
  DiskType type = DiskType::f32;
  std::vector<const void*> frames;
  std::vector<double> times_ms;  ///< one per frame (ms); empty for a 3D image
  bool is_sequence = false;      ///< write as 4D even with one frame
  bool is_vector = false;        ///< the 3 frames are the components of a vector image
};

/// Checks the dims a header declares and returns the byte count of the voxel data:
/// every dim >= 1 (InputError on field `dim_fields[k]`), the product times `type_size` neither
/// overflowing 64 bits nor exceeding kMaxImageBytes (InputError on field `all_dims_field`).
std::uint64_t checked_data_bytes(const std::string& file, const std::vector<std::int64_t>& dims,
                                 std::size_t type_size, const std::vector<std::string>& dim_fields,
                                 const std::string& all_dims_field);

/// Throws InputError(file, "file") if `path` does not exist or is not a regular file.
void require_readable_file(const std::filesystem::path& path);
/// Throws InputError(file, "output") if the folder `path` would be written to does not exist.
void require_writable_target(const std::filesystem::path& path);
std::uint64_t file_size_of(const std::filesystem::path& path);

// Format back ends. `with_data` false reads the header only.
RawVolume read_nifti(const std::filesystem::path& path, bool with_data);
void write_nifti(const VolumeToWrite& v, const std::filesystem::path& path,
                 const NiftiWriteOptions& options);
RawVolume read_metaimage(const std::filesystem::path& path, bool with_data);
void write_metaimage(const VolumeToWrite& v, const std::filesystem::path& path);
RawVolume read_hdf5_image(const std::filesystem::path& path, bool with_data);
void write_hdf5_image(const VolumeToWrite& v, const std::filesystem::path& path);
/// A folder of DICOM images (dicom_io.cpp): one frame per phase, times from TriggerTime.
RawVolume read_dicom_folder(const std::filesystem::path& folder, bool with_data);

}  // namespace proheart::detail
