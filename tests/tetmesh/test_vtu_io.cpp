// VTK XML (.vtu tetrahedra, .vtp surfaces): VTK (python3-vtk9) and meshio read what we write and
// get the same points, cells and data; we read what they write (every encoding they offer);
// damaged and inconsistent files are InputErrors naming the file and the array.

#include "tetmesh/vtu_io.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>

#include "core/error.h"
#include "surface/vtk_xml.h"
#include "mesh_fixtures.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

// An n×n×n grid of cubes (edge h mm, slightly sheared), each split into 6 positive tets (Kuhn).
using test::expect_input_error;
using test::write_txt;

TetMesh kuhn_grid(int n, double h) {
  return test::kuhn_grid(Vec3i::Constant(n), [h](int i, int j, int k) { return Vec3(i * h + 0.1 * j, j * h, k * h - 0.05 * i); });
}


struct Fixture {
  TetMesh mesh = kuhn_grid(4, 2.5);  // 384 tets, 125 points
  FieldMap point_data, cell_data;
  Fixture() {
    Eigen::MatrixXd u(mesh.points.rows(), 3), temp(mesh.points.rows(), 1);
    for (Eigen::Index i = 0; i < u.rows(); ++i) {
      u.row(i) << std::sin(0.3 * i), 1e-3 * i, -2.0 / (i + 1);
      temp(i, 0) = 37.0 + i / 7.0;
    }
    Eigen::MatrixXd label(mesh.tets.rows(), 1), q(mesh.tets.rows(), 1);
    for (Eigen::Index t = 0; t < label.rows(); ++t) {
      label(t, 0) = static_cast<double>(t % 17);
      q(t, 0) = 1.0 / (t + 3.0);
    }
    point_data = {{"u", u}, {"temperature", temp}};
    cell_data = {{"label", label}, {"quality", q}};
  }
  // Writes the truth as text for the Python side.
  void dump(const fs::path& d) const {
    write_txt(d / "points.txt", mesh.points);
    write_txt(d / "tets.txt", mesh.tets);
    write_txt(d / "u.txt", point_data.at("u"));
    write_txt(d / "temperature.txt", point_data.at("temperature"));
    write_txt(d / "label.txt", cell_data.at("label"));
    write_txt(d / "quality.txt", cell_data.at("quality"));
  }
};

void expect_same(const Fixture& fx, const TetMesh& m, const FieldMap& pd, const FieldMap& cd, double tol = 0) {
  ASSERT_EQ(m.points.rows(), fx.mesh.points.rows());
  ASSERT_EQ(m.tets.rows(), fx.mesh.tets.rows());
  EXPECT_LE((m.points - fx.mesh.points).cwiseAbs().maxCoeff(), tol);
  EXPECT_EQ(m.tets, fx.mesh.tets);
  for (const auto& [name, want] : fx.point_data) {
    ASSERT_TRUE(pd.count(name)) << name;
    ASSERT_EQ(pd.at(name).rows(), want.rows());
    ASSERT_EQ(pd.at(name).cols(), want.cols());
    EXPECT_LE((pd.at(name) - want).cwiseAbs().maxCoeff(), tol) << name;
  }
  for (const auto& [name, want] : fx.cell_data) {
    ASSERT_TRUE(cd.count(name)) << name;
    ASSERT_EQ(cd.at(name).rows(), want.rows()) << name;
    EXPECT_LE((cd.at(name) - want).cwiseAbs().maxCoeff(), tol) << name;
  }
}

const char* kEncodings[] = {"raw", "base64", "ascii"};
VtkEncoding encoding(int i) {
  return i == 0 ? VtkEncoding::appended_raw : i == 1 ? VtkEncoding::base64 : VtkEncoding::ascii;
}

TEST(VtuIo, RoundTripEveryEncoding) {
  Fixture fx;
  const fs::path d = test::temp_dir();
  for (int e = 0; e < 3; ++e) {
    const fs::path p = d / (std::string("m_") + kEncodings[e] + ".vtu");
    write_vtu(p, fx.mesh, fx.point_data, fx.cell_data, {.encoding = encoding(e), .int32_fields = {"label"}, .comment = {}});
    FieldMap pd, cd;
    const TetMesh m = read_vtu(p, &pd, &cd);
    expect_same(fx, m, pd, cd);
  }
}

