#include "surface/surface_io.h"

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/atomic_file.h"
#include "core/bounds.h"
#include "core/error.h"
#include "surface/vtk_xml.h"

namespace proheart {
namespace fs = std::filesystem;
namespace {

std::string read_all(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path.string(), "", "no such file");
  if (fs::is_directory(path, ec)) throw InputError(path.string(), "", "is a directory, expected a surface file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", "cannot open file for reading");
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path.string(), "", "read error");
  return s;
}

/// Builds the mesh from polygon lists, checking indices and coordinates.
struct MeshBuilder {
  std::string file;
  std::vector<double> v;
  std::vector<int> f;

  void add_polygon(const std::vector<long long>& poly, const std::string& field) {
    PROHEART_REQUIRE(poly.size() >= 3, file, field, "a face needs at least 3 vertices, got " << poly.size());
    for (long long x : poly)
      PROHEART_REQUIRE(x >= 0 && x < static_cast<long long>(v.size() / 3), file, field,
                       "vertex index " << x << " out of range [0, " << v.size() / 3 << ")");
    for (std::size_t i = 1; i + 1 < poly.size(); ++i) {
      f.push_back(static_cast<int>(poly[0]));
      f.push_back(static_cast<int>(poly[i]));
      f.push_back(static_cast<int>(poly[i + 1]));
    }
  }
  void add_vertex(double x, double y, double z, const std::string& field) {
    PROHEART_REQUIRE(std::isfinite(x) && std::isfinite(y) && std::isfinite(z), file, field,
                     "coordinates must be finite, got (" << x << ", " << y << ", " << z << ")");
    PROHEART_REQUIRE(plausible_coordinate(x) && plausible_coordinate(y) && plausible_coordinate(z), file, field,
                     "coordinates (" << x << ", " << y << ", " << z << ") mm: expected within +-" << kMaxCoordinateMm
                                     << " mm (a corrupt or foreign file?)");
    v.insert(v.end(), {x, y, z});
  }
  TriMesh mesh() const {
    TriMesh m;
    m.V.resize(static_cast<Eigen::Index>(v.size() / 3), 3);
    m.F.resize(static_cast<Eigen::Index>(f.size() / 3), 3);
    if (!v.empty()) std::memcpy(m.V.data(), v.data(), v.size() * sizeof(double));
    if (!f.empty()) std::memcpy(m.F.data(), f.data(), f.size() * sizeof(int));
    return m;
  }
};

bool parse_double(std::string_view s, double& out) {
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (b != e && *b == '+') ++b;
  auto r = std::from_chars(b, e, out);
  return r.ec == std::errc() && r.ptr == e;
}

bool parse_int(std::string_view s, long long& out) {
  auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

/// Whitespace-separated tokens of a line.
std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> t;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    std::size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    if (j > i) t.push_back(line.substr(i, j - i));
    i = j;
  }
  return t;
}

// ---------------------------------------------------------------- OBJ
TriMesh read_obj(const fs::path& path) {
  const std::string text = read_all(path);
  MeshBuilder b{path.string(), {}, {}};
  std::size_t pos = 0;
  long line_no = 0;
  std::vector<long long> poly;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++line_no;
    const auto tok = split(line);
    if (tok.empty() || tok[0][0] == '#') continue;
    const std::string field = "line " + std::to_string(line_no);
    if (tok[0] == "v") {
      double x[3];
      PROHEART_REQUIRE(tok.size() >= 4 && parse_double(tok[1], x[0]) && parse_double(tok[2], x[1]) && parse_double(tok[3], x[2]),
                       b.file, field + " (v)", "expected 'v x y z', got '" << line << "'");
      b.add_vertex(x[0], x[1], x[2], field + " (v)");
    } else if (tok[0] == "f") {
      poly.clear();
      const long long nv = static_cast<long long>(b.v.size() / 3);
      for (std::size_t i = 1; i < tok.size(); ++i) {
        const std::string_view t = tok[i].substr(0, tok[i].find('/'));
        long long x;
        PROHEART_REQUIRE(parse_int(t, x) && x != 0, b.file, field + " (f)", "bad vertex reference '" << tok[i] << "'");
        poly.push_back(x > 0 ? x - 1 : nv + x);  // 1-based; negative: relative to the end
      }
      b.add_polygon(poly, "face " + std::to_string(b.f.size() / 3) + " (" + field + ")");
    }
    // vt, vn, g, o, s, usemtl, mtllib, l: not part of a triangle surface, skipped.
  }
  return b.mesh();
}

