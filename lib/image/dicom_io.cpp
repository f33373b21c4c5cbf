// DICOM series through GDCM: a folder of single-frame images -> a 4D sequence (see
// read_dicom_series in image_io.h). GDCM stays inside this file.

#include <gdcmAttribute.h>
#include <gdcmDirectory.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmPixelFormat.h>
#include <gdcmTrace.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/hdf5.h"
#include "core/log.h"
#include "image/image_io.h"

namespace proheart {
namespace fs = std::filesystem;

namespace {

struct Slice {
  std::string file;
  Vec3 position_lps;   // ImagePositionPatient (mm)
  double along_normal = 0;
  double trigger_ms = 0;
  bool has_trigger = false;
  std::vector<float> values;  // rescaled, x (column) fastest
};

template <class S>
void rescale_into(const std::vector<char>& buf, double slope, double inter, std::vector<float>& out) {
  const std::size_t n = buf.size() / sizeof(S);
  out.resize(n);
  for (std::size_t v = 0; v < n; ++v) {
    S s;
    std::memcpy(&s, buf.data() + v * sizeof(S), sizeof(S));
    out[v] = static_cast<float>(static_cast<double>(s) * slope + inter);
  }
}

}  // namespace

// The read itself; read_dicom_series runs it in a checking child first.
static Sequence4 read_dicom_series_in_process(const fs::path& folder) {
  const std::string where = folder.string();
  std::error_code ec;
  PROHEART_REQUIRE(fs::is_directory(folder, ec), where, "folder", "no such folder");
  gdcm::Trace::WarningOff();
  gdcm::Trace::ErrorOff();

  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(folder, ec))
    if (e.is_regular_file()) names.push_back(e.path().string());
  std::sort(names.begin(), names.end());

