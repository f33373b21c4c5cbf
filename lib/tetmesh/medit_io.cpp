#include "tetmesh/medit_io.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"

namespace proheart {
namespace fs = std::filesystem;

namespace {

// Whitespace-separated tokens with '#' comments removed, each with its line number.
class Tokens {
 public:
  Tokens(std::string text, std::string file) : s_(std::move(text)), file_(std::move(file)) {}

  bool next(std::string_view& tok) {
    for (;;) {
      while (p_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[p_]))) {
        if (s_[p_] == '\n') ++line_;
        ++p_;
      }
      if (p_ >= s_.size()) return false;
      if (s_[p_] == '#') {
        while (p_ < s_.size() && s_[p_] != '\n') ++p_;
        continue;
      }
      const std::size_t b = p_;
      while (p_ < s_.size() && !std::isspace(static_cast<unsigned char>(s_[p_]))) ++p_;
      tok = std::string_view(s_).substr(b, p_ - b);
      return true;
    }
  }
  std::size_t line() const { return line_; }
  std::size_t size() const { return s_.size(); }
  const std::string& file() const { return file_; }

  template <class T>
  T number(const std::string& section, const char* what) {
    std::string_view t;
    if (!next(t))
      throw InputError(file_, section, std::string("the file ends where ") + what + " was expected");
    T v{};
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || ptr != t.data() + t.size())
      throw InputError(file_, section, std::string("expected ") + what + " at line " + std::to_string(line_) +
                                           ", got '" + std::string(t) + "'");
    return v;
  }

 private:
  std::string s_, file_;
  std::size_t p_ = 0, line_ = 1;
};

std::string lower(std::string_view s) {
  std::string o(s);
  std::transform(o.begin(), o.end(), o.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return o;
}

// Sections to skip: numbers per entry (all read as numbers).
const std::map<std::string, int>& skipped_sections() {
  static const std::map<std::string, int> m = {
      {"edges", 3},          {"quadrilaterals", 5},  {"hexahedra", 9},        {"prisms", 7},
      {"pyramids", 6},       {"corners", 1},         {"ridges", 1},           {"requiredvertices", 1},
      {"requirededges", 1},  {"requiredtriangles", 1}, {"requiredquadrilaterals", 1},
      {"requiredtetrahedra", 1}, {"normals", 3},     {"tangents", 3},         {"normalatvertices", 2},
      {"tangentatvertices", 2}, {"tangentatedges", 3}, {"normalattrianglevertices", 3},
      {"normalatquadrilateralvertices", 3}, {"tetrahedra_p2", 11}, {"triangles_p2", 7}, {"edges_p2", 4}};
  return m;
}

}  // namespace

