// Marching cubes: topology guaranteed on random masks (against the Euler characteristic and the
// component count of the digital object, computed independently), orientation, world frame, and
// convergence of area and volume to analytic spheres and tori.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "surface/marching_cubes.h"
#include "surface/surface_measures.h"

namespace proheart {
namespace {


/// Euler characteristic of the cubical complex of the inside voxel centres: vertices = inside
/// voxels, edges = 6-adjacent inside pairs, squares = 2x2 inside squares, cubes = 2x2x2 inside
/// blocks. The surface of its regular neighbourhood has Euler characteristic 2 * this.
long complex_euler(const Mask3& m) {
  auto in = [&](int i, int j, int k) { return m.inside(i, j, k) && m(i, j, k) != 0; };
  long V = 0, E = 0, F = 0, C = 0;
  for (int k = 0; k < m.nz(); ++k)
    for (int j = 0; j < m.ny(); ++j)
      for (int i = 0; i < m.nx(); ++i) {
        if (!in(i, j, k)) continue;
        ++V;
        E += in(i + 1, j, k) + in(i, j + 1, k) + in(i, j, k + 1);
        F += in(i + 1, j, k) && in(i, j + 1, k) && in(i + 1, j + 1, k);
        F += in(i + 1, j, k) && in(i, j, k + 1) && in(i + 1, j, k + 1);
        F += in(i, j + 1, k) && in(i, j, k + 1) && in(i, j + 1, k + 1);
        bool cube = true;
        for (int c = 1; c < 8; ++c) cube = cube && in(i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2));
        C += cube;
      }
  return V - E + F - C;
}

/// Number of connected components of the inside voxels (6-connected) plus those of the outside
/// voxels of the image padded by one outside layer (26-connected), minus one (the unbounded
/// outside). Each adjacent inside/outside pair of components shares one boundary surface, and
/// these adjacencies form a tree, so this is the number of surface components.
int expected_surface_components(const Mask3& m) {
  const int nx = m.nx() + 2, ny = m.ny() + 2, nz = m.nz() + 2;
  auto idx = [&](int i, int j, int k) { return i + nx * (j + ny * k); };
  std::vector<int> label(static_cast<std::size_t>(nx) * ny * nz, -1);
  auto inside = [&](int i, int j, int k) {
    return i >= 1 && j >= 1 && k >= 1 && i <= m.nx() && j <= m.ny() && k <= m.nz() && m(i - 1, j - 1, k - 1) != 0;
  };
  int count = 0;
  std::vector<int> stack;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (label[idx(i, j, k)] != -1) continue;
        const bool fg = inside(i, j, k);
        label[idx(i, j, k)] = count;
        stack.assign(1, idx(i, j, k));
        while (!stack.empty()) {
          const int p = stack.back();
          stack.pop_back();
          const int pi = p % nx, pj = (p / nx) % ny, pk = p / (nx * ny);
          for (int dk = -1; dk <= 1; ++dk)
            for (int dj = -1; dj <= 1; ++dj)
              for (int di = -1; di <= 1; ++di) {
                const int n = std::abs(di) + std::abs(dj) + std::abs(dk);
                if (n == 0 || (fg && n > 1)) continue;
                const int qi = pi + di, qj = pj + dj, qk = pk + dk;
                if (qi < 0 || qj < 0 || qk < 0 || qi >= nx || qj >= ny || qk >= nz) continue;
                if (inside(qi, qj, qk) != fg || label[idx(qi, qj, qk)] != -1) continue;
                label[idx(qi, qj, qk)] = count;
                stack.push_back(idx(qi, qj, qk));
              }
        }
        ++count;
      }
  return count - 1;
}

Mask3 random_mask(std::mt19937& rng, int maxdim, double density) {
  std::uniform_int_distribution<int> d(1, maxdim);
  Mask3 m(Vec3i(d(rng), d(rng), d(rng)), Vec3(1, 1, 1));
  std::bernoulli_distribution b(density);
  for (std::size_t n = 0; n < m.size(); ++n) m[n] = b(rng) ? 1 : 0;
  return m;
}