  std::vector<Slice> slices;
  Vec3 row_dir = Vec3::Zero(), col_dir = Vec3::Zero();
  double spacing_col = 0, spacing_row = 0;  // along a row (between columns), along a column
  unsigned nx = 0, ny = 0;
  std::string first;
  for (const std::string& name : names) {
    gdcm::ImageReader reader;
    reader.SetFileName(name.c_str());
    if (!reader.Read()) {
      PROHEART_DEBUG(name << ": not a DICOM image, skipped");
      continue;
    }
    const gdcm::Image& img = reader.GetImage();
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    const unsigned* dims = img.GetDimensions();
    PROHEART_REQUIRE(img.GetNumberOfDimensions() == 2 || dims[2] == 1, name, "NumberOfFrames",
                     "only single-frame images are supported, this one has " << dims[2] << " frames");
    PROHEART_REQUIRE(img.GetPixelFormat().GetSamplesPerPixel() == 1, name, "SamplesPerPixel",
                     "only grey-level images are supported");
    PROHEART_REQUIRE(ds.FindDataElement(gdcm::Tag(0x0020, 0x0037)), name, "ImageOrientationPatient", "missing");
    PROHEART_REQUIRE(ds.FindDataElement(gdcm::Tag(0x0020, 0x0032)), name, "ImagePositionPatient", "missing");
    const double* iop = img.GetDirectionCosines();
    const double* ipp = img.GetOrigin();
    const double* sp = img.GetSpacing();
    const Vec3 r(iop[0], iop[1], iop[2]), c(iop[3], iop[4], iop[5]);
    PROHEART_REQUIRE(std::abs(r.norm() - 1) < 1e-3 && std::abs(c.norm() - 1) < 1e-3 && std::abs(r.dot(c)) < 1e-3,
                     name, "ImageOrientationPatient", "not two orthonormal directions");
    if (slices.empty()) {
      first = name;
      row_dir = r.normalized();
      col_dir = c.normalized();
      nx = dims[0];
      ny = dims[1];
      spacing_col = sp[0];
      spacing_row = sp[1];
      PROHEART_REQUIRE(spacing_col > 0 && spacing_row > 0, name, "PixelSpacing", "must be positive");
    } else {
      PROHEART_REQUIRE(dims[0] == nx && dims[1] == ny, name, "Rows/Columns",
                       dims[1] << " x " << dims[0] << ", the first image " << first << " has " << ny << " x " << nx);
      PROHEART_REQUIRE((r - row_dir).norm() < 1e-4 && (c - col_dir).norm() < 1e-4, name, "ImageOrientationPatient",
                       "differs from that of " << first << ": the series mixes orientations");
      PROHEART_REQUIRE(std::abs(sp[0] - spacing_col) < 1e-6 && std::abs(sp[1] - spacing_row) < 1e-6, name,
                       "PixelSpacing", "differs from that of " << first);
    }
    Slice s;
    s.file = name;
    s.position_lps = Vec3(ipp[0], ipp[1], ipp[2]);
    if (ds.FindDataElement(gdcm::Tag(0x0018, 0x1060))) {
      gdcm::Attribute<0x0018, 0x1060> at;
      at.SetFromDataSet(ds);
      s.trigger_ms = at.GetValue();
      s.has_trigger = std::isfinite(s.trigger_ms);
    }
    std::vector<char> buf(img.GetBufferLength());
    PROHEART_REQUIRE(img.GetBuffer(buf.data()), name, "PixelData", "GDCM cannot decode the pixel data");
    const double slope = img.GetSlope(), inter = img.GetIntercept();
    switch (img.GetPixelFormat().GetScalarType()) {
      case gdcm::PixelFormat::UINT8: rescale_into<std::uint8_t>(buf, slope, inter, s.values); break;
      case gdcm::PixelFormat::INT8: rescale_into<std::int8_t>(buf, slope, inter, s.values); break;
      case gdcm::PixelFormat::UINT16: rescale_into<std::uint16_t>(buf, slope, inter, s.values); break;
      case gdcm::PixelFormat::INT16: rescale_into<std::int16_t>(buf, slope, inter, s.values); break;
      case gdcm::PixelFormat::UINT32: rescale_into<std::uint32_t>(buf, slope, inter, s.values); break;
      case gdcm::PixelFormat::INT32: rescale_into<std::int32_t>(buf, slope, inter, s.values); break;
      case gdcm::PixelFormat::FLOAT32: rescale_into<float>(buf, slope, inter, s.values); break;
      case gdcm::PixelFormat::FLOAT64: rescale_into<double>(buf, slope, inter, s.values); break;
      default:
        throw InputError(name, "BitsAllocated", std::string("unsupported pixel type ") +
                                                    img.GetPixelFormat().GetScalarTypeAsString());
    }
    PROHEART_REQUIRE(s.values.size() == static_cast<std::size_t>(nx) * ny, name, "PixelData",
                     s.values.size() << " pixels decoded, Rows x Columns = " << static_cast<std::size_t>(nx) * ny);
    slices.push_back(std::move(s));
    PROHEART_REQUIRE(slices.size() * static_cast<std::uint64_t>(nx) * ny * sizeof(float) <= kMaxImageBytes, where,
                     "folder", "the series exceeds the limit of " << kMaxImageBytes << " bytes");
  }
  PROHEART_REQUIRE(!slices.empty(), where, "folder", "no DICOM image in the folder");

