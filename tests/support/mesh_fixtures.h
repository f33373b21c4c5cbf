#pragma once
// Test fixtures shared by the mesh and model I/O tests: a Kuhn tet grid with any node
// placement, a plain-text dump for the Python readers, and the InputError expectation.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <set>
#include <string>
#include <utility>

#include "core/error.h"
#include "tetmesh/tet_mesh.h"

namespace proheart::test {

/// The same unit fibre direction `f` (normalised) for each of `m` tets.
inline Points constant_fibres(Eigen::Index m, const Vec3& f) {
  Points F(m, 3);
  for (Eigen::Index t = 0; t < m; ++t) F.row(t) = f.normalized().transpose();
  return F;
}

/// A grid of cells.x() x cells.y() x cells.z() cubes, each split into 6 positively oriented
/// tets (Kuhn), node (i, j, k) at position(i, j, k) (mm); node ids i + (nx+1) (j + (ny+1) k),
/// cells in x-fastest order.
template <class Position>
TetMesh kuhn_grid(const Vec3i& cells, Position&& position) {
  TetMesh m;
  const Vec3i q = cells + Vec3i::Ones();
  m.points.resize(q.prod(), 3);
  auto id = [q](int i, int j, int k) { return i + q.x() * (j + q.y() * k); };
  for (int k = 0; k < q.z(); ++k)
    for (int j = 0; j < q.y(); ++j)
      for (int i = 0; i < q.x(); ++i) m.points.row(id(i, j, k)) = position(i, j, k).transpose();
  static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  m.tets.resize(6 * cells.prod(), 4);
  int t = 0;
  for (int k = 0; k < cells.z(); ++k)
    for (int j = 0; j < cells.y(); ++j)
      for (int i = 0; i < cells.x(); ++i)
        for (const auto& p : perms) {
          int c[3] = {i, j, k};
          int v[4];
          v[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[p[s]];
            v[s + 1] = id(c[0], c[1], c[2]);
          }
          const Vec3 a = m.points.row(v[0]), b = m.points.row(v[1]), cc = m.points.row(v[2]), d = m.points.row(v[3]);
          if ((b - a).cross(cc - a).dot(d - a) < 0) std::swap(v[2], v[3]);
          m.tets.row(t++) << v[0], v[1], v[2], v[3];
        }
  return m;
}

/// Writes a matrix as text, one row per line, 17 significant digits (numpy.loadtxt reads it).
template <class M>
void write_txt(const std::filesystem::path& p, const M& m) {
  std::FILE* f = std::fopen(p.c_str(), "w");
  ASSERT_NE(f, nullptr) << p;
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) std::fprintf(f, "%.17g ", static_cast<double>(m(i, j)));
    std::fprintf(f, "\n");
  }
  std::fclose(f);
}

/// Expects f() to throw an InputError whose message names `file` and contains `needle`.
template <class F>
void expect_input_error(F&& f, const std::filesystem::path& file, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no InputError for " << file << " (" << needle << ")";
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find(file.string()), std::string::npos) << w;
    EXPECT_NE(w.find(needle), std::string::npos) << "want '" << needle << "' in: " << w;
  }
}

/// Oriented triangles as a set: each rotated to start at its smallest vertex (orientation kept),
/// so two triangle lists are the same surface when their sets are equal.
inline std::set<std::array<int, 3>> oriented_set(const Triangles& F) {
  std::set<std::array<int, 3>> s;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    std::array<int, 3> t{F(f, 0), F(f, 1), F(f, 2)};
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    s.insert(t);
  }
  return s;
}

}  // namespace proheart::test
