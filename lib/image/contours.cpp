// Sunnybrook expert contours: parsing, placing on the DICOM series, rasterising (see contours.h).

#include "image/contours.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <tuple>

#include "core/error.h"
#include "core/log.h"

namespace proheart {
namespace fs = std::filesystem;

const char* contour_kind_name(ContourKind kind) { return kind == ContourKind::endo ? "endo" : "epi"; }

namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

/// A line as shown in an error: printable, at most 40 characters.
std::string shown(std::string_view line) {
  std::string s;
  for (char c : line.substr(0, 40)) s += (static_cast<unsigned char>(c) >= 32 && c != 127) ? c : '?';
  if (line.size() > 40) s += "...";
  return s;
}

/// Twice the signed area of a polygon.
double twice_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0;
  for (std::size_t n = 0; n < p.size(); ++n) {
    const auto& u = p[n];
    const auto& v = p[(n + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return a;
}

}  // namespace

std::vector<Eigen::Vector2d> parse_contour_points(std::string_view text, const std::string& file) {
  std::vector<Eigen::Vector2d> points;
  std::size_t line_no = 0, start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    double xy[2];
    int got = 0;
    std::size_t pos = 0;
    bool bad = false;
    for (;;) {
      while (pos < line.size() && is_blank(line[pos])) ++pos;
      if (pos == line.size()) break;
      if (got == 2) {
        bad = true;
        break;
      }
      const char* first = line.data() + pos;
      const char* last = line.data() + line.size();
      if (*first == '+' && first + 1 < last && first[1] != '-' && first[1] != '+') ++first;  // from_chars takes no '+'
      double v = 0;
      const auto [ptr, ec] = std::from_chars(first, last, v);
      if (ptr == first || (ptr != last && !is_blank(*ptr))) {
        bad = true;
        break;
      }
      PROHEART_REQUIRE(ec == std::errc() && std::isfinite(v), file, "line " + std::to_string(line_no),
                       "non-finite coordinate in '" << shown(line) << "': expected two finite numbers 'x y'");
      xy[got++] = v;
      pos = static_cast<std::size_t>(ptr - line.data());
    }
    if (got == 0 && !bad) continue;  // a blank line
    PROHEART_REQUIRE(!bad && got == 2, file, "line " + std::to_string(line_no),
                     "expected two numbers 'x y' (column, row in pixels), got '" << shown(line) << "'");
    points.emplace_back(xy[0], xy[1]);
  }
  PROHEART_REQUIRE(!points.empty(), file, "points", "no points: the contour file is empty");
  PROHEART_REQUIRE(points.size() >= 3, file, "points",
                   "a contour needs 3 points at least, the file has " << points.size());
  PROHEART_REQUIRE(std::abs(twice_area(points)) > 1e-9, file, "points",
                   "the " << points.size() << " points enclose no area (all on one line)");
  return points;
}

std::vector<Eigen::Vector2d> read_contour_points(const fs::path& file) {
  std::error_code ec;
  PROHEART_REQUIRE(fs::is_regular_file(file, ec), file.string(), "file", "no such file");
  const auto size = fs::file_size(file, ec);
  PROHEART_REQUIRE(!ec && size <= (std::uintmax_t{64} << 20), file.string(), "file",
                   "larger than 64 MiB: not a contour file");
  std::ifstream in(file, std::ios::binary);
  std::string text(static_cast<std::size_t>(size), '\0');
  PROHEART_REQUIRE(in.read(text.data(), static_cast<std::streamsize>(text.size())), file.string(), "file",
                   "cannot be read");
  return parse_contour_points(text, file.string());
}

std::vector<std::uint8_t> rasterise_polygon(const std::vector<Eigen::Vector2d>& polygon, int nx, int ny) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(std::max(nx, 0)) * static_cast<std::size_t>(std::max(ny, 0)), 0);
  const std::size_t n = polygon.size();
  for (const auto& p : polygon)
    PROHEART_REQUIRE(std::isfinite(p.x()) && std::isfinite(p.y()) && std::abs(p.x()) <= kMaxContourCoordinate &&
                         std::abs(p.y()) <= kMaxContourCoordinate,
                     "", "points",
                     "point (" << p.x() << ", " << p.y() << ") is not finite or beyond " << kMaxContourCoordinate
                               << " pixels");
  if (n < 3 || nx <= 0 || ny <= 0) return out;
  double ymin = polygon[0].y(), ymax = ymin;
  for (const auto& p : polygon) ymin = std::min(ymin, p.y()), ymax = std::max(ymax, p.y());
  // Rows of the slice only (the bound above keeps the casts in int range).
  const int j0 = static_cast<int>(std::max(0.0, std::ceil(ymin)));
  const int j1 = static_cast<int>(std::min(ny - 1.0, std::floor(ymax)));
  std::vector<double> xs;
  for (int j = j0; j <= j1; ++j) {
    const double y = j;
    xs.clear();
    // Edges crossing the row of centres y, half-open in y: an edge holds its end at larger y, not
    // the one at smaller y.
    for (std::size_t e = 0; e < n; ++e) {
      const Eigen::Vector2d& a = polygon[e];
      const Eigen::Vector2d& b = polygon[(e + 1) % n];
      if ((a.y() < y) == (b.y() < y)) continue;
      double x = a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      // A crossing within rounding of a pixel centre is on it (contour points on a half-pixel
      // lattice make that common, and the division may be inexact).
      if (std::abs(x - std::round(x)) < 1e-9) x = std::round(x);
      xs.push_back(x);
    }
    std::sort(xs.begin(), xs.end());
    // Even-odd spans between successive crossings, closed: x[2m] <= i <= x[2m+1].
    for (std::size_t m = 0; m + 1 < xs.size(); m += 2) {
      const int i0 = static_cast<int>(std::max(0.0, std::ceil(xs[m])));
      const int i1 = static_cast<int>(std::min(nx - 1.0, std::floor(xs[m + 1])));
      for (int i = i0; i <= i1; ++i) out[static_cast<std::size_t>(i) + static_cast<std::size_t>(nx) * j] = 1;
    }
  }
  return out;
}

