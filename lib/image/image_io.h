#pragma once
// Reading and writing images and 4D sequences: NIfTI-1/-2 (.nii, .nii.gz, through nifticlib),
// MetaImage (.mhd + .raw, .mha), HDF5 (.h5) and DICOM series (a folder, through GDCM).
// Every reader below (read_image_info, read_image, read_image_frame, read_sequence) takes a
// folder as well as a file: a folder is read as a DICOM series (see read_dicom_series), so every
// tool that takes a 3D or 4D image takes a DICOM folder.
//
// World frame. Every image read or written here carries its index->world affine in the NIfTI
// world frame, RAS+ in mm: +x towards the patient's Right, +y Anterior, +z Superior. MetaImage
// (ITK) and DICOM store LPS+ coordinates (+x Left, +y Posterior, +z Superior); their readers and
// writers convert by negating the x and y rows of the affine, so an image read from a .mha and
// from the .nii that ITK would make of it has the same affine, and a mesh made from either
// overlays both. (MetaImage's TransformMatrix lists the direction of index axis 0 first, then
// axis 1, then axis 2: it is the direction matrix written column by column.)
//
// NIfTI affine: sform when sform_code > 0, else qform when qform_code > 0, else the pixdim
// diagonal (ImageInfo::affine_source says which). The writers store the affine in both the sform
// and the qform (codes 1, scanner), the qform being the nearest rotation-and-scale form when the
// affine has shear. scl_slope/scl_inter are applied when the slope is nonzero and not (1, 0).
//
// NIfTI-1 stores the affine in float32 (srow), NIfTI-2 in float64; MetaImage and HDF5 keep
// doubles (MetaImage printed with 17 digits). The HDF5 layout is /image/data shaped (nz, ny, nx)
// or (frames, nz, ny, nx), row-major (h5py: data[k, j, i]), with attributes affine (16 float64,
// the 4x4 row by row), dims [nx, ny, nz], kind and world on /image, and /image/times_ms (float64,
// ms) for sequences.
//
// Voxel conversion to the requested T rounds to the nearest value for integer T and throws
// InputError (field "datatype") if a value does not fit T. Non-finite voxels (NaN, +-Inf) are set
// to 0 with one warning that gives their count and the (i, j, k[, frame]) index of the first one.
//
// Refusals, all InputError naming the file and the header field: missing file, truncated data,
// dims x voxel size beyond the file, zero or negative dims, dims whose byte count overflows or
// exceeds kMaxImageBytes (checked from the header before anything is allocated), unknown or
// unsupported datatype, more than one frame where a 3D image is required. Writers go through
// core/atomic_file.h: a failed write leaves no file behind.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "image/image3.h"