TEST(VtuIo, VtkAndMeshioReadWhatWeWrite) {
  Fixture fx;
  const fs::path d = test::temp_dir();
  fx.dump(d);
  for (int e = 0; e < 3; ++e)
    write_vtu(d / (std::string("m_") + kEncodings[e] + ".vtu"), fx.mesh, fx.point_data, fx.cell_data,
              {.encoding = encoding(e), .int32_fields = {"label"}, .comment = {}});
  const auto r = test::run_python(R"(
import numpy as np, meshio, vtk
from vtk.util.numpy_support import vtk_to_numpy
d = ')" + d.string() + R"('
P = np.loadtxt(d + '/points.txt'); T = np.loadtxt(d + '/tets.txt').astype(int)
truth = {n: np.loadtxt(d + '/' + n + '.txt') for n in ['u', 'temperature', 'label', 'quality']}
for enc in ['raw', 'base64', 'ascii']:
    f = d + '/m_' + enc + '.vtu'
    r = vtk.vtkXMLUnstructuredGridReader(); r.SetFileName(f); r.Update()
    g = r.GetOutput()
    assert g.GetNumberOfPoints() == len(P) and g.GetNumberOfCells() == len(T), enc
    assert np.array_equal(vtk_to_numpy(g.GetPoints().GetData()), P), enc
    assert all(g.GetCellType(i) == 10 for i in range(g.GetNumberOfCells()))
    conn = vtk_to_numpy(g.GetCells().GetConnectivityArray()).reshape(-1, 4)
    assert np.array_equal(conn, T), enc
    for n in ['u', 'temperature']:
        assert np.array_equal(vtk_to_numpy(g.GetPointData().GetArray(n)), truth[n]), (enc, n)
    lab = g.GetCellData().GetArray('label')
    assert lab.GetDataTypeAsString() == 'int', lab.GetDataTypeAsString()
    assert np.array_equal(vtk_to_numpy(lab), truth['label'])
    assert np.array_equal(vtk_to_numpy(g.GetCellData().GetArray('quality')), truth['quality'])
    # VTK's own volume: every tet positive.
    q = vtk.vtkMeshQuality(); q.SetInputData(g); q.SetTetQualityMeasureToVolume(); q.Update()
    vol = vtk_to_numpy(q.GetOutput().GetCellData().GetArray('Quality'))
    assert (vol > 0).all(), vol.min()
    m = meshio.read(f)
    assert np.array_equal(m.points, P) and np.array_equal(m.cells_dict['tetra'], T), enc
    for n in ['u', 'temperature']:
        assert np.array_equal(m.point_data[n], truth[n]), (enc, n)
    assert np.array_equal(m.cell_data['label'][0], truth['label'])
    assert np.array_equal(m.cell_data['quality'][0], truth['quality'])
print('ok')
)");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("ok"), std::string::npos) << r.output;
}