  // Group by position along the slice normal, then order each slice's images by TriggerTime.
  // The normal is column x row, the reverse of DICOM's row x column: slices then come in the
  // order of the reference NIfTI made from the Sunnybrook data (and of dcm2niix-style stacks),
  // whose index->world frame has a negative determinant.
  const Vec3 normal = col_dir.cross(row_dir).normalized();
  for (auto& s : slices) s.along_normal = s.position_lps.dot(normal);
  std::stable_sort(slices.begin(), slices.end(), [](const Slice& a, const Slice& b) {
    return a.along_normal < b.along_normal || (a.along_normal == b.along_normal && a.trigger_ms < b.trigger_ms);
  });
  constexpr double kSameSliceMm = 0.01;
  std::vector<std::vector<const Slice*>> groups;
  for (const auto& s : slices) {
    if (groups.empty() || s.along_normal - groups.back().front()->along_normal > kSameSliceMm) groups.emplace_back();
    groups.back().push_back(&s);
  }
  for (auto& g : groups)
    std::stable_sort(g.begin(), g.end(), [](const Slice* a, const Slice* b) { return a->trigger_ms < b->trigger_ms; });
  const std::size_t phases = groups.front().size();
  for (const auto& g : groups) {
    PROHEART_REQUIRE(g.size() == phases, g.front()->file, "ImagePositionPatient",
                     "the slice at " << g.front()->along_normal << " mm along the normal has " << g.size()
                                     << " images, the first slice has " << phases);
    for (std::size_t p = 0; p < g.size(); ++p) {
      PROHEART_REQUIRE(phases == 1 || g[p]->has_trigger, g[p]->file, "TriggerTime",
                       "missing: needed to order the " << phases << " images of a slice in time");
      PROHEART_REQUIRE((g[p]->position_lps - g.front()->position_lps).norm() < 1e-2 * std::max(1.0, spacing_col),
                       g[p]->file, "ImagePositionPatient",
                       "the images of one slice do not share a position");
      if (p > 0)
        PROHEART_REQUIRE(g[p]->trigger_ms > g[p - 1]->trigger_ms, g[p]->file, "TriggerTime",
                         "two images of one slice have the same TriggerTime " << g[p]->trigger_ms << " ms");
    }
  }
  const std::size_t nz = groups.size();
  Vec3 slice_step = normal;  // one slice: 1 mm along the normal
  if (nz > 1) {
    slice_step = (groups.back().front()->position_lps - groups.front().front()->position_lps) / static_cast<double>(nz - 1);
    for (std::size_t k = 0; k < nz; ++k) {
      const Vec3 expect = groups.front().front()->position_lps + static_cast<double>(k) * slice_step;
      PROHEART_REQUIRE((groups[k].front()->position_lps - expect).norm() <= 0.01 * slice_step.norm() + 1e-3,
                       groups[k].front()->file, "ImagePositionPatient",
                       "slices are not evenly spaced: slice " << k << " is "
                           << (groups[k].front()->position_lps - expect).norm() << " mm off a uniform stack");
    }
  }

  // index (i = column, j = row, k = slice) -> LPS, then RAS (negate x and y).
  Mat4 a = Mat4::Identity();
  a.block<3, 1>(0, 0) = row_dir * spacing_col;
  a.block<3, 1>(0, 1) = col_dir * spacing_row;
  a.block<3, 1>(0, 2) = slice_step;
  a.block<3, 1>(0, 3) = groups.front().front()->position_lps;
  a.row(0) *= -1;
  a.row(1) *= -1;
  ImageGeometry geom;
  geom.dims = Vec3i(static_cast<int>(nx), static_cast<int>(ny), static_cast<int>(nz));
  geom.affine = a;

  Sequence4 seq;
  const std::size_t plane = static_cast<std::size_t>(nx) * ny;
  for (std::size_t p = 0; p < phases; ++p) {
    Image3<float> frame(geom);
    double t = 0;
    for (std::size_t k = 0; k < nz; ++k) {
      std::copy(groups[k][p]->values.begin(), groups[k][p]->values.end(), frame.data() + k * plane);
      t += groups[k][p]->trigger_ms;
    }
    seq.frames.push_back(std::move(frame));
    seq.times_ms.push_back(t / static_cast<double>(nz));
  }
  for (std::size_t p = 1; p < phases; ++p)
    PROHEART_REQUIRE(seq.times_ms[p] > seq.times_ms[p - 1], where, "TriggerTime",
                     "mean frame times do not increase at phase " << p);
  PROHEART_DEBUG(where << ": " << nx << " x " << ny << " x " << nz << " voxels, " << phases << " frames from "
                      << slices.size() << " DICOM images");
  return seq;
}

Sequence4 read_dicom_series(const fs::path& folder) {
  // Debian's GDCM 3.0 keeps its assertions: a damaged file meta header aborts the process
  // inside gdcm::Reader::Read (found by fuzz/fuzz_dicom). As with libhdf5, the same read first
  // runs in a forked child, and a crash there is an InputError naming the folder.
  h5::check_in_child(folder, [&] { (void)read_dicom_series_in_process(folder); }, "DICOM file", "GDCM");
  return read_dicom_series_in_process(folder);
}

}  // namespace proheart