namespace proheart {

/// Voxel types of Image3 that the readers and writers handle.
enum class VoxelType { u8, i16, u16, i32, f32, f64 };

/// Readers refuse an image whose voxel data (all frames, as stored) would exceed this (4 GiB).
inline constexpr std::uint64_t kMaxImageBytes = std::uint64_t{4} << 30;

/// What a file holds, read from its header only (no voxel data is read).
struct ImageInfo {
  ImageGeometry geometry;  ///< dims of one frame and the index->world affine (NIfTI RAS, mm)
  int ndim = 3;            ///< dimensionality stored in the file (dim[0] for NIfTI)
  int frames = 1;          ///< number of frames (product of dims 4..7); 1 for a 3D image
  /// Type of the stored voxels. Types outside VoxelType are reported as the narrowest VoxelType
  /// that holds all their values (int8 -> i16, uint32/int64/uint64 -> f64); scaled data
  /// (scl_slope/scl_inter) is reported as f32 for 8/16-bit storage and f64 otherwise.
  VoxelType stored_type = VoxelType::f32;
  double frame_interval_ms = 0;  ///< time between frames (ms); 0 when unknown or 3D
  std::string affine_source;     ///< "sform", "qform" or "pixdim" (NIfTI); "header" otherwise
};

/// Options for writing NIfTI files.
struct NiftiWriteOptions {
  /// Write NIfTI-2 even when NIfTI-1 would do (NIfTI-2 is always used when a dim exceeds 32767).
  bool nifti2 = false;
  /// Text stored as a NIfTI header extension of code 6 (NIFTI_ECODE_COMMENT; nibabel:
  /// `img.header.extensions`); the tools put there the JSON of how the image was made. Empty:
  /// no extension.
  std::string comment;
};

/// The header of an image or sequence file (.nii, .nii.gz, .mhd, .mha, .h5) or of a DICOM
/// folder (its headers only; frames = phases, frame_interval_ms = the mean TriggerTime step).
ImageInfo read_image_info(const std::filesystem::path& path);

/// Reads a 3D image (.nii, .nii.gz, .mhd, .mha, .h5, or a DICOM folder of one phase), converted
/// to T (see the file comment). Throws InputError (field dim[4]/dims/frames) if it holds more
/// than one frame: read_image_frame picks one.
template <class T>
Image3<T> read_image(const std::filesystem::path& path);

/// Reads frame `frame` (0-based) of a 4D file or DICOM folder, or frame 0 of a 3D image,
/// converted to T. InputError naming the field "frame" when frame is not in [0, frames).
template <class T>
Image3<T> read_image_frame(const std::filesystem::path& path, int frame);

/// Reads a 4D sequence: a 4D NIfTI (frame interval from pixdim[4] and the time unit of
/// xyzt_units, sec/msec/usec, converted to ms; frame f at toffset + f * interval), an .h5
/// sequence written by write_sequence, or a DICOM folder (read_dicom_series). A 3D file gives a
/// one-frame sequence at time 0.
Sequence4 read_sequence(const std::filesystem::path& path);

/// Writes a 3D image, the format chosen by the extension: .nii, .nii.gz (NIfTI-1 unless
/// options.nifti2 or a dim needs NIfTI-2), .mhd (+ .raw beside it), .mha, .h5.
/// The voxel type of the file is T's. Atomic: nothing is left behind on failure.
template <class T>
void write_image(const Image3<T>& image, const std::filesystem::path& path);
/// write_image with NIfTI options (ignored for the other formats).
template <class T>
void write_image(const Image3<T>& image, const std::filesystem::path& path,
                 const NiftiWriteOptions& options);

/// Writes a 4D sequence: .nii/.nii.gz (float32, 4D; the frame times must be uniformly spaced,
/// stored as toffset and pixdim[4] in ms) or .h5 (any increasing times_ms). All frames must share
/// one grid. Atomic.
void write_sequence(const Sequence4& seq, const std::filesystem::path& path);
/// write_sequence with NIfTI options (ignored for .h5).
void write_sequence(const Sequence4& seq, const std::filesystem::path& path,
                    const NiftiWriteOptions& options);

/// Reads a 3-component vector image (fibre directions, a DTI principal eigenvector): a NIfTI
/// with dim[5] = 3 and dim[4] = 1 (intent VECTOR, as write_vector_image makes), or any file of
/// exactly 3 frames (a 4D NIfTI of 3 volumes as FSL's dtifit V1, a 3-frame .mha or .h5). The
/// components are taken as world (RAS, mm) directions. InputError (field dim[5] or dim[4]) when
/// the file does not hold 3 components.
VectorImage3 read_vector_image(const std::filesystem::path& path);
/// Writes a vector image as NIfTI (.nii, .nii.gz): float32, dims (nx, ny, nz, 1, 3), intent
/// VECTOR. InputError (field "output") for another extension. Atomic.
void write_vector_image(const VectorImage3& image, const std::filesystem::path& path);

// ---- DICOM series --------------------------------------------------------------------------
//
// A folder of single-frame DICOM images (GDCM) read as a 4D sequence, cine MRI as scanners write
// it. The rules, in the order they are applied:
//  * Files. Every regular file of the folder (not its subfolders) is looked at; file names and
//    their order play no part in the result. A file GDCM does not parse as DICOM (a README.txt,
//    .DS_Store, a thumbnail) is skipped with one warning that lists them; a file that starts with
//    the DICOM preamble ("DICM" at byte 128) yet does not parse is an InputError naming it
//    (field "file": damaged or truncated). A DICOMDIR (Media Storage Directory, SOP class
//    1.2.840.10008.1.3.10) is skipped: it indexes the files of a CD/DVD export and holds no
//    image. Any other DICOM file without PixelData (a structured report, a presentation state, an
//    encapsulated PDF) is an InputError naming that file (field "PixelData"): a series folder
//    holds the images only.
//  * One series. The images are grouped by SeriesInstanceUID (0020,000E); a folder holding more
//    than one series is an InputError naming the folder (field "SeriesInstanceUID") that lists
//    each UID with its SeriesNumber, SeriesDescription, image count and one file.
//  * One grid. Rows/Columns, PixelSpacing and ImageOrientationPatient must be those of every other
//    image (InputError naming the file that differs and the field).
//  * Slices. The normal is n = row x column of ImageOrientationPatient (DICOM's normal, the order
//    dcm2niix uses); images are grouped into slices by ImagePositionPatient . n and the slices
//    ordered by it, increasing. Slices must be evenly spaced (InputError "ImagePositionPatient").
//    SliceLocation is never used (scanners disagree on its sign and origin).
//  * Phases. Within a slice, images are ordered by TriggerTime (0018,1060, ms); every slice must
//    have the same number of images (InputError naming the folder and field "TriggerTime", the
//    slice and the phase that has no image), distinct TriggerTimes (two images of one slice and
//    one TriggerTime: InputError naming the second file). Frame f holds the f-th image of every
//    slice; its time is the mean TriggerTime of those images.
//  * Geometry. Index i runs along the columns (ImageOrientationPatient's row direction, spacing
//    PixelSpacing[1]), j along the rows (column direction, PixelSpacing[0]), k along the stored
//    slices: the affine's third column is the step between consecutive slices (from
//    ImagePositionPatient, so a positive multiple of n), its origin ImagePositionPatient of slice
//    k = 0. The affine is built in DICOM's LPS and converted to NIfTI RAS once (negated x and y
//    rows). Voxel values are stored * RescaleSlope + RescaleIntercept (0028,1053 / 0028,1052;
//    1 and 0 when absent; a zero slope is an InputError).
//  * Only single-frame grey-level images (NumberOfFrames 1, SamplesPerPixel 1) of 8, 16 or 32
//    bits are read. The read runs first in a forked checking child (GDCM aborts on some damaged
//    files): a crash there is an InputError naming the folder.
//
// The Sunnybrook NIfTI (dcm2nii-era conversion) stores the same slices in the opposite order
// (k flipped, the affine's third column negated and its origin at the other end): the two are the
// same image in world space, not index by index.

/// One image of a DICOM series and where read_dicom_series put it.
struct DicomImageRef {
  std::filesystem::path file;
  int instance_number = -1;      ///< InstanceNumber (0020,0013); -1 when absent
  std::string sop_instance_uid;  ///< SOPInstanceUID (0008,0018); empty when absent
  int slice = 0;                 ///< k in the sequence's frames
  int phase = 0;                 ///< the frame index in the sequence
  double trigger_ms = 0;         ///< its TriggerTime (ms)
};

/// The layout of a DICOM series, from its headers only.
struct DicomSeriesInfo {
  ImageGeometry geometry;              ///< the grid of one frame (NIfTI RAS, mm)
  std::vector<double> times_ms;        ///< per frame: the mean TriggerTime of its images (ms)
  std::vector<DicomImageRef> images;   ///< every image, ordered by slice then phase
  std::string series_uid, series_description;
};

/// The layout of the series in `folder` (headers only, the rules above).
DicomSeriesInfo read_dicom_series_info(const std::filesystem::path& folder);

/// Reads the series in `folder` as a 4D sequence (the rules above); the same as
/// read_sequence(folder).
Sequence4 read_dicom_series(const std::filesystem::path& folder);

}  // namespace proheart