TEST(VtuIo, ReadsWhatMeshioAndVtkWrite) {
  Fixture fx;
  const fs::path d = test::temp_dir();
  fx.dump(d);
  const auto r = test::run_python(R"(
import numpy as np, meshio, vtk
from vtk.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
d = ')" + d.string() + R"('
P = np.loadtxt(d + '/points.txt'); T = np.loadtxt(d + '/tets.txt').astype(int)
pd = {n: np.loadtxt(d + '/' + n + '.txt') for n in ['u', 'temperature']}
cd = {'label': [np.loadtxt(d + '/label.txt').astype(np.int32)], 'quality': [np.loadtxt(d + '/quality.txt')]}
m = meshio.Mesh(P, [('tetra', T)], point_data=pd, cell_data=cd)
meshio.write(d + '/meshio_zlib.vtu', m, file_format='vtu')                      # binary, zlib
meshio.write(d + '/meshio_raw.vtu', m, file_format='vtu', compression=None)     # binary, none
meshio.write(d + '/meshio_ascii.vtu', m, file_format='vtu', binary=False)
g = vtk.vtkUnstructuredGrid()
pts = vtk.vtkPoints(); pts.SetData(numpy_to_vtk(P, deep=1)); g.SetPoints(pts)
ca = vtk.vtkCellArray()
ca.SetData(numpy_to_vtkIdTypeArray(np.arange(0, 4 * len(T) + 1, 4), deep=1),
           numpy_to_vtkIdTypeArray(T.ravel().astype(np.int64), deep=1))
g.SetCells(vtk.VTK_TETRA, ca)
for n, a in pd.items():
    arr = numpy_to_vtk(a, deep=1); arr.SetName(n); g.GetPointData().AddArray(arr)
for n, a in cd.items():
    arr = numpy_to_vtk(a[0], deep=1); arr.SetName(n); g.GetCellData().AddArray(arr)
for name, mode, encode, comp in [('vtk_default', 'appended', True, True), ('vtk_raw', 'appended', False, False),
                                 ('vtk_rawz', 'appended', False, True), ('vtk_inline', 'binary', True, True),
                                 ('vtk_ascii', 'ascii', True, False)]:
    w = vtk.vtkXMLUnstructuredGridWriter(); w.SetFileName(d + '/' + name + '.vtu'); w.SetInputData(g)
    {'appended': w.SetDataModeToAppended, 'binary': w.SetDataModeToBinary, 'ascii': w.SetDataModeToAscii}[mode]()
    w.SetEncodeAppendedData(encode)
    if not comp: w.SetCompressorTypeToNone()
    else: w.SetCompressorTypeToZLib()
    assert w.Write() == 1
w = vtk.vtkXMLUnstructuredGridWriter(); w.SetFileName(d + '/vtk_be32.vtu'); w.SetInputData(g)
w.SetByteOrderToBigEndian(); w.SetHeaderTypeToUInt32(); w.SetEncodeAppendedData(False); w.Write()
print('ok')
)");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* name : {"meshio_zlib", "meshio_raw", "meshio_ascii", "vtk_default", "vtk_raw", "vtk_rawz",
                           "vtk_inline", "vtk_ascii", "vtk_be32"}) {
    SCOPED_TRACE(name);
    FieldMap pd, cd;
    const TetMesh m = read_vtu(d / (std::string(name) + ".vtu"), &pd, &cd);
    // The ascii writers keep fewer digits than a double (VTK about 6, meshio about 11).
    const std::string n = name;
    expect_same(fx, m, pd, cd, n == "vtk_ascii" ? 1e-5 : n == "meshio_ascii" ? 1e-9 : 0.0);
  }
}