void append_double(std::string& out, double x) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, r.ptr);
}

void write_text_file(const std::string& data, const fs::path& path) {
  AtomicFile af(path);
  {
    std::ofstream out(af.temp_path(), std::ios::binary);
    if (!out) throw InputError(path.string(), "output", "cannot open for writing");
    out.write(data.data(), static_cast<std::streamsize>(data.size()));
    out.close();
    if (!out) throw InputError(path.string(), "output", "write failed (disk full?)");
  }
  af.commit();
}

void write_obj(const TriMesh& m, const fs::path& path, const std::string& comment) {
  std::string s = "# proheart surface: " + std::to_string(m.V.rows()) + " vertices, " + std::to_string(m.F.rows()) +
                  " triangles, mm\n";
  if (!comment.empty()) s += "# " + comment + "\n";
  s.reserve(s.size() + 60 * m.V.rows() + 30 * m.F.rows());
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) {
    s += "v ";
    append_double(s, m.V(v, 0));
    s += ' ';
    append_double(s, m.V(v, 1));
    s += ' ';
    append_double(s, m.V(v, 2));
    s += '\n';
  }
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    s += "f " + std::to_string(m.F(f, 0) + 1) + ' ' + std::to_string(m.F(f, 1) + 1) + ' ' +
         std::to_string(m.F(f, 2) + 1) + '\n';
  }
  write_text_file(s, path);
}

// ---------------------------------------------------------------- PLY
enum class PlyType { i8, u8, i16, u16, i32, u32, f32, f64 };

bool ply_type(std::string_view s, PlyType& t) {
  static const std::pair<const char*, PlyType> names[] = {
      {"char", PlyType::i8},    {"int8", PlyType::i8},     {"uchar", PlyType::u8},   {"uint8", PlyType::u8},
      {"short", PlyType::i16},  {"int16", PlyType::i16},   {"ushort", PlyType::u16}, {"uint16", PlyType::u16},
      {"int", PlyType::i32},    {"int32", PlyType::i32},   {"uint", PlyType::u32},   {"uint32", PlyType::u32},
      {"float", PlyType::f32},  {"float32", PlyType::f32}, {"double", PlyType::f64}, {"float64", PlyType::f64}};
  for (const auto& [n, v] : names)
    if (s == n) {
      t = v;
      return true;
    }
  return false;
}

std::size_t ply_size(PlyType t) {
  switch (t) {
    case PlyType::i8: case PlyType::u8: return 1;
    case PlyType::i16: case PlyType::u16: return 2;
    case PlyType::i32: case PlyType::u32: case PlyType::f32: return 4;
    case PlyType::f64: return 8;
  }
  return 0;
}

struct PlyProperty {
  std::string name;
  bool list = false;
  PlyType count_type = PlyType::u8, type = PlyType::f32;
};
struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> props;
};

/// Reads values of a PLY body, binary or ascii, with the element and row for error messages.
class PlyCursor {
 public:
  PlyCursor(const std::string& file, const std::string& text, std::size_t pos, int format)
      : file_(file), text_(text), pos_(pos), format_(format) {}
  std::string field;  ///< "vertex 12", for messages

