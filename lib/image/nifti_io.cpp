// NIfTI-1 and NIfTI-2 (.nii, .nii.gz) through nifticlib's nifti2_io (which handles both).
//
// The header is first read and checked here (dims, datatype, sizes against the file) so that
// a lying or hostile header is refused with the field named before nifticlib allocates
// anything; nifticlib then reads the header into a nifti_image (affines, units, scaling,
// byte swapping) and the voxels.

#include <zlib.h>

#include <nifti2_io.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "image/image_io_internal.h"

namespace proheart::detail {
namespace fs = std::filesystem;

namespace {

struct NimDeleter {
  void operator()(nifti_image* nim) const {
    if (nim) nifti_image_free(nim);
  }
};
using NimPtr = std::unique_ptr<nifti_image, NimDeleter>;

/// nifticlib datatype code -> DiskType, or false when not supported.
bool disk_type_from_nifti(int datatype, DiskType& t) {
  switch (datatype) {
    case DT_UINT8: t = DiskType::u8; return true;
    case DT_INT8: t = DiskType::i8; return true;
    case DT_INT16: t = DiskType::i16; return true;
    case DT_UINT16: t = DiskType::u16; return true;
    case DT_INT32: t = DiskType::i32; return true;
    case DT_UINT32: t = DiskType::u32; return true;
    case DT_INT64: t = DiskType::i64; return true;
    case DT_UINT64: t = DiskType::u64; return true;
    case DT_FLOAT32: t = DiskType::f32; return true;
    case DT_FLOAT64: t = DiskType::f64; return true;
    default: return false;
  }
}

int nifti_datatype_of(DiskType t) {
  switch (t) {
    case DiskType::u8: return DT_UINT8;
    case DiskType::i8: return DT_INT8;
    case DiskType::i16: return DT_INT16;
    case DiskType::u16: return DT_UINT16;
    case DiskType::i32: return DT_INT32;
    case DiskType::u32: return DT_UINT32;
    case DiskType::i64: return DT_INT64;
    case DiskType::u64: return DT_UINT64;
    case DiskType::f32: return DT_FLOAT32;
    case DiskType::f64: return DT_FLOAT64;
  }
  return DT_UNKNOWN;
}

template <class S>
S get(const unsigned char* p, bool swap) {
  unsigned char b[sizeof(S)];
  std::memcpy(b, p, sizeof(S));
  if (swap) std::reverse(b, b + sizeof(S));
  S s;
  std::memcpy(&s, b, sizeof(S));
  return s;
}

/// The fields of a raw NIfTI-1/-2 header that decide how much data there is.
struct HeaderCheck {
  int version = 1;
  std::vector<std::int64_t> dims;  // dim[1..dim[0]]
  DiskType type = DiskType::f32;
  std::uint64_t data_bytes = 0;
  std::uint64_t vox_offset = 0;
};

/// Reads the first bytes of the file (decompressing .gz) and checks them; InputError on the
/// field at fault.
HeaderCheck check_header(const fs::path& path) {
  const std::string file = path.string();
  std::array<unsigned char, 540> h{};
  int got = 0;
  {
    gzFile gz = gzopen(file.c_str(), "rb");
    PROHEART_REQUIRE(gz != nullptr, file, "file", "cannot open for reading");
    got = gzread(gz, h.data(), static_cast<unsigned>(h.size()));
    gzclose(gz);
  }
  PROHEART_REQUIRE(got >= 348, file, "sizeof_hdr",
                   "truncated header: " << (got < 0 ? 0 : got) << " bytes, a NIfTI header has 348 or 540");
  HeaderCheck c;
  bool swap = false;
  const auto size_native = get<std::int32_t>(h.data(), false);
  const auto size_swapped = get<std::int32_t>(h.data(), true);
  if (size_native == 348 || size_native == 540) {
    c.version = size_native == 348 ? 1 : 2;
  } else if (size_swapped == 348 || size_swapped == 540) {
    c.version = size_swapped == 348 ? 1 : 2;
    swap = true;
  } else {
    throw InputError(file, "sizeof_hdr",
                     "not a NIfTI file: sizeof_hdr is " + std::to_string(size_native) + ", expected 348 or 540");
  }
  PROHEART_REQUIRE(c.version == 1 || got >= 540, file, "sizeof_hdr",
                   "truncated NIfTI-2 header: " << got << " bytes of 540");
  const unsigned char* magic = c.version == 1 ? h.data() + 344 : h.data() + 4;
  const bool one_file = magic[0] == 'n' && magic[1] == '+' && (magic[2] == '1' || magic[2] == '2');
  const bool two_files = magic[0] == 'n' && magic[1] == 'i' && (magic[2] == '1' || magic[2] == '2');
  PROHEART_REQUIRE(one_file || !two_files, file, "magic",
                   "a .hdr/.img pair header in a .nii file is not supported");
  PROHEART_REQUIRE(one_file, file, "magic", "not a NIfTI-1/-2 single file (magic 'n+1' or 'n+2')");

  std::int64_t dim[8];
  int datatype = 0;
  double vox_offset = 0;
  if (c.version == 1) {
    for (int k = 0; k < 8; ++k) dim[k] = get<std::int16_t>(h.data() + 40 + 2 * k, swap);
    datatype = get<std::int16_t>(h.data() + 70, swap);
    vox_offset = get<float>(h.data() + 108, swap);
  } else {
    for (int k = 0; k < 8; ++k) dim[k] = get<std::int64_t>(h.data() + 16 + 8 * k, swap);
    datatype = get<std::int16_t>(h.data() + 12, swap);
    vox_offset = static_cast<double>(get<std::int64_t>(h.data() + 168, swap));
  }
  PROHEART_REQUIRE(dim[0] >= 1 && dim[0] <= 7, file, "dim[0]",
                   "the number of dimensions must be 1..7, got " << dim[0]);
  PROHEART_REQUIRE(disk_type_from_nifti(datatype, c.type), file, "datatype",
                   "unsupported NIfTI datatype code " << datatype
                       << " (supported: uint8, int8, int16, uint16, int32, uint32, int64, uint64, "
                          "float32, float64)");
  std::vector<std::string> fields;
  for (int k = 1; k <= dim[0]; ++k) {
    c.dims.push_back(dim[k]);
    fields.push_back("dim[" + std::to_string(k) + "]");
  }
  c.data_bytes = checked_data_bytes(file, c.dims, disk_type_size(c.type), fields, "dim");
  const double min_offset = c.version == 1 ? 348 : 540;
  PROHEART_REQUIRE(std::isfinite(vox_offset) && vox_offset >= min_offset && vox_offset < 1e15, file,
                   "vox_offset", "must be at least " << min_offset << ", got " << vox_offset);
  c.vox_offset = static_cast<std::uint64_t>(vox_offset);

  // The data must fit in the file. Compressed: deflate expands at most 1032-fold, which bounds
  // a lying header before anything is allocated; nifticlib's read then catches any shortfall.
  const std::uint64_t size = file_size_of(path);
  const bool gz = nifti_is_gzfile(file.c_str());
  std::ostringstream shape;
  for (std::size_t k = 0; k < c.dims.size(); ++k) shape << (k ? " x " : "") << c.dims[k];
  if (!gz) {
    PROHEART_REQUIRE(size >= c.vox_offset + c.data_bytes, file, "dim",
                     "dims " << shape.str() << " of " << disk_type_name(c.type) << " need "
                             << c.data_bytes << " bytes of voxels from offset " << c.vox_offset
                             << ", the file has " << size << " bytes");
  } else {
    PROHEART_REQUIRE(c.vox_offset + c.data_bytes <= 1032 * size + 1032, file, "dim",
                     "dims " << shape.str() << " of " << disk_type_name(c.type) << " need "
                             << c.data_bytes << " bytes of voxels, more than a " << size
                             << "-byte compressed file can hold");
  }
  return c;
}

double length_unit_to_mm(int xyz_units) {
  switch (xyz_units) {
    case NIFTI_UNITS_METER: return 1000.0;
    case NIFTI_UNITS_MICRON: return 1e-3;
    default: return 1.0;  // mm, or unknown (taken as mm)
  }
}

Mat4 to_mat4(const nifti_dmat44& m) {
  Mat4 a;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a(r, c) = m.m[r][c];
  return a;
}

}  // namespace

RawVolume read_nifti(const fs::path& path, bool with_data) {
  const std::string file = path.string();
  const HeaderCheck hc = check_header(path);

  NimPtr nim(nifti_image_read(file.c_str(), 0));
  PROHEART_REQUIRE(nim != nullptr, file, "header", "nifticlib cannot read the NIfTI header");

  RawVolume r;
  r.file = file;
  r.type = hc.type;
  r.ndim = static_cast<int>(hc.dims.size());
  r.geometry.dims = Vec3i(static_cast<int>(hc.dims.size() > 0 ? hc.dims[0] : 1),
                          static_cast<int>(hc.dims.size() > 1 ? hc.dims[1] : 1),
                          static_cast<int>(hc.dims.size() > 2 ? hc.dims[2] : 1));
  PROHEART_REQUIRE(hc.dims[0] <= INT32_MAX && (hc.dims.size() < 2 || hc.dims[1] <= INT32_MAX) &&
                       (hc.dims.size() < 3 || hc.dims[2] <= INT32_MAX),
                   file, "dim", "spatial dims beyond 2^31 - 1 are not supported");
  r.frames = 1;
  r.frames_field = "dim[4]";
  for (std::size_t k = 3; k < hc.dims.size(); ++k) r.frames *= hc.dims[k];

  // Affine: sform, else qform, else the pixdim diagonal; in mm.
  Mat4 a = Mat4::Identity();
  if (nim->sform_code > 0) {
    a = to_mat4(nim->sto_xyz);
    r.affine_source = "sform";
  } else if (nim->qform_code > 0) {
    a = to_mat4(nim->qto_xyz);
    r.affine_source = "qform";
  } else {
    a.diagonal().head<3>() = Vec3(std::abs(nim->dx) > 0 ? std::abs(nim->dx) : 1.0,
                                  std::abs(nim->dy) > 0 ? std::abs(nim->dy) : 1.0,
                                  std::abs(nim->dz) > 0 ? std::abs(nim->dz) : 1.0);
    r.affine_source = "pixdim";
  }
  const double to_mm = length_unit_to_mm(nim->xyz_units);
  a.block<3, 4>(0, 0) *= to_mm;
  PROHEART_REQUIRE(a.allFinite(), file, r.affine_source, "the affine has non-finite entries");
  PROHEART_REQUIRE(std::abs(a.block<3, 3>(0, 0).determinant()) > 0, file, r.affine_source,
                   "the affine is singular (a zero voxel size or collinear axes)");
  r.geometry.affine = a;

  // Scaling: applied when the slope is set (nonzero, finite) and not the identity.
  const double slope = nim->scl_slope, inter = std::isfinite(nim->scl_inter) ? nim->scl_inter : 0.0;
  if (std::isfinite(slope) && slope != 0 && !(slope == 1 && inter == 0)) {
    r.scaled = true;
    r.slope = slope;
    r.inter = inter;
  }

  // Time: pixdim[4] and toffset in the time unit of xyzt_units.
  double to_ms = 1.0;
  switch (nim->time_units) {
    case NIFTI_UNITS_SEC: to_ms = 1000.0; break;
    case NIFTI_UNITS_MSEC: to_ms = 1.0; break;
    case NIFTI_UNITS_USEC: to_ms = 1e-3; break;
    default:
      if (r.frames > 1)
        PROHEART_WARN(file << ": xyzt_units gives no time unit (code " << nim->time_units
                           << "); pixdim[4] taken as ms");
      break;
  }
  if (r.ndim >= 4) {
    r.frame_interval_ms = std::isfinite(nim->dt) ? std::abs(nim->dt) * to_ms : 0.0;
    r.toffset_ms = std::isfinite(nim->toffset) ? nim->toffset * to_ms : 0.0;
  }

  if (with_data) {
    // Read through nifticlib's znz layer rather than nifti_image_load, which silently replaces
    // non-finite floats by 0: the caller warns about them with their position.
    r.bytes.resize(hc.data_bytes);
    znzFile fp = znzopen(file.c_str(), "rb", nifti_is_gzfile(file.c_str()));
    PROHEART_REQUIRE(!znz_isnull(fp), file, "file", "cannot open for reading");
    const bool positioned = znzseek(fp, static_cast<znz_off_t>(hc.vox_offset), SEEK_SET) >= 0;
    const std::size_t got = positioned ? znzread(r.bytes.data(), 1, r.bytes.size(), fp) : 0;
    znzclose(fp);
    // zlib's gzread reports a damaged stream (bad CRC, bad deflate data) as -1, which znzread
    // hands back as SIZE_MAX: that is corruption, not truncation.
    PROHEART_REQUIRE(got <= r.bytes.size(), file, "data",
                     "corrupt compressed data (gzip stream damaged: bad CRC or deflate data)");
    PROHEART_REQUIRE(got == r.bytes.size(), file, "data",
                     "truncated voxel data: " << got << " of " << hc.data_bytes << " bytes");
    if (nim->swapsize > 1 && nim->byteorder != nifti_short_order())
      nifti_swap_Nbytes(static_cast<std::int64_t>(hc.data_bytes / static_cast<std::uint64_t>(nim->swapsize)),
                        nim->swapsize, r.bytes.data());
  }
  return r;
}

void write_nifti(const VolumeToWrite& v, const fs::path& path, const NiftiWriteOptions& options) {
  const std::string file = path.string();
  const auto& d = v.geometry.dims;
  const std::int64_t nt = static_cast<std::int64_t>(v.frames.size());
  const bool four_d = v.is_sequence || nt > 1;
  const bool needs_n2 = d.maxCoeff() > 32767 || nt > 32767;
  const bool n2 = options.nifti2 || needs_n2;

  // Frame times -> toffset and a uniform pixdim[4] (ms).
  double dt = 0, t0 = 0;
  if (four_d && !v.times_ms.empty()) {
    t0 = v.times_ms.front();
    if (nt > 1) dt = (v.times_ms.back() - v.times_ms.front()) / static_cast<double>(nt - 1);
    for (std::int64_t f = 0; f < nt; ++f) {
      const double expect = t0 + static_cast<double>(f) * dt;
      PROHEART_REQUIRE(std::abs(v.times_ms[static_cast<std::size_t>(f)] - expect) <= 1e-6 * std::max(1.0, std::abs(dt)),
                       file, "times_ms",
                       "NIfTI stores uniformly spaced frames; frame " << f << " is at "
                           << v.times_ms[static_cast<std::size_t>(f)] << " ms, uniform spacing would put it at "
                           << expect << " ms (write .h5 for irregular times)");
    }
  }

  std::int64_t dims[8] = {four_d ? 4 : 3, d.x(), d.y(), d.z(), four_d ? nt : 1, 1, 1, 1};
  if (v.is_vector) {
    PROHEART_ASSERT(nt == 3, "a vector image has 3 components");
    dims[0] = 5;
    dims[4] = 1;
    dims[5] = 3;
  }
  NimPtr nim(nifti_make_new_nim(dims, nifti_datatype_of(v.type), 0));
  PROHEART_ASSERT(nim != nullptr, "nifti_make_new_nim failed");
  if (v.is_vector) nim->intent_code = NIFTI_INTENT_VECTOR;
  nim->nifti_type = n2 ? NIFTI_FTYPE_NIFTI2_1 : NIFTI_FTYPE_NIFTI1_1;

  // sform = the affine; qform = its rotation-and-scale part (exact unless the affine shears).
  const Mat4& a = v.geometry.affine;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) nim->sto_xyz.m[r][c] = a(r, c);
  nim->sto_ijk = nifti_dmat44_inverse(nim->sto_xyz);
  nim->sform_code = NIFTI_XFORM_SCANNER_ANAT;
  double qb, qc, qd, qx, qy, qz, dx, dy, dz, qfac;
  nifti_dmat44_to_quatern(nim->sto_xyz, &qb, &qc, &qd, &qx, &qy, &qz, &dx, &dy, &dz, &qfac);
  nim->quatern_b = qb;
  nim->quatern_c = qc;
  nim->quatern_d = qd;
  nim->qoffset_x = qx;
  nim->qoffset_y = qy;
  nim->qoffset_z = qz;
  nim->qfac = qfac;
  nim->qform_code = NIFTI_XFORM_SCANNER_ANAT;
  nim->qto_xyz = nifti_quatern_to_dmat44(qb, qc, qd, qx, qy, qz, dx, dy, dz, qfac);
  nim->qto_ijk = nifti_dmat44_inverse(nim->qto_xyz);
  const Vec3 spacing = v.geometry.spacing();
  nim->dx = nim->pixdim[1] = spacing.x();
  nim->dy = nim->pixdim[2] = spacing.y();
  nim->dz = nim->pixdim[3] = spacing.z();
  nim->pixdim[0] = qfac;
  if (four_d && !v.is_vector) {
    nim->dt = nim->pixdim[4] = dt;
    nim->toffset = t0;
  }
  nim->xyz_units = NIFTI_UNITS_MM;
  nim->time_units = NIFTI_UNITS_MSEC;
  nim->scl_slope = 0;
  nim->scl_inter = 0;
  std::snprintf(nim->descrip, sizeof(nim->descrip), "proheart %s", PROHEART_VERSION);