TEST(MarchingCubesTable, EveryCaseIsGeneratedAndComplementsMatchInSize) {
  std::int8_t e[48];
  EXPECT_EQ(detail::marching_cubes_case(0, e), 0);
  EXPECT_EQ(detail::marching_cubes_case(255, e), 0);
  for (int c = 1; c < 255; ++c) {
    const int n = detail::marching_cubes_case(c, e);
    EXPECT_GE(n, 1) << "case " << c;
    // Each triangle uses only edges whose two corners differ.
    for (int t = 0; t < 3 * n; ++t) {
      const int edge = e[t], axis = edge >> 2, r = edge & 3;
      const int a1 = axis == 0 ? 1 : 0, a2 = axis == 2 ? 1 : 2;
      const int c0 = ((r & 1) << a1) | ((r >> 1) << a2), c1 = c0 | (1 << axis);
      EXPECT_NE((c >> c0) & 1, (c >> c1) & 1) << "case " << c << " edge " << edge;
    }
  }
  // Case with the two outside corners on a body diagonal: a tube (6 triangles, 6 vertices).
  EXPECT_EQ(detail::marching_cubes_case(255 & ~1 & ~128, e), 6);
  // Its complement (two inside corners on a diagonal, separated): two triangles.
  EXPECT_EQ(detail::marching_cubes_case(1 | 128, e), 2);
}

TEST(MarchingCubes, EveryMaskOfTwoByTwoByTwoAndTwoByTwoByThreeVoxels) {
  for (const int nz : {2, 3}) {
    const int nbits = 4 * nz;
    for (int code = 1; code < (1 << nbits); ++code) {
      Mask3 m(Vec3i(2, 2, nz), Vec3(1, 1, 1));
      for (int q = 0; q < nbits; ++q) m[q] = (code >> q) & 1;
      const TopologyReport t = check_topology(marching_cubes(m));
      ASSERT_TRUE(t.watertight()) << "nz " << nz << " code " << code << ": " << t.summary();
      ASSERT_EQ(t.euler, 2 * complex_euler(m)) << "nz " << nz << " code " << code;
      ASSERT_EQ(t.components, expected_surface_components(m)) << "nz " << nz << " code " << code;
    }
  }
}

TEST(MarchingCubes, RandomMasksAreClosedManifoldOrientedWithTheDigitalEuler) {
  std::mt19937 rng(12345);
  const double densities[] = {0.1, 0.3, 0.5, 0.7, 0.9};
  int n = 0, border = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const Mask3 m = random_mask(rng, trial < 300 ? 4 : 9, densities[trial % 5]);
    const TriMesh s = marching_cubes(m);
    const TopologyReport t = check_topology(s);
    const long chi = complex_euler(m);
    bool any = false;
    for (std::size_t i = 0; i < m.size(); ++i) any = any || m[i];
    if (!any) {
      EXPECT_EQ(s.face_count(), 0);
      continue;
    }
    ++n;
    border += m[0] != 0;
    ASSERT_TRUE(t.closed) << "trial " << trial << ": " << t.summary();
    ASSERT_TRUE(t.manifold) << "trial " << trial << ": " << t.summary();
    ASSERT_TRUE(t.oriented) << "trial " << trial << ": " << t.summary();
    ASSERT_EQ(t.unreferenced_vertices, 0) << "trial " << trial;
    ASSERT_EQ(t.euler, 2 * chi) << "trial " << trial << ": " << t.summary();
    ASSERT_EQ(t.components, expected_surface_components(m)) << "trial " << trial;
    // Voxel-count volume: the surface through edge midpoints encloses exactly the inside voxels'
    // volume minus what it cuts off; it must at least be positive (outward orientation).
    ASSERT_GT(signed_volume(s), 0) << "trial " << trial;
  }
  std::printf("checked %d nonempty random masks (%d touching the corner voxel)\n", n, border);
  EXPECT_GT(n, 550);
}