  double read(PlyType t) {
    if (format_ == 0) {
      while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
      std::size_t e = pos_;
      while (e < text_.size() && !std::isspace(static_cast<unsigned char>(text_[e]))) ++e;
      PROHEART_REQUIRE(e > pos_, file_, field, "file ends early (truncated PLY)");
      const std::string_view tok(text_.data() + pos_, e - pos_);
      pos_ = e;
      double x;
      PROHEART_REQUIRE(parse_double(tok, x), file_, field, "expected a number, got '" << tok << "'");
      return x;
    }
    const std::size_t n = ply_size(t);
    PROHEART_REQUIRE(pos_ + n <= text_.size(), file_, field, "file ends early (truncated binary PLY)");
    unsigned char b[8];
    std::memcpy(b, text_.data() + pos_, n);
    pos_ += n;
    const bool swap = (format_ == 2) == (std::endian::native == std::endian::little);
    if (swap) std::reverse(b, b + n);
    switch (t) {
      case PlyType::i8: return static_cast<double>(static_cast<std::int8_t>(b[0]));
      case PlyType::u8: return static_cast<double>(b[0]);
      case PlyType::i16: { std::int16_t x; std::memcpy(&x, b, 2); return x; }
      case PlyType::u16: { std::uint16_t x; std::memcpy(&x, b, 2); return x; }
      case PlyType::i32: { std::int32_t x; std::memcpy(&x, b, 4); return x; }
      case PlyType::u32: { std::uint32_t x; std::memcpy(&x, b, 4); return x; }
      case PlyType::f32: { float x; std::memcpy(&x, b, 4); return x; }
      case PlyType::f64: { double x; std::memcpy(&x, b, 8); return x; }
    }
    return 0;
  }

 private:
  const std::string& file_;
  const std::string& text_;
  std::size_t pos_;
  int format_;  // 0 ascii, 1 binary little-endian, 2 binary big-endian
};

TriMesh read_ply(const fs::path& path) {
  const std::string text = read_all(path);
  const std::string file = path.string();
  std::size_t pos = 0;
  long line_no = 0;
  auto next_line = [&]() -> std::string_view {
    PROHEART_REQUIRE(pos < text.size(), file, "header", "file ends before end_header");
    std::size_t e = text.find('\n', pos);
    if (e == std::string::npos) e = text.size();
    std::string_view l(text.data() + pos, e - pos);
    pos = e + 1;
    ++line_no;
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    return l;
  };
  PROHEART_REQUIRE(next_line() == "ply", file, "header", "first line must be 'ply' (not a PLY file)");
  int format = -1;
  std::vector<PlyElement> elements;
  for (;;) {
    const std::string_view line = next_line();
    const auto t = split(line);
    const std::string field = "header line " + std::to_string(line_no);
    if (t.empty() || t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "end_header") break;
    if (t[0] == "format") {
      PROHEART_REQUIRE(t.size() >= 2, file, field, "expected 'format ascii|binary_little_endian|binary_big_endian 1.0'");
      if (t[1] == "ascii") format = 0;
      else if (t[1] == "binary_little_endian") format = 1;
      else if (t[1] == "binary_big_endian") format = 2;
      else PROHEART_REQUIRE(false, file, field, "unknown format '" << t[1] << "'");
    } else if (t[0] == "element") {
      long long n;
      PROHEART_REQUIRE(t.size() == 3 && parse_int(t[2], n) && n >= 0, file, field, "expected 'element NAME COUNT'");
      elements.push_back({std::string(t[1]), n, {}});
    } else if (t[0] == "property") {
      PROHEART_REQUIRE(!elements.empty(), file, field, "property before any element");
      PlyProperty p;
      bool ok;
      if (t.size() == 5 && t[1] == "list") {
        p.list = true;
        ok = ply_type(t[2], p.count_type) && ply_type(t[3], p.type);
        p.name = t[4];
      } else {
        ok = t.size() == 3 && ply_type(t[1], p.type);
        if (t.size() == 3) p.name = t[2];
      }
      PROHEART_REQUIRE(ok, file, field, "expected 'property TYPE NAME' or 'property list CTYPE TYPE NAME', got '" << line << "'");
      elements.back().props.push_back(p);
    } else {
      PROHEART_REQUIRE(false, file, field, "unknown header keyword '" << t[0] << "'");
    }
  }
  PROHEART_REQUIRE(format >= 0, file, "format", "header has no format line");
  // Every row of an element takes at least one byte (an element without properties would take
  // none, and is skipped): a count beyond the bytes left is a lie. (`element junk 1000000000000`
  // without properties looped 10^12 times.)
  for (const PlyElement& el : elements)
    PROHEART_REQUIRE(static_cast<unsigned long long>(el.count) <= text.size() - std::min(pos, text.size()),
                     file, "element " + el.name,
                     "declares " << el.count << " " << el.name << " rows, but only " << text.size() - std::min(pos, text.size())
                                 << " bytes follow the header (truncated or corrupt PLY)");
  MeshBuilder b{file, {}, {}};
  PlyCursor cur(file, text, pos, format);
  bool have_vertex = false;
  std::vector<long long> poly;
  for (const PlyElement& el : elements) {
    int ix = -1, iy = -1, iz = -1, ifc = -1;
    for (std::size_t p = 0; p < el.props.size(); ++p) {
      const auto& n = el.props[p].name;
      if (!el.props[p].list) {
        if (n == "x") ix = static_cast<int>(p);
        if (n == "y") iy = static_cast<int>(p);
        if (n == "z") iz = static_cast<int>(p);
      } else if (n == "vertex_indices" || n == "vertex_index") {
        ifc = static_cast<int>(p);
      }
    }
    if (el.name == "vertex") {
      PROHEART_REQUIRE(ix >= 0 && iy >= 0 && iz >= 0, file, "element vertex", "needs properties x, y and z");
      have_vertex = true;
    }
    if (el.name == "face") PROHEART_REQUIRE(ifc >= 0, file, "element face", "needs a list property vertex_indices");
    std::vector<double> row(el.props.size());
    if (el.props.empty()) continue;
    for (long long r = 0; r < el.count; ++r) {
      cur.field = el.name + " " + std::to_string(r);
      poly.clear();
      for (std::size_t p = 0; p < el.props.size(); ++p) {
        const PlyProperty& pr = el.props[p];
        if (!pr.list) {
          row[p] = cur.read(pr.type);
          continue;
        }
        const double n = cur.read(pr.count_type);
        PROHEART_REQUIRE(n >= 0 && n == std::floor(n) && n < 1e6, file, cur.field, "bad list length " << n);
        for (long long i = 0; i < static_cast<long long>(n); ++i) {
          const double x = cur.read(pr.type);
          if (static_cast<int>(p) == ifc) {
            PROHEART_REQUIRE(x >= 0 && x < 2147483648.0 && x == std::floor(x), file, cur.field + " (vertex_indices)",
                             "bad vertex index " << x);
            poly.push_back(static_cast<long long>(x));
          }
        }
      }
      if (el.name == "vertex") b.add_vertex(row[ix], row[iy], row[iz], cur.field);
      if (el.name == "face") b.add_polygon(poly, cur.field + " (vertex_indices)");
    }
    if (el.name == "face") PROHEART_REQUIRE(have_vertex, file, "element face", "comes before element vertex");
  }
  return b.mesh();
}