TEST(VtpIo, RoundTripAndVtkReadsIt) {
  const fs::path d = test::temp_dir();
  TriMesh s;  // a tetrahedron's outward-oriented surface
  s.V.resize(4, 3);
  s.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  s.F.resize(4, 3);
  s.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  Eigen::MatrixXd n(4, 3), area(4, 1);
  n << 0, 0, -1, 0, -1, 0, -1, 0, 0, 1, 1, 1;
  area << 0.5, 0.5, 0.5, std::sqrt(3.0) / 2;
  Eigen::MatrixXd curv(4, 1);
  curv << 1, 2, 3, 4;
  for (int e = 0; e < 3; ++e) {
    const fs::path p = d / (std::string("s_") + kEncodings[e] + ".vtp");
    write_vtp(p, s, {{"curv", curv}}, {{"normal", n}, {"area", area}}, {.encoding = encoding(e), .int32_fields = {"curv"}, .comment = {}});
    FieldMap pd, cd;
    const TriMesh r = read_vtp(p, &pd, &cd);
    EXPECT_EQ(r.V, s.V);
    EXPECT_EQ(r.F, s.F);
    EXPECT_EQ(pd.at("curv"), curv);
    EXPECT_EQ(cd.at("normal"), n);
    EXPECT_EQ(cd.at("area"), area);
  }
  const auto r = test::run_python(R"(
import numpy as np, vtk
from vtk.util.numpy_support import vtk_to_numpy
d = ')" + d.string() + R"('
for enc in ['raw', 'base64', 'ascii']:
    r = vtk.vtkXMLPolyDataReader(); r.SetFileName(d + '/s_' + enc + '.vtp'); r.Update()
    p = r.GetOutput()
    assert p.GetNumberOfPoints() == 4 and p.GetNumberOfPolys() == 4
    assert np.array_equal(vtk_to_numpy(p.GetPolys().GetConnectivityArray()), [0,2,1, 0,1,3, 0,3,2, 1,2,3])
    mp = vtk.vtkMassProperties(); mp.SetInputData(p); mp.Update()
    assert abs(mp.GetVolume() - 1/6) < 1e-12 and abs(mp.GetSurfaceArea() - (1.5 + 3**0.5/2)) < 1e-12
    assert np.array_equal(vtk_to_numpy(p.GetPointData().GetArray('curv')), [1, 2, 3, 4])
    assert vtk_to_numpy(p.GetCellData().GetArray('normal'))[3].tolist() == [1, 1, 1]
# A VTK-written surface with a quad: we split it into two triangles.
pts = vtk.vtkPoints()
for x in [(0,0,0), (1,0,0), (1,1,0), (0,1,0), (0.5,0.5,1)]: pts.InsertNextPoint(x)
polys = vtk.vtkCellArray()
for c in [(0,3,2,1), (0,1,4), (1,2,4), (2,3,4), (3,0,4)]: polys.InsertNextCell(len(c), c)
pd = vtk.vtkPolyData(); pd.SetPoints(pts); pd.SetPolys(polys)
ids = vtk.vtkIntArray(); ids.SetName('id')
for i in range(5): ids.InsertNextValue(10 + i)
pd.GetCellData().AddArray(ids)
w = vtk.vtkXMLPolyDataWriter(); w.SetFileName(d + '/pyramid.vtp'); w.SetInputData(pd); w.Write()
print('ok')
)");
  ASSERT_EQ(r.status, 0) << r.output;
  FieldMap cd;
  const TriMesh pyr = read_vtp(d / "pyramid.vtp", nullptr, &cd);
  ASSERT_EQ(pyr.F.rows(), 6);
  EXPECT_EQ(pyr.F.row(0), Eigen::RowVector3i(0, 3, 2));
  EXPECT_EQ(pyr.F.row(1), Eigen::RowVector3i(0, 2, 1));
  EXPECT_EQ(cd.at("id")(0, 0), 10);
  EXPECT_EQ(cd.at("id")(1, 0), 10);
  EXPECT_EQ(cd.at("id")(5, 0), 14);
}


std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}
void spit(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }
std::string replace_once(std::string s, const std::string& a, const std::string& b) {
  const auto k = s.find(a);
  EXPECT_NE(k, std::string::npos) << a;
  if (k != std::string::npos) s.replace(k, a.size(), b);
  return s;
}