TetMesh read_medit(const fs::path& path, std::vector<int>* tet_refs, MeditExtras* extras, const TetReadOptions& opts) {
  const std::string file = path.string();
  if (file_extension(path) == ".meshb")
    throw InputError(file, "", "binary medit (.meshb) is not supported; convert to ASCII .mesh");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(file, "", "cannot open: no such file or not readable");
  std::stringstream ss;
  ss << in.rdbuf();
  Tokens tk(ss.str(), file);

  TetMesh mesh;
  std::vector<int> vrefs, trefs, frefs;
  Triangles tris;
  bool have_vertices = false, have_tets = false, saw_end = false;
  int dim = 3;
  std::string_view tok;
  while (tk.next(tok)) {
    const std::string kw = lower(tok);
    if (kw == "meshversionformatted") {
      const int v = tk.number<int>("MeshVersionFormatted", "a version number");
      PROHEART_REQUIRE(v >= 0 && v <= 4, file, "MeshVersionFormatted", "unknown version " << v);
    } else if (kw == "dimension") {
      dim = tk.number<int>("Dimension", "the dimension");
      PROHEART_REQUIRE(dim == 3, file, "Dimension", "expected 3, got " << dim);
    } else if (kw == "vertices") {
      const long long n = tk.number<long long>("Vertices", "the vertex count");
      PROHEART_REQUIRE(n >= 0 && n < (1LL << 31) && static_cast<std::size_t>(n) * 8 <= tk.size(), file, "Vertices",
                       "bad count " << n << " (the file has " << tk.size() << " bytes)");
      mesh.points.resize(n, 3);
      vrefs.resize(static_cast<std::size_t>(n));
      for (long long i = 0; i < n; ++i) {
        for (int k = 0; k < 3; ++k) mesh.points(i, k) = tk.number<double>("Vertices", "a coordinate");
        vrefs[static_cast<std::size_t>(i)] = tk.number<int>("Vertices", "a vertex reference");
      }
      have_vertices = true;
    } else if (kw == "tetrahedra" || kw == "triangles") {
      const bool tet = kw == "tetrahedra";
      const std::string sec = tet ? "Tetrahedra" : "Triangles";
      const int nv = tet ? 4 : 3;
      PROHEART_REQUIRE(have_vertices, file, sec, "appears before Vertices");
      const long long n = tk.number<long long>(sec, "the element count");
      PROHEART_REQUIRE(n >= 0 && n < (1LL << 31) && static_cast<std::size_t>(n) * 2 * (nv + 1) <= tk.size(), file, sec,
                       "bad count " << n << " (the file has " << tk.size() << " bytes)");
      Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> E(n, nv);
      std::vector<int> refs(static_cast<std::size_t>(n));
      const long long np = mesh.points.rows();
      for (long long i = 0; i < n; ++i) {
        for (int k = 0; k < nv; ++k) {
          const long long v = tk.number<long long>(sec, "a vertex index");
          PROHEART_REQUIRE(v >= 1 && v <= np, file, sec,
                           "entry " << i + 1 << " refers to vertex " << v << ", expected 1.." << np);
          E(i, k) = static_cast<int>(v - 1);
        }
        refs[static_cast<std::size_t>(i)] = tk.number<int>(sec, "an element reference");
      }
      if (tet) {
        mesh.tets = E;
        trefs = std::move(refs);
        have_tets = true;
      } else {
        tris = E;
        frefs = std::move(refs);
      }
    } else if (kw == "end") {
      saw_end = true;
      break;
    } else if (auto it = skipped_sections().find(kw); it != skipped_sections().end()) {
      const long long n = tk.number<long long>(std::string(tok), "the entry count");
      PROHEART_REQUIRE(n >= 0, file, std::string(tok), "bad count " << n);
      for (long long i = 0; i < n * it->second; ++i) tk.number<double>(std::string(tok), "a number");
    } else {
      throw InputError(file, std::string(tok),
                       "unknown medit keyword at line " + std::to_string(tk.line()) + " (not a medit .mesh file?)");
    }
  }
  (void)saw_end;  // "End" is optional in practice
  PROHEART_REQUIRE(have_vertices, file, "Vertices", "missing section");
  PROHEART_REQUIRE(have_tets, file, "Tetrahedra", "missing section (a surface-only mesh?)");
  check_read_tets(mesh, file, "Tetrahedra", opts);
  if (tet_refs) *tet_refs = std::move(trefs);
  if (extras) {
    extras->vertex_refs = std::move(vrefs);
    extras->triangles = std::move(tris);
    extras->triangle_refs = std::move(frefs);
  }
  return mesh;
}

void write_medit(const fs::path& path, const TetMesh& mesh, const std::vector<int>& tet_refs,
                 const Triangles& triangles, const std::vector<int>& triangle_refs) {
  const std::string file = path.string();
  PROHEART_REQUIRE(tet_refs.empty() || tet_refs.size() == static_cast<std::size_t>(mesh.tets.rows()), file,
                   "Tetrahedra", "internal: " << tet_refs.size() << " references for " << mesh.tets.rows() << " tets");
  PROHEART_REQUIRE(triangle_refs.empty() || triangle_refs.size() == static_cast<std::size_t>(triangles.rows()), file,
                   "Triangles", "internal: " << triangle_refs.size() << " references for " << triangles.rows() << " triangles");
  std::string out = "MeshVersionFormatted 2\nDimension 3\n\nVertices\n" + std::to_string(mesh.points.rows()) + "\n";
  char buf[128];
  for (Eigen::Index i = 0; i < mesh.points.rows(); ++i) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g 0\n", mesh.points(i, 0), mesh.points(i, 1), mesh.points(i, 2));
    out += buf;
  }
  if (triangles.rows() > 0) {
    out += "\nTriangles\n" + std::to_string(triangles.rows()) + "\n";
    for (Eigen::Index i = 0; i < triangles.rows(); ++i) {
      std::snprintf(buf, sizeof buf, "%d %d %d %d\n", triangles(i, 0) + 1, triangles(i, 1) + 1, triangles(i, 2) + 1,
                    triangle_refs.empty() ? 0 : triangle_refs[static_cast<std::size_t>(i)]);
      out += buf;
    }
  }
  out += "\nTetrahedra\n" + std::to_string(mesh.tets.rows()) + "\n";
  for (Eigen::Index i = 0; i < mesh.tets.rows(); ++i) {
    std::snprintf(buf, sizeof buf, "%d %d %d %d %d\n", mesh.tets(i, 0) + 1, mesh.tets(i, 1) + 1, mesh.tets(i, 2) + 1,
                  mesh.tets(i, 3) + 1, tet_refs.empty() ? 0 : tet_refs[static_cast<std::size_t>(i)]);
    out += buf;
  }
  out += "\nEnd\n";
  AtomicFile af(path);
  {
    std::ofstream f(af.temp_path(), std::ios::binary);
    if (!f) throw InputError(file, "output", "cannot create the file");
    f << out;
    f.close();
    if (!f) throw InputError(file, "output", "cannot write the file (disk full?)");
  }
  af.commit();
}

}  // namespace proheart
