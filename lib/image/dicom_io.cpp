// DICOM series through GDCM: a folder of single-frame images -> a 4D sequence (see
// read_dicom_series and the folder rules in image_io.h). GDCM stays inside this file.
//
// Two passes over the folder: every file is classified (not DICOM: skipped with a warning;
// DICOMDIR: skipped; DICOM without pixel data: InputError; image: kept), the kept images are
// grouped by SeriesInstanceUID (more than one series: InputError), then ordered into slices
// along the DICOM normal and into phases by TriggerTime. The geometry is built in LPS, as DICOM
// gives it, and converted to NIfTI RAS in one place (lps_to_ras).

#include <gdcmAttribute.h>
#include <gdcmDataSet.h>
#include <gdcmFile.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmMediaStorage.h>
#include <gdcmPixelFormat.h>
#include <gdcmReader.h>
#include <gdcmTrace.h>
#include <gdcmUIDs.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/hdf5.h"
#include "core/log.h"
#include "image/image_io.h"
#include "image/image_io_internal.h"

namespace proheart {
namespace fs = std::filesystem;

namespace {

using detail::DiskType;

/// The one LPS -> RAS conversion of the DICOM reader: negate the x and y rows of the affine.
Mat4 lps_to_ras(const Mat4& lps) {
  Mat4 ras = lps;
  ras.row(0) *= -1;
  ras.row(1) *= -1;
  return ras;
}

/// One image file of the folder, as read from its header (and its pixels when asked).
struct DicomImage {
  std::string file;
  std::string series_uid, series_description, series_number, sop_uid;
  int instance_number = -1;
  Vec3 row_dir = Vec3::Zero(), col_dir = Vec3::Zero();  // ImageOrientationPatient (LPS)
  Vec3 position_lps = Vec3::Zero();                     // ImagePositionPatient (mm)
  double spacing_i = 0, spacing_j = 0;  // between columns, between rows (mm)
  unsigned columns = 0, rows = 0;
  double trigger_ms = 0;
  bool has_trigger = false;
  double slope = 1, inter = 0;
  DiskType type = DiskType::i16;
  std::vector<unsigned char> pixels;  // stored values, x (column) fastest; empty if header only
  double along_normal = 0;
};

/// A tag's value as text (trailing NULs and spaces trimmed); nullopt when absent or empty.
std::optional<std::string> tag_text(const gdcm::DataSet& ds, const gdcm::Tag& tag) {
  if (!ds.FindDataElement(tag)) return std::nullopt;
  const gdcm::DataElement& de = ds.GetDataElement(tag);
  const gdcm::ByteValue* bv = de.GetByteValue();
  if (!bv || bv->GetLength() == 0) return std::nullopt;
  std::string s(bv->GetPointer(), bv->GetLength());
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  std::size_t b = 0;
  while (b < s.size() && s[b] == ' ') ++b;
  s.erase(0, b);
  if (s.empty()) return std::nullopt;
  return s;
}

/// The numbers of a DS or IS value ("a\b\c"); InputError naming the field unless there are
/// exactly `count` finite numbers. nullopt when the tag is absent.
std::optional<std::vector<double>> tag_numbers(const gdcm::DataSet& ds, const gdcm::Tag& tag, std::size_t count,
                                               const std::string& file, const std::string& field) {
  const auto text = tag_text(ds, tag);
  if (!text) return std::nullopt;
  std::vector<double> v;
  std::size_t start = 0;
  for (;;) {
    const std::size_t end = text->find('\\', start);
    const std::string part = text->substr(start, end == std::string::npos ? std::string::npos : end - start);
    const char* p = part.c_str();
    char* stop = nullptr;
    const double x = std::strtod(p, &stop);
    while (stop && *stop == ' ') ++stop;
    PROHEART_REQUIRE(stop != p && stop && *stop == '\0' && std::isfinite(x), file, field,
                     "expected " << count << " finite number" << (count > 1 ? "s" : "") << ", got '" << *text << "'");
    v.push_back(x);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  PROHEART_REQUIRE(v.size() == count, file, field,
                   "expected " << count << " number" << (count > 1 ? "s" : "") << ", got " << v.size() << " ('" << *text
                               << "')");
  return v;
}

template <std::uint16_t G, std::uint16_t E>
std::optional<unsigned> tag_us(const gdcm::DataSet& ds) {
  const gdcm::Tag tag(G, E);
  if (!ds.FindDataElement(tag) || ds.GetDataElement(tag).IsEmpty()) return std::nullopt;
  gdcm::Attribute<G, E> at;
  at.SetFromDataSet(ds);
  return static_cast<unsigned>(at.GetValue());
}

bool has_dicm_preamble(const std::string& file) {
  std::ifstream f(file, std::ios::binary);
  char b[132];
  if (!f.read(b, sizeof b)) return false;
  return std::memcmp(b + 128, "DICM", 4) == 0;
}

DiskType disk_type_of(const gdcm::PixelFormat& pf, const std::string& file) {
  switch (pf.GetScalarType()) {
    case gdcm::PixelFormat::UINT8: return DiskType::u8;
    case gdcm::PixelFormat::INT8: return DiskType::i8;
    case gdcm::PixelFormat::UINT16: return DiskType::u16;
    case gdcm::PixelFormat::INT16: return DiskType::i16;
    case gdcm::PixelFormat::UINT32: return DiskType::u32;
    case gdcm::PixelFormat::INT32: return DiskType::i32;
    case gdcm::PixelFormat::FLOAT32: return DiskType::f32;
    case gdcm::PixelFormat::FLOAT64: return DiskType::f64;
    default:
      throw InputError(file, "BitsAllocated",
                       std::string("unsupported pixel type ") + pf.GetScalarTypeAsString());
  }
}

enum class FileKind { not_dicom, dicomdir, image };

/// Reads one file's header (and pixels when `with_data`) into `out`. Returns what the file is;
/// throws InputError for a DICOM file that is not an image or a damaged image.
FileKind read_one(const std::string& name, bool with_data, DicomImage& out) {
  gdcm::ImageReader image_reader;
  gdcm::Reader plain_reader;
  const gdcm::File* file = nullptr;
  bool image_read = false;
  if (with_data) {
    image_reader.SetFileName(name.c_str());
    image_read = image_reader.Read();
    if (image_read) file = &image_reader.GetFile();
  }
  if (!file) {
    plain_reader.SetFileName(name.c_str());
    if (!plain_reader.Read()) {
      PROHEART_REQUIRE(!has_dicm_preamble(name), name, "file",
                       "a DICOM file (it has the DICM preamble) that GDCM cannot parse: damaged or truncated");
      return FileKind::not_dicom;
    }
    file = &plain_reader.GetFile();
  }
  const gdcm::DataSet& ds = file->GetDataSet();
  gdcm::MediaStorage ms;
  ms.SetFromFile(*file);
  const auto sop_class = tag_text(ds, gdcm::Tag(0x0008, 0x0016));
  const auto meta_class = tag_text(file->GetHeader(), gdcm::Tag(0x0002, 0x0002));
  const std::string dicomdir_uid = "1.2.840.10008.1.3.10";
  if (ms == gdcm::MediaStorage::MediaStorageDirectoryStorage || sop_class == dicomdir_uid ||
      meta_class == dicomdir_uid)
    return FileKind::dicomdir;
  if (!ds.FindDataElement(gdcm::Tag(0x7fe0, 0x0010))) {
    std::string what = sop_class.value_or(meta_class.value_or(""));
    if (!what.empty()) {
      gdcm::UIDs uid;
      if (uid.SetFromUID(what.c_str()) && uid.GetName() && *uid.GetName()) what = std::string(uid.GetName()) + " (" + what + ")";
    }
    const auto modality = tag_text(ds, gdcm::Tag(0x0008, 0x0060));
    throw InputError(name, "PixelData",
                     "a DICOM file that is not an image (no pixel data" +
                         (what.empty() ? std::string() : ", SOP class " + what) +
                         (modality ? ", Modality " + *modality : std::string()) +
                         "): a series folder must hold the images only");
  }
  out.file = name;
  out.series_uid = tag_text(ds, gdcm::Tag(0x0020, 0x000e)).value_or("");
  out.series_description = tag_text(ds, gdcm::Tag(0x0008, 0x103e)).value_or("");
  out.series_number = tag_text(ds, gdcm::Tag(0x0020, 0x0011)).value_or("");
  out.sop_uid = tag_text(ds, gdcm::Tag(0x0008, 0x0018)).value_or("");
  if (const auto in = tag_numbers(ds, gdcm::Tag(0x0020, 0x0013), 1, name, "InstanceNumber")) {
    PROHEART_REQUIRE(std::abs((*in)[0]) < 1e9 && (*in)[0] == std::floor((*in)[0]), name, "InstanceNumber",
                     "expected an integer, got " << (*in)[0]);
    out.instance_number = static_cast<int>((*in)[0]);
  }
  if (const auto frames = tag_numbers(ds, gdcm::Tag(0x0028, 0x0008), 1, name, "NumberOfFrames"))
    PROHEART_REQUIRE((*frames)[0] == 1, name, "NumberOfFrames",
                     "only single-frame images are supported, this one has " << (*frames)[0] << " frames");
  const auto samples = tag_us<0x0028, 0x0002>(ds);
  PROHEART_REQUIRE(samples.value_or(1) == 1, name, "SamplesPerPixel",
                   "only grey-level images are supported, this one has " << *samples << " samples per pixel");
  const auto rows = tag_us<0x0028, 0x0010>(ds), cols = tag_us<0x0028, 0x0011>(ds);
  PROHEART_REQUIRE(rows && *rows > 0, name, "Rows", "missing or zero");
  PROHEART_REQUIRE(cols && *cols > 0, name, "Columns", "missing or zero");
  out.rows = *rows;
  out.columns = *cols;
  const auto iop = tag_numbers(ds, gdcm::Tag(0x0020, 0x0037), 6, name, "ImageOrientationPatient");
  PROHEART_REQUIRE(iop, name, "ImageOrientationPatient", "missing");
  const auto ipp = tag_numbers(ds, gdcm::Tag(0x0020, 0x0032), 3, name, "ImagePositionPatient");
  PROHEART_REQUIRE(ipp, name, "ImagePositionPatient", "missing");
  const auto ps = tag_numbers(ds, gdcm::Tag(0x0028, 0x0030), 2, name, "PixelSpacing");
  PROHEART_REQUIRE(ps, name, "PixelSpacing", "missing");
  const Vec3 r((*iop)[0], (*iop)[1], (*iop)[2]), c((*iop)[3], (*iop)[4], (*iop)[5]);
  PROHEART_REQUIRE(std::abs(r.norm() - 1) < 1e-3 && std::abs(c.norm() - 1) < 1e-3 && std::abs(r.dot(c)) < 1e-3, name,
                   "ImageOrientationPatient", "not two orthonormal directions");
  out.row_dir = r.normalized();
  out.col_dir = c.normalized();
  out.position_lps = Vec3((*ipp)[0], (*ipp)[1], (*ipp)[2]);
  PROHEART_REQUIRE(std::abs(out.position_lps.maxCoeff()) < 1e6 && std::abs(out.position_lps.minCoeff()) < 1e6, name,
                   "ImagePositionPatient", "beyond 1 km from the scanner's origin");
  // PixelSpacing is (between rows, between columns): its second value is the step along i.
  out.spacing_j = (*ps)[0];
  out.spacing_i = (*ps)[1];
  PROHEART_REQUIRE(out.spacing_i > 1e-6 && out.spacing_j > 1e-6 && out.spacing_i < 1e5 && out.spacing_j < 1e5, name,
                   "PixelSpacing", "must be positive and plausible (mm), got " << (*ps)[0] << "\\" << (*ps)[1]);
  if (const auto t = tag_numbers(ds, gdcm::Tag(0x0018, 0x1060), 1, name, "TriggerTime")) {
    out.trigger_ms = (*t)[0];
    out.has_trigger = true;
  }
  if (const auto s = tag_numbers(ds, gdcm::Tag(0x0028, 0x1053), 1, name, "RescaleSlope")) {
    PROHEART_REQUIRE((*s)[0] != 0, name, "RescaleSlope", "must be nonzero");
    out.slope = (*s)[0];
  }
  if (const auto b = tag_numbers(ds, gdcm::Tag(0x0028, 0x1052), 1, name, "RescaleIntercept")) out.inter = (*b)[0];

  if (!with_data) {
    // The stored type from the header (GDCM's reading of BitsAllocated / PixelRepresentation).
    gdcm::Attribute<0x0028, 0x0100> bits_alloc{};
    gdcm::Attribute<0x0028, 0x0103> repr{};
    PROHEART_REQUIRE(ds.FindDataElement(bits_alloc.GetTag()), name, "BitsAllocated", "missing");
    bits_alloc.SetFromDataSet(ds);
    if (ds.FindDataElement(repr.GetTag())) repr.SetFromDataSet(ds);
    const unsigned bits = bits_alloc.GetValue();
    const bool is_signed = repr.GetValue() == 1;
    PROHEART_REQUIRE(bits == 8 || bits == 16 || bits == 32, name, "BitsAllocated",
                     "unsupported: " << bits << " (8, 16 or 32 expected)");
    out.type = bits == 8 ? (is_signed ? DiskType::i8 : DiskType::u8)
               : bits == 16 ? (is_signed ? DiskType::i16 : DiskType::u16)
                            : (is_signed ? DiskType::i32 : DiskType::u32);
    return FileKind::image;
  }
  PROHEART_REQUIRE(image_read, name, "PixelData", "GDCM cannot decode the image");
  const gdcm::Image& img = image_reader.GetImage();
  const unsigned* dims = img.GetDimensions();
  PROHEART_REQUIRE(dims[0] == out.columns && dims[1] == out.rows, name, "Rows/Columns",
                   "GDCM decodes " << dims[1] << " x " << dims[0] << " pixels, the header says " << out.rows << " x "
                                   << out.columns);
  PROHEART_REQUIRE(img.GetNumberOfDimensions() == 2 || dims[2] == 1, name, "NumberOfFrames",
                   "only single-frame images are supported, this one has " << dims[2] << " frames");
  PROHEART_REQUIRE(img.GetPixelFormat().GetSamplesPerPixel() == 1, name, "SamplesPerPixel",
                   "only grey-level images are supported");
  out.type = disk_type_of(img.GetPixelFormat(), name);
  const std::size_t want = static_cast<std::size_t>(out.columns) * out.rows * detail::disk_type_size(out.type);
  PROHEART_REQUIRE(img.GetBufferLength() == want, name, "PixelData",
                   img.GetBufferLength() << " bytes decoded, Rows x Columns x BitsAllocated need " << want);
  out.pixels.resize(want);
  PROHEART_REQUIRE(img.GetBuffer(reinterpret_cast<char*>(out.pixels.data())), name, "PixelData",
                   "GDCM cannot decode the pixel data");
  return FileKind::image;
}

std::string describe_series(const std::string& uid, const std::vector<const DicomImage*>& images) {
  std::ostringstream os;
  os << (uid.empty() ? std::string("(no SeriesInstanceUID)") : uid) << " (";
  const DicomImage& a = *images.front();
  if (!a.series_number.empty()) os << "SeriesNumber " << a.series_number << ", ";
  if (!a.series_description.empty()) os << "SeriesDescription '" << a.series_description << "', ";
  os << images.size() << " image" << (images.size() > 1 ? "s" : "") << ", e.g. "
     << fs::path(a.file).filename().string() << ")";
  return os.str();
}

std::string lps_text(const Vec3& p) {
  std::ostringstream os;
  os << p.x() << "\\" << p.y() << "\\" << p.z();
  return os.str();
}

/// The series of a folder: its images ordered into slices and phases, its geometry, and (when
/// read with data) the volume.
struct Series {
  DicomSeriesInfo info;
  detail::RawVolume raw;
};

Series read_series_in_process(const fs::path& folder, bool with_data) {
  const std::string where = folder.string();
  std::error_code ec;
  PROHEART_REQUIRE(fs::is_directory(folder, ec), where, "folder", "no such folder");
  gdcm::Trace::WarningOff();
  gdcm::Trace::ErrorOff();

  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(folder, ec))
    if (e.is_regular_file()) names.push_back(e.path().string());
  PROHEART_REQUIRE(!ec, where, "folder", "cannot list it: " << ec.message());
  std::sort(names.begin(), names.end());  // deterministic messages; the result does not depend on names

  std::vector<DicomImage> images;
  std::uint64_t bytes = 0;
  std::vector<std::string> skipped;
  for (const std::string& name : names) {
    DicomImage im;
    const FileKind kind = read_one(name, with_data, im);
    if (kind == FileKind::not_dicom) {
      skipped.push_back(fs::path(name).filename().string());
      continue;
    }
    if (kind == FileKind::dicomdir) {
      PROHEART_INFO(name << ": a DICOMDIR (the index of a DICOM medium), skipped: the images are read from the folder");
      continue;
    }
    bytes += static_cast<std::uint64_t>(im.columns) * im.rows * sizeof(float);
    PROHEART_REQUIRE(bytes <= kMaxImageBytes, where, "folder",
                     "the series exceeds the limit of " << kMaxImageBytes << " bytes");
    images.push_back(std::move(im));
  }
  if (!skipped.empty()) {
    std::ostringstream os;
    for (std::size_t n = 0; n < skipped.size() && n < 5; ++n) os << (n ? ", " : "") << skipped[n];
    if (skipped.size() > 5) os << ", ...";
    PROHEART_WARN(where << ": " << skipped.size() << " file" << (skipped.size() > 1 ? "s" : "")
                        << " that GDCM does not read as DICOM skipped (" << os.str() << ")");
  }
  PROHEART_REQUIRE(!images.empty(), where, "folder",
                   "no DICOM image in the folder (" << names.size() << " files, " << skipped.size()
                                                    << " of them not DICOM)");

  // One series per folder.
  std::map<std::string, std::vector<const DicomImage*>> by_series;
  for (const auto& im : images) by_series[im.series_uid].push_back(&im);
  if (by_series.size() > 1) {
    std::ostringstream os;
    std::size_t n = 0;
    for (const auto& [uid, list] : by_series) {
      if (n == 3) {
        os << " and " << by_series.size() - 3 << " more";
        break;
      }
      os << (n == 0 ? "" : n + 1 == by_series.size() ? " and " : ", ") << describe_series(uid, list);
      ++n;
    }
    throw InputError(where, "SeriesInstanceUID",
                     "the folder holds " + std::to_string(by_series.size()) + " series: " + os.str() +
                         "; give a folder with the images of one series");
  }

  // One grid and one orientation for every image.
  const DicomImage& first = images.front();
  for (const auto& im : images) {
    PROHEART_REQUIRE(im.rows == first.rows && im.columns == first.columns, im.file, "Rows/Columns",
                     im.rows << " x " << im.columns << ", the image " << first.file << " of the same series has "
                             << first.rows << " x " << first.columns);
    PROHEART_REQUIRE((im.row_dir - first.row_dir).norm() < 1e-4 && (im.col_dir - first.col_dir).norm() < 1e-4,
                     im.file, "ImageOrientationPatient",
                     "differs from that of " << first.file << ": the series mixes orientations");
    PROHEART_REQUIRE(std::abs(im.spacing_i - first.spacing_i) < 1e-6 && std::abs(im.spacing_j - first.spacing_j) < 1e-6,
                     im.file, "PixelSpacing", "differs from that of " << first.file);
  }

  // Slices along the DICOM normal n = row x column (as dcm2niix orders them), then phases by
  // TriggerTime within a slice.
  const Vec3 normal = first.row_dir.cross(first.col_dir).normalized();
  for (auto& im : images) im.along_normal = im.position_lps.dot(normal);
  std::vector<DicomImage*> order;
  for (auto& im : images) order.push_back(&im);
  std::stable_sort(order.begin(), order.end(), [](const DicomImage* a, const DicomImage* b) {
    return a->along_normal < b->along_normal || (a->along_normal == b->along_normal && a->trigger_ms < b->trigger_ms);
  });
  constexpr double kSameSliceMm = 0.01;
  std::vector<std::vector<DicomImage*>> slices;
  for (DicomImage* im : order) {
    if (slices.empty() || im->along_normal - slices.back().front()->along_normal > kSameSliceMm) slices.emplace_back();
    slices.back().push_back(im);
  }
  for (auto& s : slices)
    std::stable_sort(s.begin(), s.end(), [](const DicomImage* a, const DicomImage* b) { return a->trigger_ms < b->trigger_ms; });
  std::size_t phases = 0, full = 0;
  for (std::size_t k = 0; k < slices.size(); ++k)
    if (slices[k].size() > phases) phases = slices[k].size(), full = k;
  for (std::size_t k = 0; k < slices.size(); ++k) {
    const auto& s = slices[k];
    for (std::size_t p = 0; p < s.size(); ++p) {
      PROHEART_REQUIRE(phases == 1 || s[p]->has_trigger, s[p]->file, "TriggerTime",
                       "missing: needed to order the " << s.size() << " images of a slice in time");
      PROHEART_REQUIRE((s[p]->position_lps - s.front()->position_lps).norm() < 1e-2 * std::max(1.0, first.spacing_i),
                       s[p]->file, "ImagePositionPatient",
                       "the images of one slice do not share a position (" << lps_text(s[p]->position_lps) << " and "
                                                                          << lps_text(s.front()->position_lps) << " in "
                                                                          << s.front()->file << ")");
      if (p > 0)
        PROHEART_REQUIRE(s[p]->trigger_ms > s[p - 1]->trigger_ms, s[p]->file, "TriggerTime",
                         "the same TriggerTime " << s[p]->trigger_ms << " ms as " << s[p - 1]->file
                                                 << " at the same slice position: two images of one phase");
    }
  }
  for (std::size_t k = 0; k < slices.size(); ++k) {
    const auto& s = slices[k];
    if (s.size() != phases) {
      // Name the phase that is missing: the first TriggerTime of the fullest slice with no image
      // within half a frame interval on this one.
      const auto& f = slices[full];
      std::ostringstream missing;
      for (std::size_t p = 0; p < f.size(); ++p) {
        const double half = 0.5 * (p + 1 < f.size() ? f[p + 1]->trigger_ms - f[p]->trigger_ms
                                                     : f[p]->trigger_ms - f[p - 1]->trigger_ms);
        const bool found = std::any_of(s.begin(), s.end(), [&](const DicomImage* im) {
          return std::abs(im->trigger_ms - f[p]->trigger_ms) < half;
        });
        if (!found) {
          missing << ": phase " << p << " (TriggerTime " << f[p]->trigger_ms << " ms in " << f[p]->file
                  << ") has no image at this position";
          break;
        }
      }
      throw InputError(where, "TriggerTime",
                       "the slice at ImagePositionPatient " + lps_text(s.front()->position_lps) + " (e.g. " +
                           s.front()->file + ") has " + std::to_string(s.size()) + " image" +
                           (s.size() > 1 ? "s" : "") + ", another slice has " + std::to_string(phases) +
                           missing.str());
    }
  }
  const std::size_t nz = slices.size();
  Vec3 slice_step = normal;  // one slice: 1 mm along the normal
  if (nz > 1) {
    slice_step = (slices.back().front()->position_lps - slices.front().front()->position_lps) / static_cast<double>(nz - 1);
    for (std::size_t k = 0; k < nz; ++k) {
      const Vec3 expect = slices.front().front()->position_lps + static_cast<double>(k) * slice_step;
      PROHEART_REQUIRE((slices[k].front()->position_lps - expect).norm() <= 0.01 * slice_step.norm() + 1e-3,
                       slices[k].front()->file, "ImagePositionPatient",
                       "slices are not evenly spaced: slice " << k << " is "
                           << (slices[k].front()->position_lps - expect).norm() << " mm off a uniform stack");
    }
  }

  // index (i = column, j = row, k = slice along the normal) -> LPS, then RAS. The in-plane
  // directions are those of the image at slice 0, phase 0 (scanners round them per image), so the
  // result does not depend on which file came first.
  const DicomImage& origin = *slices.front().front();
  Mat4 lps = Mat4::Identity();
  lps.block<3, 1>(0, 0) = origin.row_dir * first.spacing_i;
  lps.block<3, 1>(0, 1) = origin.col_dir * first.spacing_j;
  lps.block<3, 1>(0, 2) = slice_step;
  lps.block<3, 1>(0, 3) = origin.position_lps;

  Series out;
  DicomSeriesInfo& info = out.info;
  info.geometry.dims = Vec3i(static_cast<int>(first.columns), static_cast<int>(first.rows), static_cast<int>(nz));
  info.geometry.affine = lps_to_ras(lps);
  info.series_uid = first.series_uid;
  info.series_description = first.series_description;
  for (std::size_t p = 0; p < phases; ++p) {
    double t = 0;
    for (std::size_t k = 0; k < nz; ++k) t += slices[k][p]->trigger_ms;
    info.times_ms.push_back(t / static_cast<double>(nz));
  }
  for (std::size_t p = 1; p < phases; ++p)
    PROHEART_REQUIRE(info.times_ms[p] > info.times_ms[p - 1], where, "TriggerTime",
                     "mean frame times do not increase at phase " << p);
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t p = 0; p < phases; ++p) {
      const DicomImage& im = *slices[k][p];
      DicomImageRef ref;
      ref.file = im.file;
      ref.instance_number = im.instance_number;
      ref.sop_instance_uid = im.sop_uid;
      ref.slice = static_cast<int>(k);
      ref.phase = static_cast<int>(p);
      ref.trigger_ms = im.trigger_ms;
      info.images.push_back(std::move(ref));
    }