  const std::size_t frame_bytes = v.geometry.voxel_count() * disk_type_size(v.type);

  // The comment extension: esize (a multiple of 16, its 8 header bytes included), ecode 6, the
  // text zero-padded; stored in the byte order of the header (this machine's).
  std::vector<unsigned char> extension;
  if (!options.comment.empty()) {
    const std::int32_t esize = static_cast<std::int32_t>((8 + options.comment.size() + 1 + 15) / 16 * 16);
    const std::int32_t ecode = 6;  // NIFTI_ECODE_COMMENT
    extension.assign(static_cast<std::size_t>(esize), 0);
    std::memcpy(extension.data(), &esize, 4);
    std::memcpy(extension.data() + 4, &ecode, 4);
    std::memcpy(extension.data() + 8, options.comment.data(), options.comment.size());
  }

  // The header comes from nifticlib (nifti_convert_nim2n?hdr); the file is written here with
  // its znz layer, so that every write is checked (nifti_image_write reports failures only on
  // stderr, and nifticlib 3.0 truncates single-file NIfTI-2 headers when it reopens the data).
  AtomicFile out(path);
  const std::string temp = out.temp_path().string();
  const bool gz = nifti_is_gzfile(file.c_str());
  std::vector<unsigned char> header;
  if (n2) {
    nifti_2_header h{};
    PROHEART_ASSERT(nifti_convert_nim2n2hdr(nim.get(), &h) == 0, "nifti_convert_nim2n2hdr failed");
    std::memcpy(h.magic, "n+2\0\r\n\032\n", 8);
    h.vox_offset = static_cast<std::int64_t>(544 + extension.size());
    header.resize(sizeof h);
    std::memcpy(header.data(), &h, sizeof h);
  } else {
    nifti_1_header h{};
    PROHEART_ASSERT(nifti_convert_nim2n1hdr(nim.get(), &h) == 0, "nifti_convert_nim2n1hdr failed");
    std::memcpy(h.magic, "n+1\0", 4);
    h.vox_offset = static_cast<float>(352 + extension.size());
    header.resize(sizeof h);
    std::memcpy(header.data(), &h, sizeof h);
  }
  header.resize(header.size() + 4, 0);  // extension flag, then the extension if any
  if (!extension.empty()) {
    header[header.size() - 4] = 1;
    header.insert(header.end(), extension.begin(), extension.end());
  }
  znzFile fp = znzopen(temp.c_str(), "wb", gz ? 1 : 0);
  PROHEART_REQUIRE(!znz_isnull(fp), file, "output", "cannot open " << temp << " for writing");
  bool ok = znzwrite(header.data(), 1, header.size(), fp) == header.size();
  for (std::int64_t f = 0; ok && f < nt; ++f)
    ok = znzwrite(v.frames[static_cast<std::size_t>(f)], 1, frame_bytes, fp) == frame_bytes;
  const int closed = znzclose(fp);
  PROHEART_REQUIRE(ok && closed == 0, file, "output", "writing failed (disk full?)");
  out.commit();
}

}  // namespace proheart::detail
