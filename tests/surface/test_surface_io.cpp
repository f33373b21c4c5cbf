// Surface I/O: round trips through every format, checked by an independent reader (meshio with
// Debian's python), files written by meshio read by us, and bad input.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "surface/marching_cubes.h"
#include "surface/surface_io.h"
#include "surface/surface_measures.h"
#include "test_support.h"

namespace proheart {
namespace {
namespace fs = std::filesystem;

/// A closed test surface with non-trivial coordinates (an oblique ellipsoid's marching-cubes
/// surface, vertices at irrational positions).
TriMesh test_mesh() {
  Image3<float> img(Vec3i(9, 8, 7), Vec3(1.1, 0.9, 1.3));
  Mat4 A = img.affine();
  A(0, 1) = 0.2;
  A.block<3, 1>(0, 3) = Vec3(-3.3, 12.7, 100.1);
  img.set_affine(A);
  for (int k = 0; k < 7; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 9; ++i)
        img(i, j, k) = static_cast<float>(1.0 - std::pow((i - 4.1) / 3.3, 2) - std::pow((j - 3.6) / 2.9, 2) -
                                          std::pow((k - 3.2) / 2.4, 2));
  return marching_cubes(img, 0.0);
}

using Tri = std::array<double, 9>;

/// Triangles as coordinate triples, each rotated to start at its smallest vertex (orientation
/// kept), sorted: equal for two meshes with the same triangles whatever their vertex numbering.
std::vector<Tri> canonical(const Points& V, const Triangles& F, bool as_float) {
  std::vector<Tri> out;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    std::array<std::array<double, 3>, 3> p;
    for (int v = 0; v < 3; ++v)
      for (int c = 0; c < 3; ++c) {
        const double x = V(F(f, v), c);
        p[v][c] = as_float ? static_cast<double>(static_cast<float>(x)) : x;
      }
    const int s = static_cast<int>(std::min_element(p.begin(), p.end()) - p.begin());
    Tri t;
    for (int v = 0; v < 3; ++v)
      for (int c = 0; c < 3; ++c) t[3 * v + c] = p[(s + v) % 3][c];
    out.push_back(t);
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// Reads `file` with meshio and returns its points and triangles.
TriMesh read_with_meshio(const fs::path& file) {
  const fs::path dump = file.string() + ".meshio.txt";
  const auto r = test::run_python(
      "import meshio, numpy as np\n"
      "m = meshio.read('" + file.string() + "')\n"
      "tri = np.concatenate([c.data for c in m.cells if c.type == 'triangle'])\n"
      "with open('" + dump.string() + "', 'w') as f:\n"
      "    f.write(f'{len(m.points)} {len(tri)}\\n')\n"
      "    for p in m.points: f.write(' '.join(repr(float(x)) for x in p) + '\\n')\n"
      "    for t in tri: f.write(' '.join(str(int(x)) for x in t) + '\\n')\n");
  EXPECT_EQ(r.status, 0) << r.output;
  std::ifstream in(dump);
  long np = 0, nt = 0;
  in >> np >> nt;
  TriMesh m;
  m.V.resize(np, 3);
  m.F.resize(nt, 3);
  for (long i = 0; i < np; ++i) in >> m.V(i, 0) >> m.V(i, 1) >> m.V(i, 2);
  for (long i = 0; i < nt; ++i) in >> m.F(i, 0) >> m.F(i, 1) >> m.F(i, 2);
  EXPECT_TRUE(in.good()) << "could not parse " << dump;
  return m;
}

struct Format {
  const char* name;
  const char* ext;
  bool binary;
  bool float32;  // STL stores float32
};
const Format kFormats[] = {{"obj", ".obj", false, false},      {"ply-ascii", ".ply", false, false},
                           {"ply-binary", ".ply", true, false}, {"stl-ascii", ".stl", false, true},
                           {"stl-binary", ".stl", true, true}};

TEST(SurfaceIO, RoundTripEveryFormatAndMeshioReadsTheSame) {
  const fs::path dir = test::temp_dir();
  const TriMesh m = test_mesh();
  ASSERT_GT(m.face_count(), 50);
  const auto truth = canonical(m.V, m.F, false);
  for (const Format& f : kFormats) {
    SCOPED_TRACE(f.name);
    const fs::path p = dir / (std::string("surface-") + f.name + f.ext);
    write_surface(m, p, {.binary = f.binary, .comment = {}});
    const TriMesh back = read_surface(p);
    EXPECT_EQ(back.face_count(), m.face_count());
    EXPECT_EQ(back.vertex_count(), m.vertex_count());  // STL: duplicates merged on read
    EXPECT_EQ(canonical(back.V, back.F, false), canonical(m.V, m.F, f.float32));
    if (!f.float32) {
      EXPECT_EQ(back.V, m.V);
      EXPECT_EQ(back.F, m.F);
    }
    EXPECT_TRUE(check_topology(back).watertight());
    const TriMesh other = read_with_meshio(p);
    EXPECT_EQ(other.face_count(), m.face_count());
    // meshio reads ascii STL decimals as float64: round them back to the float32 the file holds.
    EXPECT_EQ(canonical(other.V, other.F, f.float32), canonical(m.V, m.F, f.float32));
    if (!f.float32) {
      EXPECT_EQ(canonical(other.V, other.F, false), truth);
    }
  }
}

TEST(SurfaceIO, VtpThroughVtkXmlReadByPythonVtk) {
  const fs::path dir = test::temp_dir();
  const TriMesh m = test_mesh();
  for (const bool binary : {true, false}) {
    const fs::path p = dir / (binary ? "s-bin.vtp" : "s-asc.vtp");
    write_surface(m, p, {.binary = binary, .comment = {}});
    const TriMesh back = read_surface(p);
    EXPECT_EQ(back.V, m.V);
    EXPECT_EQ(back.F, m.F);
    // Independent reader: python3-vtk9's vtkXMLPolyDataReader.
    const fs::path dump = p.string() + ".txt";
    const auto r = test::run_python(
        "import vtk\n"
        "from vtk.util.numpy_support import vtk_to_numpy\n"
        "rd = vtk.vtkXMLPolyDataReader(); rd.SetFileName('" + p.string() + "'); rd.Update()\n"
        "pd = rd.GetOutput()\n"
        "pts = vtk_to_numpy(pd.GetPoints().GetData())\n"
        "polys = vtk_to_numpy(pd.GetPolys().GetConnectivityArray())\n"
        "with open('" + dump.string() + "', 'w') as f:\n"
        "    f.write(f'{len(pts)} {pd.GetNumberOfPolys()}\\n')\n"
        "    for q in pts: f.write(' '.join(repr(float(x)) for x in q) + '\\n')\n"
        "    f.write(' '.join(str(int(x)) for x in polys) + '\\n')\n");
    ASSERT_EQ(r.status, 0) << r.output;
    std::ifstream in(dump);
    long np = 0, nt = 0;
    in >> np >> nt;
    TriMesh o;
    o.V.resize(np, 3);
    o.F.resize(nt, 3);
    for (long i = 0; i < np; ++i) in >> o.V(i, 0) >> o.V(i, 1) >> o.V(i, 2);
    for (long i = 0; i < nt; ++i) in >> o.F(i, 0) >> o.F(i, 1) >> o.F(i, 2);
    ASSERT_TRUE(in.good());
    EXPECT_EQ(o.V, m.V);
    EXPECT_EQ(o.F, m.F);
  }
}

TEST(SurfaceIO, ReadsFilesWrittenByMeshio) {
  const fs::path dir = test::temp_dir();
  // An octahedron with a quad-free triangle list and non-round coordinates.
  const auto r = test::run_python(
      "import meshio, numpy as np\n"
      "p = np.array([[1.5,0,0],[-1.25,0,0],[0,2.1,0],[0,-0.3,0],[0,0,3.7],[0,0,-1/3]])\n"
      "t = np.array([[0,2,4],[2,1,4],[1,3,4],[3,0,4],[2,0,5],[1,2,5],[3,1,5],[0,3,5]])\n"
      "m = meshio.Mesh(p, [('triangle', t)])\n"
      "d = '" + dir.string() + "/'\n"
      "meshio.write(d + 'm.obj', m)\n"
      "meshio.write(d + 'm-bin.ply', m, binary=True)\n"
      "meshio.write(d + 'm-asc.ply', m, binary=False)\n"
      "meshio.write(d + 'm-bin.stl', m, binary=True)\n"
      "meshio.write(d + 'm-asc.stl', m, binary=False)\n");
  ASSERT_EQ(r.status, 0) << r.output;
  TriMesh truth;
  truth.V.resize(6, 3);
  truth.V << 1.5, 0, 0, -1.25, 0, 0, 0, 2.1, 0, 0, -0.3, 0, 0, 0, 3.7, 0, 0, -1.0 / 3.0;
  truth.F.resize(8, 3);
  truth.F << 0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5;
  for (const char* name : {"m.obj", "m-bin.ply", "m-asc.ply", "m-bin.stl", "m-asc.stl"}) {
    SCOPED_TRACE(name);
    const bool stl = std::string(name).find(".stl") != std::string::npos;
    const TriMesh m = read_surface(dir / name);
    EXPECT_EQ(m.vertex_count(), 6);
    ASSERT_EQ(m.face_count(), 8);
    if (stl) {
      EXPECT_EQ(canonical(m.V, m.F, false), canonical(truth.V, truth.F, true));
    } else {
      // meshio's ascii PLY writes coordinates with limited digits: compare to 1e-12 relative.
      ASSERT_EQ(m.F, truth.F);
      EXPECT_LT((m.V - truth.V).cwiseAbs().maxCoeff(), 1e-12);
    }
    EXPECT_TRUE(check_topology(m).watertight());
    EXPECT_NEAR(signed_volume(m), signed_volume(truth), 1e-5);
  }
}

/// Expects read_surface(p) to throw InputError whose message names the file and `field`.
void expect_input_error(const fs::path& p, const std::string& field) {
  try {
    read_surface(p);
    ADD_FAILURE() << "no error reading " << p;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    std::printf("  %s\n", e.what());
  }
}

void truncate_file(const fs::path& p, std::uintmax_t drop) { fs::resize_file(p, fs::file_size(p) - drop); }

TEST(SurfaceIO, BadInputNamesTheFileAndTheField) {
  const fs::path dir = test::temp_dir();
  const TriMesh m = test_mesh();
  expect_input_error(dir / "missing.ply", "no such file");
  write_surface(m, dir / "t.stl", {.binary = true, .comment = {}});
  truncate_file(dir / "t.stl", 30);
  expect_input_error(dir / "t.stl", "facet " + std::to_string(m.face_count() - 1));
  write_surface(m, dir / "t.ply", {.binary = true, .comment = {}});
  truncate_file(dir / "t.ply", 7);
  expect_input_error(dir / "t.ply", "face " + std::to_string(m.face_count() - 1));
  write_surface(m, dir / "v.ply", {.binary = true, .comment = {}});
  fs::resize_file(dir / "v.ply", 300);
  expect_input_error(dir / "v.ply", "vertex ");
  std::ofstream(dir / "bad-index.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                          "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                          "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n";
  expect_input_error(dir / "bad-index.ply", "face 0 (vertex_indices)");
  std::ofstream(dir / "bad-index.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n";
  expect_input_error(dir / "bad-index.obj", "face 1 (line 5)");
  std::ofstream(dir / "bad-number.obj") << "v 0 0 zero\n";
  expect_input_error(dir / "bad-number.obj", "line 1 (v)");
  std::ofstream(dir / "nan.obj") << "v 0 0 nan\n";
  expect_input_error(dir / "nan.obj", "line 1 (v)");
  std::ofstream(dir / "no-header.ply") << "ply\nformat ascii 1.0\nelement vertex 3\n";
  expect_input_error(dir / "no-header.ply", "header");
  std::ofstream(dir / "short.stl") << "xx";
  expect_input_error(dir / "short.stl", "header");
  std::ofstream(dir / "a.off") << "OFF\n";
  expect_input_error(dir / "a.off", "extension");
}

TEST(SurfaceIO, FailedWriteLeavesNoFile) {
  const fs::path dir = test::temp_dir();
  TriMesh bad = test_mesh();
  bad.F(3, 1) = static_cast<int>(bad.V.rows());
  EXPECT_THROW(write_surface(bad, dir / "bad.ply"), InputError);
  EXPECT_THROW(write_surface(test_mesh(), dir / "no-such-dir" / "x.stl"), InputError);
  EXPECT_THROW(write_surface(test_mesh(), dir / "x.off"), InputError);
  EXPECT_TRUE(fs::is_empty(dir)) << "files left behind";
}

}  // namespace
}  // namespace proheart
