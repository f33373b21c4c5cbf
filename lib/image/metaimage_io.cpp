// MetaImage (ITK's MetaIO): .mhd header + data file, or .mha with the data after the header.
//
// Geometry: world(LPS) = Offset + D * diag(ElementSpacing) * index, where column i of D (the
// direction of index axis i) is TransformMatrix[3i .. 3i+2] (MetaIO lists the matrix column by
// column). proheart's affine is in NIfTI RAS, so the x and y rows are negated on the way in and
// out. Reading accepts the MetaIO synonyms Position/Origin (Offset), Rotation/Orientation
// (TransformMatrix), ElementSize (when ElementSpacing is absent) and ElementByteOrderMSB;
// compressed data (CompressedData = True) is a zlib (or gzip) stream.

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/bounds.h"
#include "core/error.h"
#include "core/log.h"
#include "image/image_io_internal.h"

namespace proheart::detail {
namespace fs = std::filesystem;

namespace {

struct MetaType {
  const char* name;
  DiskType type;
};
constexpr MetaType kMetaTypes[] = {
    {"MET_UCHAR", DiskType::u8},  {"MET_CHAR", DiskType::i8},     {"MET_SHORT", DiskType::i16},
    {"MET_USHORT", DiskType::u16}, {"MET_INT", DiskType::i32},     {"MET_UINT", DiskType::u32},
    {"MET_LONG_LONG", DiskType::i64}, {"MET_ULONG_LONG", DiskType::u64},
    {"MET_FLOAT", DiskType::f32},  {"MET_DOUBLE", DiskType::f64},
};

const char* meta_type_name(DiskType t) {
  for (const auto& m : kMetaTypes)
    if (m.type == t) return m.name;
  return "MET_OTHER";
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

struct MetaHeader {
  std::map<std::string, std::pair<std::string, std::string>> fields;  // lower-case key -> (key, value)
  std::uint64_t data_offset = 0;  // .mha: bytes before the data
  bool has(const std::string& k) const { return fields.count(lower(k)) > 0; }
  const std::string& value(const std::string& k) const { return fields.at(lower(k)).second; }
};

/// Reads "Key = Value" lines up to and including ElementDataFile.
MetaHeader read_header(const fs::path& path) {
  const std::string file = path.string();
  std::ifstream in(path, std::ios::binary);
  PROHEART_REQUIRE(in, file, "file", "cannot open for reading");
  MetaHeader h;
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) {
    PROHEART_REQUIRE(++lines <= 1000 && line.size() < 100000, file, "header",
                     "no ElementDataFile line: not a MetaImage header");
    const std::string t = trim(line);
    if (t.empty()) continue;
    const auto eq = t.find('=');
    PROHEART_REQUIRE(eq != std::string::npos, file, "header",
                     "line " << lines << " is not 'Key = Value': " << t.substr(0, 60));
    const std::string key = trim(t.substr(0, eq));
    h.fields[lower(key)] = {key, trim(t.substr(eq + 1))};
    if (lower(key) == "elementdatafile") {
      h.data_offset = static_cast<std::uint64_t>(in.tellg() < 0 ? 0 : static_cast<std::uint64_t>(in.tellg()));
      if (in.eof()) h.data_offset = file_size_of(path);
      return h;
    }
  }
  throw InputError(file, "ElementDataFile", "missing: not a complete MetaImage header");
}

std::vector<double> numbers(const std::string& file, const MetaHeader& h, const std::string& key,
                            std::size_t count) {
  std::istringstream ss(h.value(key));
  std::vector<double> v;
  std::string tok;
  while (ss >> tok) {
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    PROHEART_REQUIRE(end && *end == '\0' && std::isfinite(x), file, key, "'" << tok << "' is not a finite number");
    v.push_back(x);
  }
  PROHEART_REQUIRE(v.size() == count, file, key, "expected " << count << " numbers, got " << v.size());
  return v;
}

bool boolean(const std::string& file, const MetaHeader& h, const std::string& key, bool fallback) {
  if (!h.has(key)) return fallback;
  const std::string v = lower(h.value(key));
  if (v == "true" || v == "1") return true;
  if (v == "false" || v == "0") return false;
  throw InputError(file, key, "expected True or False, got '" + h.value(key) + "'");
}

/// Inflates exactly `out.size()` bytes of a zlib/gzip stream.
void inflate_exact(const std::string& file, const std::vector<unsigned char>& in, std::vector<unsigned char>& out) {
  z_stream z{};
  PROHEART_REQUIRE(inflateInit2(&z, 15 + 32) == Z_OK, file, "CompressedData", "zlib initialisation failed");
  z.next_in = const_cast<Bytef*>(in.data());
  z.avail_in = static_cast<uInt>(in.size());
  std::size_t done = 0;
  int rc = Z_OK;
  while (done < out.size()) {
    const std::size_t chunk = std::min<std::size_t>(out.size() - done, 1u << 30);
    z.next_out = out.data() + done;
    z.avail_out = static_cast<uInt>(chunk);
    rc = inflate(&z, Z_NO_FLUSH);
    done += chunk - z.avail_out;
    if (rc != Z_OK) break;
  }
  inflateEnd(&z);
  PROHEART_REQUIRE(done == out.size(), file, "data",
                   "truncated or corrupt compressed data: " << done << " of " << out.size()
                                                            << " bytes inflated (zlib code " << rc << ")");
}

}  // namespace

RawVolume read_metaimage(const fs::path& path, bool with_data) {
  const std::string file = path.string();
  const MetaHeader h = read_header(path);
  if (h.has("ObjectType"))
    PROHEART_REQUIRE(lower(h.value("ObjectType")) == "image", file, "ObjectType",
                     "expected Image, got '" << h.value("ObjectType") << "'");
  PROHEART_REQUIRE(h.has("NDims"), file, "NDims", "missing");
  const std::vector<double> nd = numbers(file, h, "NDims", 1);
  PROHEART_REQUIRE(nd[0] == std::floor(nd[0]) && nd[0] >= 2 && nd[0] <= 4, file, "NDims",
                   "expected 2, 3 or 4, got " << h.value("NDims"));
  const auto n = static_cast<std::size_t>(nd[0]);
  PROHEART_REQUIRE(h.has("DimSize"), file, "DimSize", "missing");
  const std::vector<double> ds = numbers(file, h, "DimSize", n);
  std::vector<std::int64_t> dims;
  for (double d : ds) {
    PROHEART_REQUIRE(d == std::floor(d) && std::abs(d) < 9e18, file, "DimSize", "'" << h.value("DimSize") << "' are not integers");
    dims.push_back(static_cast<std::int64_t>(d));
  }
  PROHEART_REQUIRE(h.has("ElementType"), file, "ElementType", "missing");
  DiskType type{};
  bool known = false;
  for (const auto& m : kMetaTypes)
    if (h.value("ElementType") == m.name) {
      type = m.type;
      known = true;
    }
  PROHEART_REQUIRE(known, file, "ElementType",
                   "unsupported '" << h.value("ElementType")
                                   << "' (expected MET_UCHAR, MET_CHAR, MET_SHORT, MET_USHORT, MET_INT, "
                                      "MET_UINT, MET_LONG_LONG, MET_ULONG_LONG, MET_FLOAT or MET_DOUBLE)");
  if (h.has("ElementNumberOfChannels"))
    PROHEART_REQUIRE(numbers(file, h, "ElementNumberOfChannels", 1)[0] == 1, file, "ElementNumberOfChannels",
                     "only scalar images are supported, got " << h.value("ElementNumberOfChannels"));
  if (h.has("BinaryData"))
    PROHEART_REQUIRE(boolean(file, h, "BinaryData", true), file, "BinaryData", "ASCII data is not supported");
  const std::vector<std::string> fields(n, "DimSize");
  const std::uint64_t bytes = checked_data_bytes(file, dims, disk_type_size(type), fields, "DimSize");

  RawVolume r;
  r.file = file;
  r.type = type;
  r.ndim = static_cast<int>(n);
  PROHEART_REQUIRE(dims[0] <= INT32_MAX && dims[1] <= INT32_MAX && (n < 3 || dims[2] <= INT32_MAX), file,
                   "DimSize", "spatial dims beyond 2^31 - 1 are not supported");
  r.geometry.dims = Vec3i(static_cast<int>(dims[0]), static_cast<int>(dims[1]), n >= 3 ? static_cast<int>(dims[2]) : 1);
  r.frames = n == 4 ? dims[3] : 1;
  r.frames_field = "DimSize";

  // Geometry (LPS in the file).
  std::vector<double> spacing(n, 1.0), offset(n, 0.0), matrix(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) matrix[i * n + i] = 1.0;
  if (h.has("ElementSpacing")) spacing = numbers(file, h, "ElementSpacing", n);
  else if (h.has("ElementSize")) spacing = numbers(file, h, "ElementSize", n);
  for (const char* k : {"Offset", "Position", "Origin"})
    if (h.has(k)) {
      offset = numbers(file, h, k, n);
      break;
    }
  std::string matrix_key = "TransformMatrix";
  for (const char* k : {"TransformMatrix", "Rotation", "Orientation"})
    if (h.has(k)) {
      matrix = numbers(file, h, k, n * n);
      matrix_key = k;
      break;
    }
  Mat4 lps = Mat4::Identity();
  for (std::size_t c = 0; c < std::min<std::size_t>(n, 3); ++c) {
    PROHEART_REQUIRE(spacing[c] > 0, file, h.has("ElementSpacing") ? "ElementSpacing" : "ElementSize",
                     "spacing must be positive, got " << spacing[c]);
    PROHEART_REQUIRE(plausible_spacing(spacing[c]), file, h.has("ElementSpacing") ? "ElementSpacing" : "ElementSize",
                     "spacing " << spacing[c] << " mm: expected " << kMinSpacingMm << " to " << kMaxSpacingMm << " mm");
    PROHEART_REQUIRE(plausible_coordinate(offset[c]), file, "Offset",
                     "origin " << offset[c] << " mm: expected within +-" << kMaxCoordinateMm << " mm");
    for (std::size_t rr = 0; rr < std::min<std::size_t>(n, 3); ++rr)
      lps(static_cast<int>(rr), static_cast<int>(c)) = matrix[c * n + rr] * spacing[c];
    lps(static_cast<int>(c), 3) = offset[c];
  }
  if (n == 2) lps(2, 2) = 1.0;  // a 2D image is one slice, 1 mm thick
  PROHEART_REQUIRE(std::abs(lps.block<3, 3>(0, 0).determinant()) > 0, file, matrix_key,
                   "the direction matrix is singular");
  Mat4 ras = lps;  // LPS -> RAS: negate x and y
  ras.row(0) *= -1;
  ras.row(1) *= -1;
  r.geometry.affine = ras;
  r.affine_source = "header";
  if (n == 4) r.frame_interval_ms = spacing[3];  // MetaIO has no time unit: taken as ms

  // Data.
  const bool msb = boolean(file, h, h.has("BinaryDataByteOrderMSB") || !h.has("ElementByteOrderMSB")
                                        ? "BinaryDataByteOrderMSB" : "ElementByteOrderMSB", false);
  const bool compressed = boolean(file, h, "CompressedData", false);
  const std::string data_name = h.value("ElementDataFile");
  fs::path data_path;
  std::uint64_t start = 0;
  if (lower(data_name) == "local") {
    data_path = path;
    start = h.data_offset;
  } else {
    PROHEART_REQUIRE(lower(data_name) != "list" && data_name.find('%') == std::string::npos, file,
                     "ElementDataFile", "file lists and patterns are not supported: '" << data_name << "'");
    data_path = fs::path(data_name).is_absolute() ? fs::path(data_name) : path.parent_path() / data_name;
    std::error_code ec;
    PROHEART_REQUIRE(fs::exists(data_path, ec), file, "ElementDataFile",
                     "the data file " << data_path.string() << " does not exist");
    PROHEART_REQUIRE(fs::is_regular_file(data_path, ec), file, "ElementDataFile",
                     "the data file " << data_path.string() << " is not a regular file (a device, pipe or folder)");
  }
  const std::uint64_t size = file_size_of(data_path);
  if (h.has("HeaderSize") && data_path != path) {
    const double hs = numbers(file, h, "HeaderSize", 1)[0];
    if (hs == -1) start = size >= bytes ? size - bytes : 0;  // data at the end of the file
    else {
      PROHEART_REQUIRE(hs >= 0 && hs == std::floor(hs), file, "HeaderSize", "expected -1 or a byte count, got " << hs);
      PROHEART_REQUIRE(hs <= static_cast<double>(size), file, "HeaderSize",
                       hs << " bytes to skip, but " << data_path.filename().string() << " holds only " << size);
      start = static_cast<std::uint64_t>(hs);
    }
  }
  const std::uint64_t available = size > start ? size - start : 0;
  std::uint64_t stored = bytes;
  if (compressed) {
    stored = available;
    if (h.has("CompressedDataSize")) {
      const double cs = numbers(file, h, "CompressedDataSize", 1)[0];
      PROHEART_REQUIRE(cs >= 0 && cs == std::floor(cs) && cs <= static_cast<double>(available), file,
                       "CompressedDataSize", cs << " bytes declared, the file holds " << available);
      stored = static_cast<std::uint64_t>(cs);
    }
    PROHEART_REQUIRE(bytes <= 1032 * stored + 1032, file, "DimSize",
                     "DimSize x " << h.value("ElementType") << " = " << bytes << " bytes, more than "
                                  << stored << " compressed bytes can hold");
  } else {
    PROHEART_REQUIRE(available >= bytes, file, "DimSize",
                     "DimSize " << h.value("DimSize") << " of " << h.value("ElementType") << " need " << bytes
                                << " bytes of data, " << data_path.filename().string() << " holds " << available);
  }
  if (!with_data) return r;

  std::ifstream in(data_path, std::ios::binary);
  PROHEART_REQUIRE(in, file, "ElementDataFile", "cannot open " << data_path.string());
  in.seekg(static_cast<std::streamoff>(start));
  std::vector<unsigned char> raw(stored);
  in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(stored));
  PROHEART_REQUIRE(static_cast<std::uint64_t>(in.gcount()) == stored, file, "data", "truncated data");
  if (compressed) {
    r.bytes.resize(bytes);
    inflate_exact(file, raw, r.bytes);
  } else {
    r.bytes = std::move(raw);
  }
  const std::size_t w = disk_type_size(type);
  if (msb && w > 1)
    for (std::size_t i = 0; i < r.bytes.size(); i += w) std::reverse(r.bytes.begin() + static_cast<std::ptrdiff_t>(i), r.bytes.begin() + static_cast<std::ptrdiff_t>(i + w));
  return r;
}