template <class T>
void put(std::string& s, T x) {
  char b[sizeof(T)];
  std::memcpy(b, &x, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
  s.append(b, sizeof(T));
}

void write_ply(const TriMesh& m, const fs::path& path, bool binary, const std::string& comment) {
  std::string s = "ply\nformat ";
  s += binary ? "binary_little_endian 1.0\n" : "ascii 1.0\n";
  s += "comment proheart surface, coordinates in mm\n";
  if (!comment.empty()) s += "comment " + comment + "\n";
  s += "element vertex " + std::to_string(m.V.rows()) + "\nproperty double x\nproperty double y\nproperty double z\n";
  s += "element face " + std::to_string(m.F.rows()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  if (binary) {
    s.reserve(s.size() + 24 * m.V.rows() + 13 * m.F.rows());
    for (Eigen::Index v = 0; v < m.V.rows(); ++v)
      for (int c = 0; c < 3; ++c) put<double>(s, m.V(v, c));
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      put<std::uint8_t>(s, 3);
      for (int c = 0; c < 3; ++c) put<std::int32_t>(s, m.F(f, c));
    }
  } else {
    for (Eigen::Index v = 0; v < m.V.rows(); ++v) {
      append_double(s, m.V(v, 0));
      s += ' ';
      append_double(s, m.V(v, 1));
      s += ' ';
      append_double(s, m.V(v, 2));
      s += '\n';
    }
    for (Eigen::Index f = 0; f < m.F.rows(); ++f)
      s += "3 " + std::to_string(m.F(f, 0)) + ' ' + std::to_string(m.F(f, 1)) + ' ' + std::to_string(m.F(f, 2)) + '\n';
  }
  write_text_file(s, path);
}

// ---------------------------------------------------------------- STL
/// Merges exactly equal float32 positions into shared vertices (first appearance order).
struct StlMerger {
  MeshBuilder& b;
  std::unordered_map<std::uint64_t, std::vector<int>> buckets;
  std::vector<std::array<float, 3>> pos;
  std::vector<long long> tri;

  static std::uint64_t key(const std::array<float, 3>& p) {
    std::uint32_t u[3];
    for (int c = 0; c < 3; ++c) {
      const float x = p[c] == 0.0f ? 0.0f : p[c];  // -0 == +0
      std::memcpy(&u[c], &x, 4);
    }
    return (static_cast<std::uint64_t>(u[0]) * 0x9E3779B97F4A7C15ull) ^ (static_cast<std::uint64_t>(u[1]) << 21) ^
           (static_cast<std::uint64_t>(u[2]) * 0xC2B2AE3D27D4EB4Full);
  }
  void add(const std::array<float, 3>& p, const std::string& field) {
    auto& bucket = buckets[key(p)];
    int id = -1;
    for (int i : bucket)
      if (pos[i] == p) id = i;
    if (id < 0) {
      id = static_cast<int>(pos.size());
      pos.push_back(p);
      bucket.push_back(id);
      b.add_vertex(p[0], p[1], p[2], field);
    }
    tri.push_back(id);
    if (tri.size() == 3) {
      b.add_polygon(tri, field);
      tri.clear();
    }
  }
};

TriMesh read_stl(const fs::path& path) {
  const std::string text = read_all(path);
  const std::string file = path.string();
  MeshBuilder b{file, {}, {}};
  StlMerger merge{b, {}, {}, {}};
  std::uint32_t n = 0;
  if (text.size() >= 84) std::memcpy(&n, text.data() + 80, 4);
  const bool size_matches = text.size() >= 84 && text.size() == 84 + 50ull * n;
  const bool looks_ascii = text.compare(0, 5, "solid") == 0 && !size_matches;
  if (!looks_ascii) {
    PROHEART_REQUIRE(text.size() >= 84, file, "header", "a binary STL needs an 84-byte header, the file has " << text.size() << " bytes");
    for (std::uint32_t t = 0; t < n; ++t) {
      const std::string field = "facet " + std::to_string(t);
      PROHEART_REQUIRE(84 + 50ull * (t + 1) <= text.size(), file, field,
                       "file ends early (truncated binary STL: header says " << n << " facets, the file holds "
                                                                             << (text.size() - 84) / 50 << ")");
      const char* p = text.data() + 84 + 50ull * t + 12;  // skip the normal
      for (int v = 0; v < 3; ++v) {
        std::array<float, 3> x;
        std::memcpy(x.data(), p + 12 * v, 12);
        merge.add(x, field);
      }
    }
    return b.mesh();
  }
  // ASCII: "solid .. facet normal n n n outer loop vertex x y z (x3) endloop endfacet .. endsolid".
  std::istringstream in(text);
  std::string tok;
  long facet = 0, nvert = 0;
  while (in >> tok) {
    if (tok == "facet") {
      PROHEART_REQUIRE(nvert % 3 == 0, file, "facet " + std::to_string(facet), "facet does not have 3 vertices");
      ++facet;
    } else if (tok == "vertex") {
      std::string a[3];
      std::array<float, 3> x;
      const std::string field = "facet " + std::to_string(std::max(0L, facet - 1)) + " vertex";
      for (int c = 0; c < 3; ++c) {
        double d;
        PROHEART_REQUIRE(static_cast<bool>(in >> a[c]) && parse_double(a[c], d), file, field,
                         "expected 'vertex x y z'");
        x[c] = static_cast<float>(d);
      }
      merge.add(x, field);
      ++nvert;
    }
  }
  PROHEART_REQUIRE(nvert % 3 == 0, file, "facet " + std::to_string(facet - 1), "facet does not have 3 vertices (truncated?)");
  return b.mesh();
}

void write_stl(const TriMesh& m, const fs::path& path, bool binary) {
  std::string s;
  auto normal = [&](Eigen::Index f) {
    const Vec3 p0 = m.V.row(m.F(f, 0)), p1 = m.V.row(m.F(f, 1)), p2 = m.V.row(m.F(f, 2));
    Vec3 n = (p1 - p0).cross(p2 - p0);
    const double l = n.norm();
    return l > 0 ? Vec3(n / l) : Vec3(0, 0, 0);
  };
  if (binary) {
    PROHEART_REQUIRE(m.F.rows() <= 0xffffffffLL, path.string(), "faces", "too many faces for binary STL");
    std::string header = "proheart binary STL, mm";
    header.resize(80, ' ');
    s = header;
    s.reserve(84 + 50 * m.F.rows());
    put<std::uint32_t>(s, static_cast<std::uint32_t>(m.F.rows()));
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      const Vec3 n = normal(f);
      for (int c = 0; c < 3; ++c) put<float>(s, static_cast<float>(n[c]));
      for (int v = 0; v < 3; ++v)
        for (int c = 0; c < 3; ++c) put<float>(s, static_cast<float>(m.V(m.F(f, v), c)));
      put<std::uint16_t>(s, 0);
    }
  } else {
    s = "solid proheart\n";
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      const Vec3 n = normal(f);
      s += " facet normal ";
      for (int c = 0; c < 3; ++c) {
        append_double(s, static_cast<float>(n[c]));
        s += c < 2 ? ' ' : '\n';
      }
      s += "  outer loop\n";
      for (int v = 0; v < 3; ++v) {
        s += "   vertex ";
        for (int c = 0; c < 3; ++c) {
          // Shortest decimal that reads back as the same float32.
          char buf[32];
          auto r = std::to_chars(buf, buf + sizeof buf, static_cast<float>(m.V(m.F(f, v), c)));
          s.append(buf, r.ptr);
          s += c < 2 ? ' ' : '\n';
        }
      }
      s += "  endloop\n endfacet\n";
    }
    s += "endsolid proheart\n";
  }
  write_text_file(s, path);
}

}  // namespace

