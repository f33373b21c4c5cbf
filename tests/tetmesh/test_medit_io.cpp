// medit .mesh: we read what meshio writes, meshio reads what we write, and bad files (indices out
// of range, truncated sections, missing Tetrahedra, inverted tets) are InputErrors naming the
// file and the section.

#include "tetmesh/medit_io.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>

#include "core/error.h"
#include "mesh_fixtures.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

using test::expect_input_error;
using test::write_txt;

// Two cubes side by side (12 points), each split into 6 positive tets; refs 1 and 2.
TetMesh two_cubes(std::vector<int>* refs) {
  TetMesh m = test::kuhn_grid(Vec3i(2, 1, 1), [](int i, int j, int k) { return Vec3(1.5 * i, 1.25 * j + 0.01 * i, 0.75 * k); });
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) refs->push_back(static_cast<int>(t / 6) + 1);  // cube 1, cube 2
  return m;
}



TEST(MeditIo, ReadsWhatMeshioWritesAndMeshioReadsOurs) {
  std::vector<int> refs;
  const TetMesh mesh = two_cubes(&refs);
  const fs::path d = test::temp_dir();
  write_txt(d / "points.txt", mesh.points);
  write_txt(d / "tets.txt", mesh.tets);
  Triangles tris(2, 3);
  tris << 0, 3, 1, 1, 3, 4;
  write_medit(d / "ours.mesh", mesh, refs, tris, {7, 8});
  const auto r = test::run_python(R"(
import numpy as np, meshio
d = ')" + d.string() + R"('
P = np.loadtxt(d + '/points.txt'); T = np.loadtxt(d + '/tets.txt').astype(int)
refs = np.array([1] * 6 + [2] * 6)
m = meshio.Mesh(P, [('triangle', np.array([[0, 3, 1], [1, 3, 4]])), ('tetra', T)],
                cell_data={'medit:ref': [np.array([7, 8]), refs]})
meshio.write(d + '/meshio.mesh', m, file_format='medit')
o = meshio.read(d + '/ours.mesh')
assert np.array_equal(o.points, P), abs(o.points - P).max()
assert np.array_equal(o.cells_dict['tetra'], T)
assert np.array_equal(o.cells_dict['triangle'], [[0, 3, 1], [1, 3, 4]])
assert np.array_equal(o.cell_data_dict['medit:ref']['tetra'], refs)
assert np.array_equal(o.cell_data_dict['medit:ref']['triangle'], [7, 8])
print('ok')
)");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("ok"), std::string::npos) << r.output;
  for (const char* name : {"meshio.mesh", "ours.mesh"}) {
    SCOPED_TRACE(name);
    std::vector<int> got_refs;
    MeditExtras extras;
    const TetMesh m = read_medit(d / name, &got_refs, &extras);
    EXPECT_LE((m.points - mesh.points).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(m.tets, mesh.tets);
    EXPECT_EQ(got_refs, refs);
    EXPECT_EQ(extras.triangles, tris);
    EXPECT_EQ(extras.triangle_refs, (std::vector<int>{7, 8}));
    EXPECT_EQ(extras.vertex_refs.size(), 12u);
  }
}

std::string header_and_vertices() {
  return "MeshVersionFormatted 2\n# a comment\nDimension\n3\nVertices\n4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n";
}

TEST(MeditIo, BadFilesAreInputErrors) {
  const fs::path d = test::temp_dir();
  auto file = [&](const std::string& name, const std::string& text) {
    const fs::path p = d / name;
    std::ofstream(p) << text;
    return p;
  };
  // A good minimal file first (keyword and count on one line, Edges section skipped).
  const fs::path good = file("good.mesh", header_and_vertices() + "Edges 1\n1 2 0\nTetrahedra 1\n1 2 3 4 5\nEnd\n");
  std::vector<int> refs;
  const TetMesh m = read_medit(good, &refs);
  EXPECT_EQ(m.tets.rows(), 1);
  EXPECT_EQ(refs, std::vector<int>{5});

  const fs::path range = file("range.mesh", header_and_vertices() + "Tetrahedra\n1\n1 2 3 9 0\nEnd\n");
  expect_input_error([&] { read_medit(range); }, range, "Tetrahedra: entry 1 refers to vertex 9, expected 1..4");
  const fs::path zero = file("zero.mesh", header_and_vertices() + "Tetrahedra\n1\n0 1 2 3 0\nEnd\n");
  expect_input_error([&] { read_medit(zero); }, zero, "refers to vertex 0");
  const fs::path cut = file("cut.mesh", header_and_vertices() + "Tetrahedra\n2\n1 2 3 4 0\n1 2\n");
  expect_input_error([&] { read_medit(cut); }, cut, "Tetrahedra: the file ends");
  const fs::path cutv = file("cutv.mesh", "MeshVersionFormatted 2\nDimension 3\nVertices\n4\n0 0 0 0\n1 0 0 0\n");
  expect_input_error([&] { read_medit(cutv); }, cutv, "Vertices: the file ends");
  const fs::path notets = file("notets.mesh", header_and_vertices() + "Triangles\n1\n1 2 3 0\nEnd\n");
  expect_input_error([&] { read_medit(notets); }, notets, "Tetrahedra: missing");
  const fs::path inv = file("inv.mesh", header_and_vertices() + "Tetrahedra\n1\n1 3 2 4 0\nEnd\n");
  expect_input_error([&] { read_medit(inv); }, inv, "tet 0 is inverted");
  const TetMesh fixed = read_medit(inv, nullptr, nullptr, {.reorient_inverted = true, .flat_relative_volume = 1e-12});
  EXPECT_EQ(fixed.tets.row(0), Eigen::RowVector4i(0, 2, 3, 1));
  const fs::path dim2 = file("dim2.mesh", "MeshVersionFormatted 2\nDimension 2\n");
  expect_input_error([&] { read_medit(dim2); }, dim2, "Dimension: expected 3");
  const fs::path word = file("word.mesh", header_and_vertices() + "Tetrahedra\n1\n1 2 x 4 0\n");
  expect_input_error([&] { read_medit(word); }, word, "got 'x'");
  const fs::path junk = file("junk.mesh", "solid stl\nfacet normal 0 0 1\n");
  expect_input_error([&] { read_medit(junk); }, junk, "unknown medit keyword");
  expect_input_error([&] { read_medit(d / "absent.mesh"); }, d / "absent.mesh", "cannot open");
}

TEST(MeditIo, GarbledFilesOnlyThrowInputError) {
  std::vector<int> refs;
  const TetMesh mesh = two_cubes(&refs);
  const fs::path d = test::temp_dir();
  write_medit(d / "good.mesh", mesh, refs);
  std::ifstream in(d / "good.mesh", std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), {});
  std::mt19937 rng(11);
  const char alphabet[] = "0123456789 \n-.eE#xV9";
  int errors = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::string s = good;
    if (trial < 60) s.resize(std::uniform_int_distribution<std::size_t>(0, s.size() - 1)(rng));
    else
      for (int f = 0; f < 1 + trial % 4; ++f)
        s[std::uniform_int_distribution<std::size_t>(0, s.size() - 1)(rng)] =
            alphabet[std::uniform_int_distribution<std::size_t>(0, sizeof alphabet - 2)(rng)];
    std::ofstream(d / "bad.mesh", std::ios::binary) << s;
    try {
      const TetMesh m = read_medit(d / "bad.mesh");
      EXPECT_LT(m.tets.maxCoeff(), m.points.rows());
    } catch (const InputError&) {
      ++errors;
    } catch (const std::exception& ex) {
      ADD_FAILURE() << "trial " << trial << ": " << ex.what();
    }
  }
  EXPECT_GE(errors, 55);  // truncations that cut a section short
}

}  // namespace
}  // namespace proheart