namespace {

struct ContourName {
  int image_number = 0;
  std::string kind;  // "i", "o", "p1", "p2"
};

bool parse_contour_name(const std::string& name, ContourName& out) {
  static const std::regex re(R"(^IM-\d+-(\d+)-(i|o|p1|p2)contour-[A-Za-z0-9_]+\.txt$)", std::regex::icase);
  std::smatch m;
  if (!std::regex_match(name, m, re)) return false;
  const std::string digits = m[1];
  if (digits.size() > 9) return false;
  out.image_number = std::stoi(digits);
  out.kind = m[2];
  std::transform(out.kind.begin(), out.kind.end(), out.kind.begin(), [](unsigned char c) { return std::tolower(c); });
  return true;
}

/// The number at the end of a DICOM file's stem (47.dcm, IM-0001-0047.dcm -> 47); -1 if none.
int file_name_number(const fs::path& file) {
  const std::string stem = file.stem().string();
  std::size_t b = stem.size();
  while (b > 0 && std::isdigit(static_cast<unsigned char>(stem[b - 1]))) --b;
  if (b == stem.size() || stem.size() - b > 9) return -1;
  return std::stoi(stem.substr(b));
}

/// Image number -> image of the series: by InstanceNumber when every image has a distinct one,
/// else by the number of the file name when those are distinct. `how` says which.
std::map<int, const DicomImageRef*> image_numbers(const DicomSeriesInfo& series, std::string& how) {
  std::map<int, const DicomImageRef*> by_instance, by_name;
  bool instance_ok = true, name_ok = true;
  for (const auto& im : series.images) {
    instance_ok = instance_ok && im.instance_number >= 0 && by_instance.emplace(im.instance_number, &im).second;
    const int n = file_name_number(im.file);
    name_ok = name_ok && n >= 0 && by_name.emplace(n, &im).second;
  }
  if (instance_ok) {
    std::size_t disagree = 0;
    if (name_ok)
      for (const auto& [n, im] : by_instance) disagree += by_name.count(n) && by_name.at(n) != im;
    if (disagree > 0)
      PROHEART_WARN("contours: the image numbers are taken as InstanceNumbers; " << disagree
                    << " DICOM file names carry another image's number (renamed files?)");
    how = "InstanceNumber";
    return by_instance;
  }
  if (name_ok) {
    how = "the number of the DICOM file name (the InstanceNumbers are missing or repeated)";
    return by_name;
  }
  how = "";
  return {};
}

}  // namespace