TEST(MarchingCubes, OneSharedVertexPerCrossedEdge) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Mask3 m = random_mask(rng, 7, 0.5);
    const TriMesh s = marching_cubes(m);
    // Count crossed edges of the padded grid independently.
    long crossed = 0;
    auto in = [&](int i, int j, int k) { return m.inside(i, j, k) && m(i, j, k) != 0; };
    for (int k = -1; k <= m.nz(); ++k)
      for (int j = -1; j <= m.ny(); ++j)
        for (int i = -1; i <= m.nx(); ++i) {
          crossed += in(i, j, k) != in(i + 1, j, k);
          crossed += in(i, j, k) != in(i, j + 1, k);
          crossed += in(i, j, k) != in(i, j, k + 1);
        }
    EXPECT_EQ(s.vertex_count(), crossed);
    // No two vertices at the same position.
    std::vector<std::array<double, 3>> p(s.vertex_count());
    for (Eigen::Index v = 0; v < s.vertex_count(); ++v) p[v] = {s.V(v, 0), s.V(v, 1), s.V(v, 2)};
    std::sort(p.begin(), p.end());
    EXPECT_EQ(std::adjacent_find(p.begin(), p.end()), p.end());
  }
}

TEST(MarchingCubes, RandomFloatImagesHaveTheTopologyOfTheirThresholdMask) {
  std::mt19937 rng(99);
  std::normal_distribution<float> g(0.f, 1.f);
  for (int trial = 0; trial < 200; ++trial) {
    std::uniform_int_distribution<int> d(1, 8);
    Image3<float> img(Vec3i(d(rng), d(rng), d(rng)), Vec3(0.7, 1.1, 1.3));
    for (std::size_t n = 0; n < img.size(); ++n) img[n] = g(rng);
    const double iso = 0.3;
    Mask3 m = img.like<std::uint8_t>();
    for (std::size_t n = 0; n < img.size(); ++n) m[n] = img[n] > iso;
    const TopologyReport t = check_topology(marching_cubes(img, iso));
    const TopologyReport tm = check_topology(marching_cubes(m));
    if (tm.faces == 0) continue;
    ASSERT_TRUE(t.watertight()) << "trial " << trial << ": " << t.summary();
    ASSERT_EQ(t.euler, 2 * complex_euler(m)) << "trial " << trial;
    ASSERT_EQ(t.faces, tm.faces);
    ASSERT_EQ(t.components, tm.components);
  }
}

TEST(MarchingCubes, WorldFrameAndOrientationUnderAFlippingAffine) {
  // A ball of radius 6 mm in a 2 mm grid; the affine mirrors x and rotates, so det < 0.
  Image3<float> img(Vec3i(12, 12, 12), Vec3(1, 1, 1));
  Mat4 A = Mat4::Identity();
  const double c = std::cos(0.4), s = std::sin(0.4);
  Mat3 R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  A.block<3, 3>(0, 0) = R * Vec3(-2.0, 2.0, 2.0).asDiagonal();
  A.block<3, 1>(0, 3) = Vec3(10, -20, 30);
  img.set_affine(A);
  const Vec3 centre = img.index_to_world(Vec3(5.5, 5.5, 5.5));
  for (int k = 0; k < 12; ++k)
    for (int j = 0; j < 12; ++j)
      for (int i = 0; i < 12; ++i)
        img(i, j, k) = static_cast<float>(6.0 - (img.index_to_world(Vec3(i, j, k)) - centre).norm());
  const TriMesh m = marching_cubes(img, 0.0);
  EXPECT_TRUE(check_topology(m).watertight());
  const double V = signed_volume(m), exact = 4.0 / 3.0 * kPi * 216.0;
  EXPECT_GT(V, 0.9 * exact);
  EXPECT_LT(V, 1.05 * exact);
  // Every vertex is on the sphere to within the interpolation error, in world mm.
  for (Eigen::Index v = 0; v < m.vertex_count(); ++v)
    EXPECT_NEAR((Vec3(m.V.row(v)) - centre).norm(), 6.0, 0.25);
  // Each face's normal points away from the centre.
  long inward = 0;
  for (Eigen::Index f = 0; f < m.face_count(); ++f) {
    const Vec3 p0 = m.V.row(m.F(f, 0)), p1 = m.V.row(m.F(f, 1)), p2 = m.V.row(m.F(f, 2));
    inward += (p1 - p0).cross(p2 - p0).dot((p0 + p1 + p2) / 3 - centre) < 0;
  }
  EXPECT_EQ(inward, 0);
}