TEST(VtuIo, BadFilesAreInputErrors) {
  Fixture fx;
  const fs::path d = test::temp_dir();
  const fs::path raw = d / "raw.vtu", asc = d / "ascii.vtu";
  write_vtu(raw, fx.mesh, fx.point_data, fx.cell_data);
  write_vtu(asc, fx.mesh, {}, {}, {.encoding = VtkEncoding::ascii, .int32_fields = {}, .comment = {}});
  const std::string full = slurp(raw), text = slurp(asc);

  expect_input_error([&] { read_vtu(d / "absent.vtu"); }, d / "absent.vtu", "cannot open");
  spit(d / "cut.vtu", full.substr(0, full.size() * 2 / 3));
  expect_input_error([&] { read_vtu(d / "cut.vtu"); }, d / "cut.vtu", "truncated");
  spit(d / "cutxml.vtu", text.substr(0, text.size() / 2));
  expect_input_error([&] { read_vtu(d / "cutxml.vtu"); }, d / "cutxml.vtu", "malformed");
  spit(d / "garbage.vtu", "\x01\x02 not xml at all <<<");
  expect_input_error([&] { read_vtu(d / "garbage.vtu"); }, d / "garbage.vtu", "XML");
  spit(d / "poly.vtu", replace_once(text, "UnstructuredGrid\" version", "PolyData\" version"));
  expect_input_error([&] { read_vtu(d / "poly.vtu"); }, d / "poly.vtu", "VTKFile/type");
  // A point count that does not match the Points array.
  spit(d / "count.vtu", replace_once(text, "NumberOfPoints=\"125\"", "NumberOfPoints=\"126\""));
  expect_input_error([&] { read_vtu(d / "count.vtu"); }, d / "count.vtu", "Points: expected 126 tuples");
  // Connectivity out of range: the first tet's first vertex (0) becomes 999.
  {
    const std::string key = "Name=\"connectivity\" format=\"ascii\">\n";
    std::string s = text;
    const auto k = s.find(key);
    ASSERT_NE(k, std::string::npos);
    s.replace(k + key.size(), 1, "999");
    spit(d / "range.vtu", s);
    expect_input_error([&] { read_vtu(d / "range.vtu"); }, d / "range.vtu", "Cells/connectivity: cell 0 refers to point 999");
  }
  spit(d / "type.vtu", replace_once(text, "format=\"ascii\">\n10 ", "format=\"ascii\">\n12 "));
  expect_input_error([&] { read_vtu(d / "type.vtu"); }, d / "type.vtu", "Cells/offsets: cell 0 of VTK type 12 has 4 points");
  spit(d / "mismatch.vtu", replace_once(text, "<Points>", "<Pointz>"));
  expect_input_error([&] { read_vtu(d / "mismatch.vtu"); }, d / "mismatch.vtu", "malformed");
  spit(d / "nopoints.vtu", replace_once(replace_once(text, "<Points>", "<Pointz>"), "</Points>", "</Pointz>"));
  expect_input_error([&] { read_vtu(d / "nopoints.vtu"); }, d / "nopoints.vtu", "Points: missing");
  // Garbled binary: a base64 file with a damaged character.
  write_vtu(d / "b64.vtu", fx.mesh, {}, {}, {.encoding = VtkEncoding::base64, .int32_fields = {}, .comment = {}});
  {
    std::string s = slurp(d / "b64.vtu");
    const auto k = s.find("format=\"binary\">\n");
    s[k + 30] = '*';
    spit(d / "b64bad.vtu", s);
    expect_input_error([&] { read_vtu(d / "b64bad.vtu"); }, d / "b64bad.vtu", "base64");
  }
  // A wrong field length (cell data with 3 tuples in a file with 384 cells).
  {
    write_vtu(d / "f.vtu", fx.mesh, {}, fx.cell_data, {.encoding = VtkEncoding::ascii, .int32_fields = {}, .comment = {}});
    std::string s = slurp(d / "f.vtu");
    const std::string key = "Name=\"quality\" format=\"ascii\">\n";
    const auto b = s.find(key) + key.size();
    const auto e = s.find("</DataArray>", b);
    s.replace(b, e - b, "1 2 3\n");
    spit(d / "fshort.vtu", s);
    expect_input_error([&] { read_vtu(d / "fshort.vtu"); }, d / "fshort.vtu", "CellData/quality: expected 384 tuples");
  }
}