std::vector<ExpertContour> read_sunnybrook_contours(const DicomSeriesInfo& series, const fs::path& contour_folder) {
  const std::string where = contour_folder.string();
  std::error_code ec;
  PROHEART_REQUIRE(fs::is_directory(contour_folder, ec), where, "folder", "no such folder");
  std::vector<fs::path> files;
  for (auto it = fs::recursive_directory_iterator(contour_folder, fs::directory_options::skip_permission_denied, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) break;
    if (it->is_regular_file(ec)) files.push_back(it->path());
  }
  PROHEART_REQUIRE(!ec, where, "folder", "cannot list it: " << ec.message());
  std::sort(files.begin(), files.end());

  std::string how;
  const auto numbers = image_numbers(series, how);
  int lowest = 0, highest = 0;
  if (!numbers.empty()) lowest = numbers.begin()->first, highest = numbers.rbegin()->first;
  const int nx = series.geometry.dims.x(), ny = series.geometry.dims.y();

  std::vector<ExpertContour> out;
  std::vector<std::string> skipped;
  std::map<std::pair<int, ContourKind>, fs::path> seen;  // (image number, kind) -> file
  for (const fs::path& f : files) {
    ContourName cn;
    if (!parse_contour_name(f.filename().string(), cn) || cn.kind == "p1" || cn.kind == "p2") {
      skipped.push_back(fs::relative(f, contour_folder, ec).string());
      continue;
    }
    const std::string name = f.string();
    ExpertContour c;
    c.kind = cn.kind == "i" ? ContourKind::endo : ContourKind::epi;
    c.file = f;
    c.image_number = cn.image_number;
    c.pixels = read_contour_points(f);
    PROHEART_REQUIRE(!numbers.empty(), name, "image number",
                     "the DICOM series has neither distinct InstanceNumbers nor distinct numbers in its file names: "
                     "image " << cn.image_number << " cannot be found");
    const auto it = numbers.find(cn.image_number);
    PROHEART_REQUIRE(it != numbers.end(), name, "image number",
                     "names image " << cn.image_number << ", which is not in the DICOM series (images are numbered by "
                                    << how << ", " << lowest << " to " << highest << ")");
    const DicomImageRef& im = *it->second;
    const auto [prev, fresh] = seen.emplace(std::make_pair(cn.image_number, c.kind), f);
    PROHEART_REQUIRE(fresh, name, "image number",
                     "a second " << contour_kind_name(c.kind) << " contour of image " << cn.image_number << " (the first is "
                                 << prev->second.string() << ")");
    c.image = im.file;
    c.slice = im.slice;
    c.phase = im.phase;
    for (std::size_t p = 0; p < c.pixels.size(); ++p) {
      const auto& q = c.pixels[p];
      PROHEART_REQUIRE(q.x() >= -0.5 && q.x() <= nx - 0.5 && q.y() >= -0.5 && q.y() <= ny - 0.5, name,
                       "line " + std::to_string(p + 1),
                       "point (" << q.x() << ", " << q.y() << ") lies outside the " << nx << " x " << ny << " image "
                                 << im.file.filename().string() << " (x = column -0.5 .. " << nx - 0.5
                                 << ", y = row -0.5 .. " << ny - 0.5 << ")");
      c.world.push_back(series.geometry.index_to_world(Vec3(q.x(), q.y(), c.slice)));
    }
    out.push_back(std::move(c));
  }
  if (!skipped.empty()) {
    std::ostringstream os;
    for (std::size_t n = 0; n < skipped.size() && n < 5; ++n) os << (n ? ", " : "") << skipped[n];
    if (skipped.size() > 5) os << ", ...";
    PROHEART_WARN(where << ": " << skipped.size() << " file" << (skipped.size() > 1 ? "s" : "")
                        << " that are not endo- or epicardial contours (IM-<s>-<n>-icontour-<who>.txt, ocontour) skipped ("
                        << os.str() << ")");
  }
  PROHEART_REQUIRE(!out.empty(), where, "folder",
                   "no contour file (IM-<s>-<n>-icontour-<who>.txt or -ocontour-) in it or its subfolders ("
                       << files.size() << " files)");
  std::sort(out.begin(), out.end(), [](const ExpertContour& a, const ExpertContour& b) {
    return std::make_tuple(a.phase, a.slice, a.kind) < std::make_tuple(b.phase, b.slice, b.kind);
  });
  PROHEART_DEBUG(where << ": " << out.size() << " contours matched to images by " << how);
  return out;
}