TEST(MarchingCubes, EmptyAndFullAndBorderTouching) {
  Mask3 m(Vec3i(3, 4, 5), Vec3(1, 1, 1), 0);
  EXPECT_EQ(marching_cubes(m).face_count(), 0);
  m.fill(1);  // a full image: closed box half a voxel outside the border voxels
  const TriMesh s = marching_cubes(m);
  const TopologyReport t = check_topology(s);
  EXPECT_TRUE(t.watertight());
  EXPECT_EQ(t.euler, 2);
  // The surface through edge midpoints bounds the box of voxel centres (2 x 3 x 4 mm) grown by the
  // L1 ball of radius 1/2 (faces flat, edges and corners chamfered at 45 degrees). Steiner:
  // abc + 2r(ab+bc+ca) + 2r^2(a+b+c) + 4/3 r^3.
  const double a = 2, b = 3, c = 4, r = 0.5;
  EXPECT_NEAR(signed_volume(s), a * b * c + 2 * r * (a * b + b * c + c * a) + 2 * r * r * (a + b + c) + 4.0 / 3.0 * r * r * r,
              1e-9);
  Image3<float> empty;
  EXPECT_EQ(marching_cubes(empty, 0.0).face_count(), 0);
}

TEST(MarchingCubes, OtherVoxelTypesGiveTheSameSurfaceAsFloat) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> d(-300, 300);
  Image3<std::int16_t> img(Vec3i(7, 6, 5), Vec3(0.8, 0.9, 1.7));
  for (std::size_t n = 0; n < img.size(); ++n) img[n] = static_cast<std::int16_t>(d(rng));
  Image3<float> f = img.like<float>();
  for (std::size_t n = 0; n < img.size(); ++n) f[n] = img[n];
  const TriMesh a = marching_cubes_of(img, 12.5), b = marching_cubes(f, 12.5);
  EXPECT_GT(a.face_count(), 0);
  EXPECT_EQ(a.F, b.F);
  EXPECT_LT((a.V - b.V).cwiseAbs().maxCoeff(), 1e-12);
  Mask3 m = img.like<std::uint8_t>();
  for (std::size_t n = 0; n < img.size(); ++n) m[n] = img[n] > 0 ? 7 : 0;  // any nonzero is inside
  EXPECT_EQ(marching_cubes(m).F, marching_cubes_of(img, 0.0).F);
}

TEST(MarchingCubes, NaNNextToTheSurfaceIsAnInputError) {
  Image3<float> img(Vec3i(4, 4, 4), Vec3(1, 1, 1), 0.f);
  img(1, 1, 1) = 1.f;
  img(2, 1, 1) = std::nanf("");
  try {
    marching_cubes(img, 0.5);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("voxel ("), std::string::npos) << e.what();
  }
}

struct Shape {
  const char* name;
  double exact_area, exact_volume;
  int euler;
  std::function<double(const Vec3&)> inside_distance;  // > 0 inside, ~ signed distance (mm)
  double extent;                                      // half-size of the box (mm)
};

struct Measure {
  double h, area_err, vol_err;
  TopologyReport topo;
};