// Truncated and garbled files either read (a byte flip may land in a value) or throw InputError;
// nothing else escapes (run under -DPROHEART_SANITIZE=ON to catch memory errors).
TEST(VtuIo, GarbledFilesOnlyThrowInputError) {
  const TetMesh mesh = kuhn_grid(2, 1.0);
  Eigen::MatrixXd q = Eigen::MatrixXd::Ones(mesh.tets.rows(), 1);
  const fs::path d = test::temp_dir();
  std::mt19937 rng(7);
  int errors = 0, reads = 0;
  for (int e = 0; e < 3; ++e) {
    const fs::path p = d / "m.vtu";
    write_vtu(p, mesh, {}, {{"q", q}}, {.encoding = encoding(e), .int32_fields = {}, .comment = {}});
    const std::string good = slurp(p);
    for (int trial = 0; trial < 150; ++trial) {
      std::string s = good;
      if (trial < 50) {
        s.resize(std::uniform_int_distribution<std::size_t>(0, s.size() - 1)(rng));
      } else {
        const int flips = trial < 100 ? 1 : 8;
        for (int f = 0; f < flips; ++f)
          s[std::uniform_int_distribution<std::size_t>(0, s.size() - 1)(rng)] =
              static_cast<char>(std::uniform_int_distribution<int>(0, 255)(rng));
      }
      const fs::path bad = d / "bad.vtu";
      spit(bad, s);
      try {
        FieldMap cd;
        const TetMesh m = read_vtu(bad, nullptr, &cd);
        ++reads;
        EXPECT_LT(m.tets.maxCoeff(), m.points.rows());
      } catch (const InputError&) {
        ++errors;
      } catch (const std::exception& ex) {
        ADD_FAILURE() << kEncodings[e] << " trial " << trial << ": " << ex.what();
      }
    }
  }
  EXPECT_GE(errors, 150);  // at least every truncation inside the data
  std::printf("garbled VTU: %d InputErrors, %d reads\n", errors, reads);
}

TEST(VtuIo, InvertedAndFlatTets) {
  Fixture fx;
  const fs::path d = test::temp_dir();
  TetMesh bad = fx.mesh;
  std::swap(bad.tets(7, 0), bad.tets(7, 1));
  write_vtu(d / "inv.vtu", bad);
  expect_input_error([&] { read_vtu(d / "inv.vtu"); }, d / "inv.vtu", "tet 7 is inverted");
  const TetMesh fixed = read_vtu(d / "inv.vtu", nullptr, nullptr, {.reorient_inverted = true, .flat_relative_volume = 1e-12});
  for (Eigen::Index t = 0; t < fixed.tets.rows(); ++t) {
    const Vec3 a = fixed.points.row(fixed.tets(t, 0)), b = fixed.points.row(fixed.tets(t, 1)),
               c = fixed.points.row(fixed.tets(t, 2)), e = fixed.points.row(fixed.tets(t, 3));
    EXPECT_GT((b - a).cross(c - a).dot(e - a), 0) << t;
  }
  TetMesh flat = fx.mesh;
  flat.tets(3, 3) = flat.tets(3, 2);
  write_vtu(d / "flat.vtu", flat);
  expect_input_error([&] { read_vtu(d / "flat.vtu"); }, d / "flat.vtu", "tet 3 is flat");
}

TEST(VtuIo, MixedCellsKeepTetsAndTheirData) {
  Fixture fx;
  const fs::path d = test::temp_dir();
  VtkUnstructured g;
  g.points = fx.mesh.points;
  // A triangle first, then the tets: the triangle and its cell data row are dropped.
  g.connectivity = {0, 1, 2};
  g.offsets = {3};
  g.types = {vtk_triangle};
  for (Eigen::Index t = 0; t < fx.mesh.tets.rows(); ++t) {
    for (int k = 0; k < 4; ++k) g.connectivity.push_back(fx.mesh.tets(t, k));
    g.offsets.push_back(static_cast<std::int64_t>(g.connectivity.size()));
    g.types.push_back(vtk_tetra);
  }
  Eigen::MatrixXd q(fx.mesh.tets.rows() + 1, 1);
  q(0, 0) = -1;
  q.bottomRows(fx.mesh.tets.rows()) = fx.cell_data.at("quality");
  g.cell_data["quality"] = q;
  write_vtu_unstructured(d / "mixed.vtu", g);
  FieldMap cd;
  const TetMesh m = read_vtu(d / "mixed.vtu", nullptr, &cd);
  EXPECT_EQ(m.tets, fx.mesh.tets);
  EXPECT_EQ(cd.at("quality"), fx.cell_data.at("quality"));
}

}  // namespace
}  // namespace proheart