std::vector<ExpertContour> read_sunnybrook_contours(const fs::path& dicom_folder, const fs::path& contour_folder) {
  return read_sunnybrook_contours(read_dicom_series_info(dicom_folder), contour_folder);
}

Labels3 rasterise_contours(const ImageGeometry& grid, const std::vector<ExpertContour>& contours, int phase) {
  Labels3 labels(grid, kLabelBackground);
  const int nx = grid.dims.x(), ny = grid.dims.y();
  const std::size_t plane = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  std::map<int, std::vector<std::uint8_t>> endo, epi;
  for (const auto& c : contours) {
    if (c.phase != phase) continue;
    PROHEART_REQUIRE(c.slice >= 0 && c.slice < grid.dims.z(), c.file.string(), "slice",
                     "slice " << c.slice << " is outside the grid's " << grid.dims.z() << " slices");
    auto& into = c.kind == ContourKind::endo ? endo : epi;
    std::vector<std::uint8_t> m = rasterise_polygon(c.pixels, nx, ny);
    auto& slot = into[c.slice];
    if (slot.empty())
      slot = std::move(m);
    else  // two contours of one kind on one slice: their union
      for (std::size_t v = 0; v < plane; ++v) slot[v] |= m[v];
  }
  for (const auto& [k, m] : epi)
    for (std::size_t v = 0; v < plane; ++v)
      if (m[v]) labels[static_cast<std::size_t>(k) * plane + v] = kLabelMyocardium;
  for (const auto& [k, m] : endo)
    for (std::size_t v = 0; v < plane; ++v)
      if (m[v]) labels[static_cast<std::size_t>(k) * plane + v] = kLabelCavity;
  return labels;
}

std::vector<ContouredPhase> contoured_phases(const DicomSeriesInfo& series, const std::vector<ExpertContour>& contours) {
  std::map<int, ContouredPhase> phases;
  for (const auto& c : contours) {
    ContouredPhase& p = phases[c.phase];
    p.phase = c.phase;
    auto& slices = c.kind == ContourKind::endo ? p.endo_slices : p.epi_slices;
    if (std::find(slices.begin(), slices.end(), c.slice) == slices.end()) slices.push_back(c.slice);
  }
  std::vector<ContouredPhase> out;
  const double voxel_ml = series.geometry.voxel_volume() / 1000.0;
  for (auto& [phase, p] : phases) {
    std::sort(p.endo_slices.begin(), p.endo_slices.end());
    std::sort(p.epi_slices.begin(), p.epi_slices.end());
    if (phase >= 0 && static_cast<std::size_t>(phase) < series.times_ms.size()) p.time_ms = series.times_ms[phase];
    p.labels = rasterise_contours(series.geometry, contours, phase);
    for (const auto v : p.labels.voxels()) {
      p.cavity_voxels += v == kLabelCavity;
      p.myocardium_voxels += v == kLabelMyocardium;
    }
    p.cavity_ml = static_cast<double>(p.cavity_voxels) * voxel_ml;
    p.myocardium_ml = static_cast<double>(p.myocardium_voxels) * voxel_ml;
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace proheart