  detail::RawVolume& raw = out.raw;
  raw.file = where;
  raw.geometry = info.geometry;
  raw.ndim = phases > 1 ? 4 : 3;
  raw.frames = static_cast<std::int64_t>(phases);
  raw.times_ms = info.times_ms;
  raw.frame_interval_ms = phases > 1 ? (info.times_ms.back() - info.times_ms.front()) / static_cast<double>(phases - 1) : 0;
  raw.affine_source = "header";
  raw.frames_field = "frames";
  // Stored type: the images' own when they share it and one rescale (applied by the converter);
  // float32 of the rescaled values otherwise.
  bool uniform = true;
  for (const auto& im : images)
    uniform = uniform && im.type == first.type && im.slope == first.slope && im.inter == first.inter;
  raw.type = uniform ? first.type : DiskType::f32;
  raw.scaled = uniform && (first.slope != 1 || first.inter != 0);
  raw.slope = first.slope;
  raw.inter = first.inter;
  if (with_data) {
    const std::size_t plane = static_cast<std::size_t>(first.columns) * first.rows;
    const std::size_t w = detail::disk_type_size(raw.type);
    raw.bytes.resize(phases * nz * plane * w);
    for (std::size_t p = 0; p < phases; ++p)
      for (std::size_t k = 0; k < nz; ++k) {
        const DicomImage& im = *slices[k][p];
        unsigned char* dst = raw.bytes.data() + (p * nz + k) * plane * w;
        if (uniform) {
          std::memcpy(dst, im.pixels.data(), plane * w);
          continue;
        }
        const std::size_t iw = detail::disk_type_size(im.type);
        for (std::size_t v = 0; v < plane; ++v) {
          const double x = detail::stored_value(im.pixels.data() + v * iw, im.type) * im.slope + im.inter;
          const float f = static_cast<float>(x);
          std::memcpy(dst + v * w, &f, sizeof f);
        }
      }
  }
  PROHEART_DEBUG(where << ": " << first.columns << " x " << first.rows << " x " << nz << " voxels, " << phases
                       << " frames from " << images.size() << " DICOM images of series " << first.series_uid);
  return out;
}

/// Debian's GDCM 3.0 keeps its assertions: a damaged file meta header aborts the process inside
/// gdcm::Reader::Read (found by fuzz/fuzz_dicom). As with libhdf5, the same read first runs in a
/// forked child, and a crash there is an InputError. When GDCM crashes (or loops) on the folder, each file is read alone in its own checking child
/// to name the one at fault.
Series read_series(const fs::path& folder, bool with_data) {
  try {
    h5::check_in_child(folder, [&] { (void)read_series_in_process(folder, with_data); }, "DICOM file", "GDCM");
  } catch (const InputError& e) {
    if (e.file() != folder.string() || !e.field().empty()) throw;  // an ordinary refusal, already named
    std::error_code ec;
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(folder, ec))
      if (entry.is_regular_file()) names.push_back(entry.path().string());
    std::sort(names.begin(), names.end());
    for (const std::string& name : names) {
      try {
        h5::check_in_child(name, [&] { DicomImage im; (void)read_one(name, with_data, im); }, "DICOM file", "GDCM");
      } catch (const InputError& one) {
        if (one.file() == name && one.field().empty()) throw;  // this file crashes GDCM
      }
    }
    throw;
  }
  return read_series_in_process(folder, with_data);
}

}  // namespace

namespace detail {
RawVolume read_dicom_folder(const fs::path& folder, bool with_data) { return read_series(folder, with_data).raw; }
}  // namespace detail

DicomSeriesInfo read_dicom_series_info(const fs::path& folder) { return read_series(folder, false).info; }

Sequence4 read_dicom_series(const fs::path& folder) {
  std::error_code ec;
  PROHEART_REQUIRE(fs::is_directory(folder, ec), folder.string(), "folder", "no such folder");
  return read_sequence(folder);
}

}  // namespace proheart