TriMesh read_surface(const fs::path& path) {
  const std::string ext = file_extension(path);
  if (ext == ".obj") return read_obj(path);
  if (ext == ".ply") return read_ply(path);
  if (ext == ".stl") return read_stl(path);
  if (ext == ".vtp") {
    TriMesh m = read_vtp(path);
    if (m.V.cols() != 3) m.V.resize(0, 3);
    return m;
  }
  throw InputError(path.string(), "extension", "unknown surface format '" + ext + "', expected .obj, .ply, .stl or .vtp");
}

void write_surface(const TriMesh& mesh, const fs::path& path, const SurfaceWriteOptions& options) {
  const std::string ext = file_extension(path);
  const Eigen::Index nv = mesh.V.rows();
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      PROHEART_REQUIRE(mesh.F(f, c) >= 0 && mesh.F(f, c) < nv, path.string(), "face " + std::to_string(f),
                       "vertex index " << mesh.F(f, c) << " out of range [0, " << nv << ")");
  std::string comment = options.comment;
  for (char& ch : comment)
    if (ch == '\n' || ch == '\r') ch = ' ';
  if (ext == ".obj") return write_obj(mesh, path, comment);
  if (ext == ".ply") return write_ply(mesh, path, options.binary, comment);
  if (ext == ".stl") return write_stl(mesh, path, options.binary);
  if (ext == ".vtp") {
    VtkWriteOptions o;
    o.encoding = options.binary ? VtkEncoding::appended_raw : VtkEncoding::ascii;
    o.comment = comment;
    return write_vtp(path, mesh, {}, {}, o);
  }
  throw InputError(path.string(), "extension", "unknown surface format '" + ext + "', expected .obj, .ply, .stl or .vtp");
}

}  // namespace proheart