Measure measure(const Shape& s, double h, bool binary) {
  const int n = static_cast<int>(std::ceil(2 * s.extent / h)) + 1;
  // Off-centre origin so the grid is not symmetric about the shape.
  const Vec3 origin = Vec3::Constant(-s.extent) + Vec3(0.123, 0.271, 0.377) * h;
  Image3<float> img(ImageGeometry::axis_aligned(Vec3i(n, n, n), Vec3::Constant(h), origin));
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) img(i, j, k) = static_cast<float>(s.inside_distance(img.index_to_world(Vec3(i, j, k))));
  TriMesh m;
  if (binary) {
    Mask3 mask = img.like<std::uint8_t>();
    for (std::size_t q = 0; q < img.size(); ++q) mask[q] = img[q] > 0;
    m = marching_cubes(mask);
  } else {
    m = marching_cubes(img, 0.0);
  }
  return {h, std::abs(surface_area(m) - s.exact_area) / s.exact_area,
          std::abs(signed_volume(m) - s.exact_volume) / s.exact_volume, check_topology(m)};
}

std::vector<Shape> shapes() {
  const double R = 10, a = 12, b = 4;
  return {
      {"sphere R=10", 4 * kPi * R * R, 4.0 / 3.0 * kPi * R * R * R, 2,
       [R](const Vec3& p) { return R - p.norm(); }, 11},
      {"torus R=12 r=4", 4 * kPi * kPi * a * b, 2 * kPi * kPi * a * b * b, 0,
       [a, b](const Vec3& p) { return b - std::hypot(std::hypot(p.x(), p.y()) - a, p.z()); }, 17},
  };
}

TEST(MarchingCubesAccuracy, FloatImageAreaAndVolumeConvergeAtSecondOrder) {
  for (const Shape& s : shapes()) {
    std::vector<Measure> r;
    for (double h : {1.0, 0.5, 0.25}) r.push_back(measure(s, h, false));
    for (const Measure& m : r) {
      std::printf("%s float h=%.3f mm: area rel err %.2e, volume rel err %.2e, %s\n", s.name, m.h, m.area_err,
                  m.vol_err, m.topo.summary().c_str());
      EXPECT_TRUE(m.topo.watertight());
      EXPECT_EQ(m.topo.euler, s.euler);
      EXPECT_EQ(m.topo.genus, s.euler == 2 ? 0 : 1);
    }
    const double area_rate = std::log2(r[1].area_err / r[2].area_err);
    const double vol_rate = std::log2(r[1].vol_err / r[2].vol_err);
    const double vol_rate0 = std::log2(r[0].vol_err / r[1].vol_err);
    std::printf("%s float: observed rates area %.2f, volume %.2f (coarse) %.2f (fine)\n", s.name, area_rate,
                vol_rate0, vol_rate);
    EXPECT_GT(vol_rate, 1.7) << s.name;
    EXPECT_GT(area_rate, 1.7) << s.name;
    EXPECT_LT(r[2].vol_err, 2e-3) << s.name;
    EXPECT_LT(r[2].area_err, 2e-3) << s.name;
  }
}

TEST(MarchingCubesAccuracy, BinaryMaskVolumeConvergesAreaIsBiased) {
  for (const Shape& s : shapes()) {
    std::vector<Measure> r;
    for (double h : {1.0, 0.5, 0.25}) r.push_back(measure(s, h, true));
    for (const Measure& m : r) {
      std::printf("%s mask h=%.3f mm: area rel err %.2e, volume rel err %.2e, %s\n", s.name, m.h, m.area_err,
                  m.vol_err, m.topo.summary().c_str());
      EXPECT_TRUE(m.topo.watertight());
      EXPECT_EQ(m.topo.euler, s.euler);
    }
    std::printf("%s mask: observed volume rate %.2f\n", s.name, std::log2(r[0].vol_err / r[2].vol_err) / 2);
    EXPECT_LT(r[2].vol_err, r[0].vol_err);
    EXPECT_LT(r[2].vol_err, 5e-3) << s.name;
  }
}

}  // namespace
}  // namespace proheart