void write_metaimage(const VolumeToWrite& v, const fs::path& path) {
  const std::string file = path.string();
  PROHEART_REQUIRE(!v.is_sequence, file, "extension", "sequences are written as .nii, .nii.gz or .h5");
  const bool mha = file_extension(path) == ".mha";
  const Mat4& a = v.geometry.affine;
  Mat4 lps = a;  // RAS -> LPS
  lps.row(0) *= -1;
  lps.row(1) *= -1;
  const Vec3 spacing = v.geometry.spacing();
  const Mat3 dir = lps.block<3, 3>(0, 0) * spacing.cwiseInverse().asDiagonal();

  std::ostringstream hdr;
  hdr.precision(17);
  hdr << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
      << "CompressedData = False\nTransformMatrix =";
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) hdr << ' ' << dir(r, c);
  hdr << "\nOffset = " << lps(0, 3) << ' ' << lps(1, 3) << ' ' << lps(2, 3)
      << "\nCenterOfRotation = 0 0 0\nElementSpacing = " << spacing.x() << ' ' << spacing.y() << ' ' << spacing.z()
      << "\nDimSize = " << v.geometry.dims.x() << ' ' << v.geometry.dims.y() << ' ' << v.geometry.dims.z()
      << "\nElementType = " << meta_type_name(v.type) << "\nElementDataFile = ";
  const std::size_t bytes = v.geometry.voxel_count() * disk_type_size(v.type);
  auto write_all = [&](const fs::path& p, const std::string& text, bool with_data) {
    std::ofstream out(p, std::ios::binary);
    PROHEART_REQUIRE(out, file, "output", "cannot open " << p.string() << " for writing");
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (with_data) out.write(static_cast<const char*>(v.frames.front()), static_cast<std::streamsize>(bytes));
    out.close();
    PROHEART_REQUIRE(out, file, "output", "writing " << p.string() << " failed (disk full?)");
  };
  if (mha) {
    AtomicFile out(path);
    write_all(out.temp_path(), hdr.str() + "LOCAL\n", true);
    out.commit();
  } else {
    fs::path raw_path = path;
    raw_path.replace_extension(".raw");
    AtomicFile raw(raw_path), out(path);
    write_all(raw.temp_path(), std::string(), true);
    write_all(out.temp_path(), hdr.str() + raw_path.filename().string() + "\n", false);
    raw.commit();
    out.commit();
  }
}

}  // namespace proheart::detail
